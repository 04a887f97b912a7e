//! The progress line of a long impact (`plunge run`, `plunge resume`): a thermo-style table on
//! stderr, one row every `--progress-interval-s` of wall-clock time.

use std::time::Duration;

use plunge::run::ImpactSink;
use plunge::run::{Impact, ImpactError, ImpactProgress, RunSummary};

use super::signals;

/// `--progress-interval-s`: wall-clock seconds between progress rows.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct ProgressArgs {
    /// Wall-clock seconds between progress rows on stderr (step, simulated time, depth,
    /// vertical velocity, steps/s); 0: none. A run shorter than this prints none.
    #[arg(long, default_value_t = 5.0)]
    pub progress_interval_s: f64,
}

impl ProgressArgs {
    /// The reporting interval, `None` for none; refuses a negative or non-finite value.
    pub fn interval(&self) -> anyhow::Result<Option<Duration>> {
        let s = self.progress_interval_s;
        anyhow::ensure!(s.is_finite() && s >= 0.0, "--progress-interval-s: must be a finite number ≥ 0 (got {s})");
        if s == 0.0 {
            return Ok(None);
        }
        Duration::try_from_secs_f64(s).map(Some).map_err(|_| anyhow::anyhow!("--progress-interval-s {s:e}: too long a wall-clock interval (at most {:e} s)", Duration::MAX.as_secs_f64()))
    }
}

/// Runs `impact` into `sink` until it ends or a stop signal comes, printing a progress row
/// every `every` of wall-clock time (none without).
pub fn run_with_rows<S: ImpactSink>(impact: &mut Impact, sink: &mut S, every: Option<Duration>) -> Result<RunSummary, ImpactError<S::Error>> {
    let mut rows = ProgressRows::default();
    let mut print = |p: &ImpactProgress| rows.print(p);
    impact.run_with_progress(sink, signals::stop_flag(), every.map(|every| (every, &mut print as _)))
}

/// Prints each report as a row on stderr, the column heads before the first.
#[derive(Default)]
struct ProgressRows {
    rows: u64,
}

impl ProgressRows {
    /// Prints the row of `p`.
    fn print(&mut self, p: &ImpactProgress) {
        if self.rows == 0 {
            plunge_format::stderrln!("{:<9}{:>10} {:>10} {:>10} {:>10} {:>10} {:>9}", "progress", "step", "t_ms", "cap_ms", "depth_mm", "vy_m/s", "steps/s");
        }
        self.rows += 1;
        plunge_format::stderrln!(
            "{:<9}{:>10} {:>10.4} {:>10} {:>10.3} {:>10.3} {:>9.0}",
            "progress",
            p.step,
            p.time_s * 1e3,
            p.time_cap_s * 1e3,
            p.depth_m * 1e3,
            p.vy_m_per_s,
            p.steps_per_s
        );
    }
}
