//! The state of a sweep's runs and beds, from its manifest and its recordings alone (so it is the
//! same for a local and a batch sweep): `plunge sweep --status`, and the done-check every task makes.

use std::fmt::Write as _;
use std::path::Path;

use plunge::run::sweep::{distinct_beds, failure_note, SweepJob};
use plunge_format::output::PartialFile;
use plunge::record::metadata::{outcome_stop_reason, OUTCOME, STOP_REASON};
use plunge::record::read::read_bed;
use plunge::run::StopReason;
use plunge::record::metadata::flatten;
use plunge::scene::settings;
use plunge::scene::{file::ProjectileFile, Scene, SceneFile};
use plunge_schemas::metadata::{RUN, SCENE, SCENE_IMPACT_SPEED, SCENE_SEED};
use plunge_tools::provenance::{scene_difference, Metadata};
use plunge_format::recording::Recording;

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

/// The scene of one job.
pub fn job_scene(job: &SweepJob) -> anyhow::Result<Scene> {
    let mut file = settings::apply(SceneFile::read(job.scene.as_deref())?, &job.settings)?;
    file.seed = Some(job.seed);
    let p = file.projectile.get_or_insert_with(ProjectileFile::default);
    p.impact_speed_m_per_s = Some(job.impact_speed_m_per_s);
    if let Some(d) = job.projectile_diameter_m {
        p.diameter_m = Some(d);
    }
    if let Some(rho) = job.projectile_density_kg_per_m3 {
        p.density_kg_per_m3 = Some(rho);
    }
    Ok(Scene::try_from(file)?)
}

/// An impact recording that exists, was finished (it has its summary) and carries the outcome of
/// a run that ended by a stop rule (a half-written or interrupted run is redone); its metadata.
fn finished(path: &Path) -> Option<Metadata> {
    let rec = Recording::open(path).ok()?;
    let metadata = rec.metadata().ok()?;
    let ended = outcome_stop_reason(&metadata).is_some_and(|r| r != StopReason::Interrupted);
    (rec.is_finished() && ended).then_some(metadata)
}

/// Why a finished recording is not `job`'s run (the sweep file or its scene changed since it
/// was made): another scene value, speed or seed, or another recording choice; `None` when
/// it is the job's.
fn not_of_job(metadata: &Metadata, job: &SweepJob) -> Option<String> {
    let scene = match job_scene(job) {
        Ok(scene) => scene,
        Err(e) => return Some(format!("the job's scene is not valid now: {}", plunge_format::command_line::error_text(&e))),
    };
    let wanted = flatten(&scene);
    let recorded = metadata.get(SCENE)?;
    for key in [SCENE_SEED, SCENE_IMPACT_SPEED] {
        if recorded.get(key) != wanted.get(key) {
            let show = |m: &std::collections::BTreeMap<String, String>| m.get(key).cloned().unwrap_or_else(|| "absent".into());
            return Some(format!("scene.{key} is {} in the recording and {} in the job", show(recorded), show(&wanted)));
        }
    }
    let job_metadata: Metadata = [(SCENE.to_string(), wanted)].into();
    if let Some(d) = scene_difference(metadata, &job_metadata, &[]) {
        return Some(format!("scene.{} is {} in the recording and {} in the sweep's scene now", d.key, d.first, d.second));
    }
    let options = job.recording.options();
    let run = metadata.get(RUN)?;
    for (key, value) in [("frame_interval_s", options.frame_interval_s), ("sample_interval_s", options.sample_interval_s)] {
        if run.get(key).is_some_and(|v| *v != value.to_string()) {
            return Some(format!("run.{key} is {} in the recording and {value} for the job's recording choice", run[key]));
        }
    }
    None
}

/// Whether `job`'s recording is a finished run of this job stopped by a signal (interrupted),
/// which a sweep rerun continues.
pub fn interrupted_attempt(job: &SweepJob) -> bool {
    let Ok(rec) = Recording::open(&job.output) else { return false };
    let Ok(metadata) = rec.metadata() else { return false };
    let interrupted = outcome_stop_reason(&metadata) == Some(StopReason::Interrupted);
    rec.is_finished() && interrupted && not_of_job(&metadata, job).is_none()
}

/// The newest unfinished `.partial` of `job`'s recording (a killed attempt) that is of this job,
/// which a sweep rerun continues from its last checkpoint.
pub fn killed_attempt(job: &SweepJob) -> Option<std::path::PathBuf> {
    let mut partials = PartialFile::leftovers(&job.output);
    partials.sort_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok());
    partials.into_iter().rev().find(|p| {
        Recording::open_with(p, true).is_ok_and(|rec| !rec.is_finished() && not_of_job(rec.metadata_so_far(), job).is_none())
    })
}

/// A bed recording that is there and holds a settled bed (see [`read_bed`]).
pub fn bed_ready(path: &Path) -> bool {
    read_bed(path).is_ok()
}

/// The state of `job`'s run.
pub fn run_state(job: &SweepJob) -> RunState {
    if let Some(metadata) = finished(&job.output) {
        return match not_of_job(&metadata, job) {
            None => RunState::Done,
            Some(why) => RunState::Failed(format!("stale: the recording is of another job ({why}); the sweep redoes it")),
        };
    }
    if let Ok(note) = std::fs::read_to_string(failure_note(job)) {
        return RunState::Failed(note.lines().next().unwrap_or("failed").to_string());
    }
    if !job.output.exists() {
        return match PartialFile::leftovers(&job.output).first() {
            Some(partial) => RunState::Failed(format!(
                "unfinished recording {} (killed, timed out, stopped by a full disk, or still running; the sweep's log says which)",
                partial.display()
            )),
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
        // Per `[vary]` combination, in manifest order.
        let mut combinations: Vec<&[plunge::scene::settings::Setting]> = Vec::new();
        for job in jobs.iter().filter(|j| !j.combination.is_empty()) {
            if !combinations.contains(&job.combination.as_slice()) {
                combinations.push(&job.combination);
            }
        }
        for combination in combinations {
            let tasks: Vec<usize> = jobs.iter().filter(|j| j.combination == combination).map(|j| j.task).collect();
            let failed = self.failed.iter().filter(|(t, _)| tasks.contains(t)).count();
            let missing = self.missing.iter().filter(|t| tasks.contains(t)).count();
            let _ = writeln!(
                text,
                "  {}: {} runs: {} done, {failed} failed, {missing} missing",
                plunge::run::names::combination_folder_name(combination),
                tasks.len(),
                tasks.len() - failed - missing
            );
        }
        for (task, why) in &self.failed {
            let _ = writeln!(text, "failed: task {task} ({}): {why}", jobs[*task].output.display());
        }
        if !self.missing.is_empty() {
            let _ = writeln!(text, "missing: tasks {}", super::slurm::array_spec(&self.missing));
        }
        text
    }
}
