//! `plunge sweep`: run a sweep's jobs on a local pool (or one job with `--task`, one bed with
//! `--bed-task`), reusing one bed per seed, skipping jobs already done, reporting failures
//! without stopping the others; `--status` reports a sweep folder, `--slurm` writes batch arrays.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::Context;
use plunge::run::sweep::{check_distinct_outputs, distinct_beds, failure_note, Manifest, SweepFile, SweepJob};
use plunge::run::Impact;
use plunge::scene::file::SceneFile;
use plunge::scene::settings::{self, Setting};
use plunge::scene::Scene;
use plunge_format::output::PartialFile;

use super::bed_cache::{prepare_bed, BedCache};
use super::pool::{default_workers, run_pool};
use super::resume::continue_run;
use super::run::{load_bed, record_run};
use super::scene_args::parse_settings;
use super::signals;
use super::slurm::SlurmArgs;
use super::sweep_status::{bed_ready, interrupted_attempt, job_scene, killed_attempt, run_state, RunState, SweepStatus};

/// Run a sweep of impacts.
#[derive(clap::Args, Debug)]
pub struct SweepCmd {
    /// Sweep file (TOML): impact_speeds_m_per_s, projectile_diameters_m, seeds, … (see
    /// fixtures/sweeps/); it (re)writes OUT/manifest.jsonl. Without it, the existing manifest of
    /// OUT is used as it is (it may have been edited).
    sweep: Option<PathBuf>,
    /// Output folder: manifest.jsonl, beds/, runs/ (slurm/ with --slurm).
    #[arg(long, default_value = "sweep-out")]
    out: PathBuf,
    /// Parallel jobs [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only this line of the manifest (0-based), e.g. as one task of a batch array.
    #[arg(long, conflicts_with_all = ["bed_task", "status", "slurm"])]
    task: Option<usize>,
    /// Prepare only the k-th distinct bed of the manifest (0-based), e.g. as one task of a batch array.
    #[arg(long, conflicts_with_all = ["status", "slurm"])]
    bed_task: Option<usize>,
    /// Report the done / failed / missing runs of OUT from its manifest and recordings; exit
    /// status 0 only when every run is done.
    #[arg(long, conflicts_with = "slurm")]
    status: bool,
    /// Keep every bed prepared in this folder under the key of its preparation (the program,
    /// the starting discs, the settling stepper and stop rule), and copy a bed from it instead
    /// of preparing it again when another sweep, or this one before, already did. The Slurm
    /// scripts pass it on.
    /// With a sweep file that has `[vary]`, the cache defaults to OUT/bed-cache, so that the
    /// combinations whose preparation agrees share their beds.
    #[arg(long, value_name = "DIR")]
    bed_cache: Option<PathBuf>,
    /// Set a scene field of every job by its dotted name (`--set contact.stiffness_factor=16`),
    /// as `plunge run --set` does; applied before the job's `[vary]` values. Repeatable; written
    /// into the manifest with the sweep file.
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "sweep")]
    set: Vec<String>,
    #[command(flatten)]
    slurm: SlurmArgs,
}

/// Prepares the bed of `job` unless it is there, settled, or in `cache`; concurrent preparers
/// each write a temporary file renamed into place when finished (as every recording), so a
/// reader never sees half a bed.
fn ensure_bed(job: &SweepJob, cache: Option<&BedCache>) -> anyhow::Result<()> {
    if bed_ready(&job.bed) {
        return Ok(());
    }
    not_interrupted()?;
    let scene = job_scene(job)?;
    let dir = job.bed.parent().context("bed path has no folder")?;
    std::fs::create_dir_all(dir)?;
    let start = std::time::SystemTime::now();
    prepare_bed(&scene, &job.bed, cache)?;
    PartialFile::remove_stale_leftovers(&job.bed, start);
    Ok(())
}

/// The first job of each distinct list of settings, in manifest order.
fn distinct_settings(jobs: &[SweepJob]) -> Vec<&SweepJob> {
    let mut firsts: Vec<&SweepJob> = Vec::new();
    for job in jobs {
        if !firsts.iter().any(|f| f.settings == job.settings) {
            firsts.push(job);
        }
    }
    firsts
}

