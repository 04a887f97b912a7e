//! What a recording holds and how often (simulated time, s).

/// Intervals and writer settings of a recording. An interval of 0 records every step.
#[derive(Clone, Debug, PartialEq)]
pub struct RecorderOptions {
    /// `/particles/state` interval (s).
    pub frame_interval_s: f64,
    /// `/particles/scene` (viewer) interval (s).
    pub viewer_interval_s: f64,
    /// `/projectile/state` and `/energy` interval (s).
    pub sample_interval_s: f64,
    /// Extra `/checkpoint` interval (s); `None`: only at start and end.
    pub checkpoint_interval_s: Option<f64>,
    /// log_time = simulated time × this; > 1 slows the run down for watching in a viewer
    /// (1000 turns a 2 ms impact into 2 s of playback). Payloads keep the exact time.
    pub viewer_time_scale: f64,
    /// Whether `/contacts` records contact begins and ends.
    pub contact_events: bool,
    /// Whether `/contacts/forces` records the force of every touching contact at the
    /// particle-frame steps (after the first).
    pub contact_forces: bool,
    /// zstd level.
    pub zstd_level: u32,
    /// Target uncompressed size of a chunk of small messages (bytes).
    pub chunk_size_bytes: u64,
}

/// Default `/checkpoint` interval of an impact run (simulated s).
pub const IMPACT_CHECKPOINT_INTERVAL_S: f64 = 1e-3;

impl RecorderOptions {
    /// Defaults for an impact run: a particle frame every 10 µs and a viewer scene every
    /// 20 µs (about 200 and 100 over an arrested 35 m/s impact), a projectile and energy sample
    /// every 0.5 µs, a checkpoint every 1 ms (a killed run resumes at most 1 ms back).
    pub fn impact() -> Self {
        Self {
            frame_interval_s: 1e-5,
            viewer_interval_s: 2e-5,
            sample_interval_s: 5e-7,
            checkpoint_interval_s: Some(IMPACT_CHECKPOINT_INTERVAL_S),
            viewer_time_scale: 1.0,
            contact_events: true,
            contact_forces: false,
            zstd_level: 3,
            chunk_size_bytes: 1 << 20,
        }
    }

    /// What `plunge-stats` reads and a resume needs, for sweeps (`recording = "analysis"` in a
    /// sweep file): an impact's projectile and energy samples and checkpoints as
    /// [`RecorderOptions::impact`], but particle frames and viewer scenes only at the start and
    /// the end, and no contact events (so the kernel does not detect them either).
    pub fn analysis() -> Self {
        Self { frame_interval_s: f64::INFINITY, viewer_interval_s: f64::INFINITY, contact_events: false, ..Self::impact() }
    }

    /// Defaults for bed preparation: a frame and a scene every 20 ms, samples every 0.5 ms,
    /// no contact events (a pour makes millions of them, and nobody analyses them).
    pub fn prepare() -> Self {
        Self {
            frame_interval_s: 2e-2,
            viewer_interval_s: 2e-2,
            sample_interval_s: 5e-4,
            checkpoint_interval_s: None,
            contact_events: false,
            ..Self::impact()
        }
    }

    /// An interval in whole steps of `dt_s` (at least one; an infinite interval saturates to
    /// `u64::MAX` steps, i.e. only the start and the end).
    pub fn steps(interval_s: f64, dt_s: f64) -> u64 {
        ((interval_s / dt_s).round() as u64).max(1)
    }
}
