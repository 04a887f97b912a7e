//! Pacing: emit messages at simulated time × a factor of wall-clock time.

use std::time::{Duration, Instant};

/// Sleeps before each message so that it goes out `factor` wall-clock seconds per simulated
/// second after the first (a schedule, so sleeps do not accumulate drift).
///
/// Simulated time is log time / `viewer_time_scale` (from the `run` metadata), so
/// `factor = 1000` plays a 2 ms impact in 2 s whatever scale it was recorded with.
/// `factor = 0` never sleeps.
#[derive(Debug)]
pub struct Pacer {
    seconds_per_log_ns: f64,
    origin: Option<(Instant, u64)>,
}

impl Pacer {
    /// A pacer for `factor` wall seconds per simulated second, for a recording whose log
    /// time runs `viewer_time_scale` times faster than simulated time.
    pub fn new(factor: f64, viewer_time_scale: f64) -> Self {
        let factor = if factor.is_finite() && factor > 0.0 { factor } else { 0.0 };
        let scale = if viewer_time_scale.is_finite() && viewer_time_scale > 0.0 { viewer_time_scale } else { 1.0 };
        Self { seconds_per_log_ns: factor * 1e-9 / scale, origin: None }
    }

    /// Whether this pacer ever sleeps.
    pub fn is_active(&self) -> bool {
        self.seconds_per_log_ns > 0.0
    }

    /// How long after the first message one logged at `log_time_ns` is due.
    pub fn due_after_first(&self, first_log_ns: u64, log_time_ns: u64) -> Duration {
        let elapsed_ns = log_time_ns.saturating_sub(first_log_ns) as f64;
        Duration::from_secs_f64((elapsed_ns * self.seconds_per_log_ns).min(1e9))
    }

    /// Sleeps until the message logged at `log_time_ns` is due.
    pub fn wait_for(&mut self, log_time_ns: u64) {
        if !self.is_active() {
            return;
        }
        let (start, first) = *self.origin.get_or_insert((Instant::now(), log_time_ns));
        let due = start + self.due_after_first(first, log_time_ns);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }
}