/// Settings as `KEY=VALUE, …` (or "no settings").
fn describe_settings(settings: &[Setting]) -> String {
    if settings.is_empty() {
        return "no settings".into();
    }
    settings.iter().map(Setting::to_string).collect::<Vec<_>>().join(", ")
}

/// A run a signal stopped is not done: an error (the process then exits 128 + the signal), its
/// recording finished as interrupted for the next sweep to continue.
fn not_stopped(reason: plunge::run::StopReason) -> anyhow::Result<()> {
    anyhow::ensure!(
        reason != plunge::run::StopReason::Interrupted,
        "stopped by {}: its recording is finished as interrupted; run the sweep again to continue it from its last checkpoint",
        signals::name()
    );
    Ok(())
}

/// Refuses to start more work after Ctrl-C.
fn not_interrupted() -> anyhow::Result<()> {
    anyhow::ensure!(!signals::stopped(), "stopped by {}: not started", signals::name());
    Ok(())
}

/// Runs one job (its bed first if needed); `Ok(false)` when it was already done.
fn run_job(job: &SweepJob, cache: Option<&BedCache>) -> anyhow::Result<bool> {
    if run_state(job) == RunState::Done {
        return Ok(false);
    }
    not_interrupted()?;
    ensure_bed(job, cache)?;
    if continue_stopped_attempt(job)? {
        return Ok(true);
    }
    let scene = job_scene(job)?;
    let bed = load_bed(&scene, Some(&job.bed), Path::new("."), false)?;
    if let Some(dir) = job.output.parent() {
        std::fs::create_dir_all(dir)?;
    }
    // No analysis here: plunge-stats reads the recordings afterwards.
    // No progress rows: a pool runs several jobs at once, and the manifest tracks them.
    let start = std::time::SystemTime::now();
    let summary = record_run(&scene, Impact::launch(&scene, &bed.state), &job.output, job.recording.options(), &bed, None)?;
    not_stopped(summary.stop_reason)?;
    // Earlier attempts' cut files are superseded by the whole recording.
    PartialFile::remove_stale_leftovers(&job.output, start);
    Ok(true)
}

/// Continues an earlier attempt at `job` from its last checkpoint instead of starting again:
/// one stopped by a signal (its recording finished as interrupted: Slurm's time limit, a
/// requeue, Ctrl-C), or killed (its unfinished `.partial`), when it is of this job. The whole
/// run is the uninterrupted one bit for bit (`plunge resume`). `Ok(false)`: nothing to continue.
fn continue_stopped_attempt(job: &SweepJob) -> anyhow::Result<bool> {
    let start = std::time::SystemTime::now();
    let from = if interrupted_attempt(job) {
        // The whole run replaces the interrupted one under the job's name.
        let mut stopped = job.output.clone().into_os_string();
        stopped.push(".interrupted");
        let stopped = PathBuf::from(stopped);
        std::fs::rename(&job.output, &stopped).with_context(|| format!("cannot move {} aside to continue it", job.output.display()))?;
        Some((stopped, false))
    } else {
        killed_attempt(job).map(|partial| (partial, true))
    };
    let Some((from, unfinished)) = from else {
        return Ok(false);
    };
    plunge_format::stderrln!("task {}: continuing {} from its last checkpoint", job.task, from.display());
    match continue_run(&from, &job.output, None, unfinished, None).and_then(|(_, summary)| not_stopped(summary.stop_reason)) {
        Ok(()) => {
            PartialFile::remove_stale_leftovers(&job.output, start);
            if !unfinished {
                std::fs::remove_file(&from).with_context(|| format!("cannot remove {}", from.display()))?;
            }
            Ok(true)
        }
        Err(e) if !unfinished => {
            // Put the interrupted recording back: nothing recorded is lost.
            let _ = std::fs::rename(&from, &job.output);
            Err(e)
        }
        Err(e) => {
            plunge_format::stderrln!("task {}: cannot continue {} ({}): running it again", job.task, from.display(), plunge_format::command_line::error_text(&e));
            Ok(false)
        }
    }
}

