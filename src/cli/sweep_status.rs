//! The state of a sweep's runs and beds, from its manifest and its recordings alone (so it is the
//! same for a local and a batch sweep): `plunge sweep --status`, and the done-check every task makes.

use std::fmt::Write as _;
use std::path::Path;

use plunge::run::sweep::{distinct_beds, failure_note, SweepJob};
use plunge_tools::output::PartialFile;
use plunge::record::metadata::{OUTCOME, STOP_REASON};
use plunge::record::read::read_bed;
use plunge::run::StopReason;
use plunge_tools::recording::Recording;

/// Where one run of a sweep stands.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// A finished recording with the run's outcome.
    Done,
    /// The run failed, or its recording was left unfinished (killed, timed out, or still running).
    Failed(String),
    /// Nothing written yet.
    Missing,
}

/// An impact recording that exists, was finished (it has its summary) and carries the outcome of
/// a run that ended by a stop rule (a half-written or interrupted run is redone).
fn finished(path: &Path) -> bool {
    let Ok(rec) = Recording::open(path) else { return false };
    let ended = |o: &std::collections::BTreeMap<String, String>| {
        o.get(STOP_REASON).and_then(|r| StopReason::parse(r)).is_some_and(|r| r != StopReason::Interrupted)
    };
    rec.is_finished() && rec.metadata().is_ok_and(|m| m.get(OUTCOME).is_some_and(ended))
}

/// A bed recording that is there and holds a settled bed (see [`read_bed`]).
pub fn bed_ready(path: &Path) -> bool {
    read_bed(path).is_ok()
}

/// The state of `job`'s run.
pub fn run_state(job: &SweepJob) -> RunState {
    if finished(&job.output) {
        return RunState::Done;
    }
    if let Ok(note) = std::fs::read_to_string(failure_note(job)) {
        return RunState::Failed(note.lines().next().unwrap_or("failed").to_string());
    }
    if !job.output.exists() {
        return match PartialFile::leftovers(&job.output).first() {
            Some(partial) => RunState::Failed(format!("unfinished recording {} (killed, timed out, or still running)", partial.display())),
            None => RunState::Missing,
        };
    }
    let why = match Recording::open(&job.output) {
        Ok(rec) if rec.is_finished() => rec
            .metadata()
            .ok()
            .and_then(|m| {
                let o = m.get(OUTCOME)?;
                o.get("error").cloned().or_else(|| o.get(STOP_REASON).map(|r| format!("stopped: {r}")))
            })
            .unwrap_or_else(|| "finished recording without an outcome".into()),
        _ => "unfinished recording (killed, timed out, or still running)".into(),
    };
    RunState::Failed(why)
}

/// Counts of a sweep's states and the report `--status` prints.
pub struct SweepStatus {
    /// Runs done.
    pub done: usize,
    /// Tasks (manifest lines) that failed, with the reason.
    pub failed: Vec<(usize, String)>,
    /// Tasks not started.
    pub missing: Vec<usize>,
    /// Beds prepared, of the distinct beds.
    pub beds_done: usize,
    /// Number of distinct beds.
    pub beds: usize,
}

impl SweepStatus {
    /// Reads the state of every job and bed of a manifest.
    pub fn of(jobs: &[SweepJob]) -> Self {
        let mut status = SweepStatus { done: 0, failed: Vec::new(), missing: Vec::new(), beds_done: 0, beds: 0 };
        for job in jobs {
            match run_state(job) {
                RunState::Done => status.done += 1,
                RunState::Failed(why) => status.failed.push((job.task, why)),
                RunState::Missing => status.missing.push(job.task),
            }
        }
        let beds = distinct_beds(jobs);
        status.beds = beds.len();
        status.beds_done = beds.iter().filter(|b| bed_ready(&b.bed)).count();
        status
    }

    /// Every run is done.
    pub fn complete(&self) -> bool {
        self.failed.is_empty() && self.missing.is_empty()
    }

    /// The tasks still to run (failed and missing), ascending.
    pub fn not_done(&self) -> Vec<usize> {
        let mut tasks: Vec<usize> = self.failed.iter().map(|(t, _)| *t).chain(self.missing.iter().copied()).collect();
        tasks.sort_unstable();
        tasks
    }

    /// The human-readable report: one summary line, then one line per failed task.
    pub fn report(&self, jobs: &[SweepJob]) -> String {
        let mut text = format!(
            "{} runs: {} done, {} failed, {} missing; beds: {} of {} prepared\n",
            jobs.len(),
            self.done,
            self.failed.len(),
            self.missing.len(),
            self.beds_done,
            self.beds
        );
        for (task, why) in &self.failed {
            let _ = writeln!(text, "failed: task {task} ({}): {why}", jobs[*task].output.display());
        }
        if !self.missing.is_empty() {
            let _ = writeln!(text, "missing: tasks {}", super::slurm::array_spec(&self.missing));
        }
        text
    }
}