/// [`run_job`], leaving the error beside the run (for `--status`) when it fails and clearing an
/// old one when it succeeds.
fn run_job_noting_failure(job: &SweepJob, cache: Option<&BedCache>) -> anyhow::Result<bool> {
    let note = failure_note(job);
    match run_job(job, cache) {
        Ok(ran) => {
            if note.exists() {
                std::fs::remove_file(&note).with_context(|| format!("cannot remove {}", note.display()))?;
            }
            Ok(ran)
        }
        Err(e) => {
            if let Some(dir) = note.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            if let Err(write) = PartialFile::write(&note, format!("{}\n", plunge_format::command_line::error_text(&e)).as_bytes()) {
                plunge_format::stderrln!("warning: cannot write {}: {write}", note.display());
            }
            Err(e)
        }
    }
}

/// A unit of local sweep work: preparing distinct bed `k`, or running impact job `j`.
enum Task {
    Bed(usize),
    Impact(usize),
}

/// Sets its flag when dropped: a bed task's "done", however it ends.
struct MarkOnDrop<'a>(&'a OnceLock<()>);

impl Drop for MarkOnDrop<'_> {
    fn drop(&mut self) {
        let _ = self.0.set(());
    }
}

impl SweepCmd {
    pub fn run(self) -> anyhow::Result<()> {
        std::fs::create_dir_all(&self.out).with_context(|| format!("cannot create {}", self.out.display()))?;
        let out = self.out.canonicalize()?;
        let settings = parse_settings(&self.set)?;
        let jobs = match &self.sweep {
            Some(path) => {
                let jobs = SweepFile::from_path(path)?.jobs(&out, &settings);
                // The sweep's scene with each `[vary]` combination (and `--set`) is valid before
                // anything is written or run; a job's own bad projectile or speed fails that job.
                for job in distinct_settings(&jobs) {
                    let file = settings::apply(SceneFile::read(job.scene.as_deref())?, &job.settings)?;
                    Scene::try_from(file).with_context(|| format!("the sweep's scene with {}", describe_settings(&job.settings)))?;
                }
                // Checked before the manifest is written, so a bad sweep file leaves the old one.
                check_distinct_outputs(&jobs)?;
                Manifest::write(&out, &jobs).with_context(|| format!("cannot write {}", Manifest::path(&out).display()))?;
                jobs
            }
            None => {
                let jobs = Manifest::read(&out).context("no sweep file given, so the sweep folder's manifest is needed")?;
                check_distinct_outputs(&jobs)?;
                jobs
            }
        };
        let varies = jobs.iter().any(|j| !j.combination.is_empty());
        let cache_dir = self.bed_cache.clone().or_else(|| varies.then(|| out.join("bed-cache")));
        let cache = cache_dir.as_deref().map(BedCache::open).transpose()?;
        let cache = cache.as_ref();
        if let Some(task) = self.task {
            let job = jobs.get(task).with_context(|| format!("--task {task}: the manifest has {} lines", jobs.len()))?;
            let ran = run_job_noting_failure(job, cache).with_context(|| format!("task {task} ({})", job.output.display()))?;
            plunge_format::stderrln!("task {task}: {} {}", if ran { "done" } else { "already done" }, job.output.display());
            return Ok(());
        }
        let beds = distinct_beds(&jobs);
        if let Some(k) = self.bed_task {
            let job = beds.get(k).with_context(|| format!("--bed-task {k}: the manifest has {} distinct beds", beds.len()))?;
            ensure_bed(job, cache).with_context(|| format!("bed task {k} ({})", job.bed.display()))?;
            plunge_format::stderrln!("bed task {k}: done {}", job.bed.display());
            return Ok(());
        }
        if self.status || self.slurm.slurm {
            let status = SweepStatus::of(&jobs);
            if self.slurm.slurm {
                let all_beds: Vec<usize> = (0..beds.len()).collect();
                let all_runs: Vec<usize> = (0..jobs.len()).collect();
                let (bed_tasks, run_tasks) = if self.slurm.only_missing {
                    let missing_beds = all_beds.into_iter().filter(|&k| !bed_ready(&beds[k].bed)).collect();
                    (missing_beds, status.not_done())
                } else {
                    (all_beds, all_runs)
                };
                return self.slurm.write_and_submit(&out, cache.map(BedCache::dir), &bed_tasks, &run_tasks);
            }
            plunge_format::stdout!("{}", status.report(&jobs));
            anyhow::ensure!(status.complete(), "the sweep is not complete ({} runs to do)", status.not_done().len());
            return Ok(());
        }
        self.run_locally(&jobs, &beds, &out, cache)
    }

    /// Runs every job on a pool of local workers, the beds first (see [`Task`]).
    fn run_locally(&self, jobs: &[SweepJob], beds: &[&SweepJob], out: &Path, cache: Option<&BedCache>) -> anyhow::Result<()> {
        let workers = self.jobs.unwrap_or_else(default_workers).max(1);
        plunge_format::stderrln!("{} jobs on {workers} workers; manifest {}", jobs.len(), Manifest::path(out).display());
        let bar = indicatif::ProgressBar::new((beds.len() + jobs.len()) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let report = |job: &SweepJob, result: anyhow::Result<bool>| {
            bar.inc(1);
            result.map_err(|e| {
                // Printed whether or not stderr is a terminal (a hidden bar drops println).
                bar.suspend(|| plunge_format::stderrln!("failed: task {} ({}): {}", job.task, job.output.display(), plunge_format::command_line::error_text(&e)));
                job.task
            })
        };
        // One list, the beds first: a worker done with its beds starts impacts on the beds
        // ready while the other still prepares; an impact whose bed is being prepared waits
        // for it instead of preparing it too (only a failed bed is tried again, by its runs).
        let prepared: Vec<OnceLock<()>> = beds.iter().map(|_| OnceLock::new()).collect();
        let bed_of: Vec<usize> = jobs.iter().map(|j| beds.iter().position(|b| b.bed == j.bed).expect("every job's bed is listed")).collect();
        // With `[vary]`, one combination after the other (its beds, then its impacts), so that a
        // stopped sweep leaves whole combinations behind it.
        let combination_of = |job: &SweepJob| jobs.iter().position(|j| j.combination == job.combination).unwrap_or(0);
        let mut tasks: Vec<(usize, Task)> = (0..beds.len())
            .map(|k| (combination_of(beds[k]), Task::Bed(k)))
            .chain((0..jobs.len()).map(|j| (combination_of(&jobs[j]), Task::Impact(j))))
            .collect();
        tasks.sort_by_key(|(combination, task)| (*combination, matches!(task, Task::Impact(_))));
        let tasks: Vec<Task> = tasks.into_iter().map(|(_, task)| task).collect();
        bar.set_message("beds, then impacts");
        let results = run_pool(&tasks, workers, |task| match *task {
            Task::Bed(k) => {
                // Marked prepared even if it fails or panics, so that no impact waits forever.
                let _mark = MarkOnDrop(&prepared[k]);
                report(beds[k], ensure_bed(beds[k], cache).map(|()| true))
            }
            Task::Impact(j) => {
                // A failed bed is retried (and its error noted) by the run itself.
                prepared[bed_of[j]].wait();
                report(&jobs[j], run_job_noting_failure(&jobs[j], cache))
            }
        });
        bar.finish_with_message("done");
        let mut failures: Vec<usize> = results.into_iter().filter_map(Result::err).collect();
        failures.sort_unstable();
        failures.dedup();
        if failures.is_empty() {
            let out = out.display();
            let analyse = if jobs.iter().any(|j| !j.combination.is_empty()) { format!("plunge-stats --compare {out}/*/runs/*.mcap") } else { format!("plunge-stats {out}/runs/*.mcap") };
            plunge_format::stderrln!("all {} jobs done; analyse with: {analyse}", jobs.len());
            Ok(())
        } else {
            anyhow::bail!("{} of {} jobs failed (tasks {:?}); rerun the sweep to retry them", failures.len(), jobs.len(), failures)
        }
    }
}
