//! `plunge sweep`: run a sweep's jobs on a local pool (or one job with `--task`), reusing one
//! bed per seed, skipping jobs already done, reporting failures without stopping the others.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::Context;
use plunge::run::sweep::{SweepFile, SweepJob};
use plunge::run::Impact;
use plunge::scene::file::{ProjectileFile, SceneFile};
use plunge::scene::{Scene, SceneError};
use plunge_tools::recording::Recording;

use super::record_args::RecordArgs;
use super::run::{load_bed, record_and_analyse};

/// Run a sweep of impacts.
#[derive(clap::Args, Debug)]
pub struct SweepCmd {
    /// Sweep file (TOML): impact_speeds_m_per_s, projectile_diameters_m, seeds, … (see
    /// fixtures/sweeps/).
    sweep: PathBuf,
    /// Output folder: manifest.jsonl, beds/, runs/.
    #[arg(long, default_value = "sweep-out")]
    out: PathBuf,
    /// Parallel jobs [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only this line of the manifest (0-based), e.g. as one task of a batch array.
    #[arg(long)]
    task: Option<usize>,
}

/// The scene of one job.
fn job_scene(job: &SweepJob) -> anyhow::Result<Scene> {
    let mut file: SceneFile = match &job.scene {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
            toml::from_str(&text).map_err(|e| SceneError::Parse { path: path.display().to_string(), message: e.to_string() })?
        }
        None => SceneFile::default(),
    };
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

/// A recording that exists and was finished: a done job (a half-written one is redone).
fn finished(path: &Path, needs_outcome: bool) -> bool {
    let Ok(rec) = Recording::open(path) else { return false };
    if !rec.is_finished() {
        return false;
    }
    !needs_outcome
        || rec.metadata().is_ok_and(|m| m.get("outcome").is_some_and(|o| o.contains_key("stop_reason")))
}

/// Prepares the bed of `job` unless it exists; concurrent preparers write to their own
/// temporary file and rename it into place, so a reader never sees half a bed.
fn ensure_bed(job: &SweepJob) -> anyhow::Result<()> {
    if finished(&job.bed, false) {
        return Ok(());
    }
    let scene = job_scene(job)?;
    let dir = job.bed.parent().context("bed path has no folder")?;
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(
        ".{}.{}-{:?}.tmp",
        job.bed.file_name().and_then(|n| n.to_str()).unwrap_or("bed"),
        std::process::id(),
        std::thread::current().id()
    ));
    super::prepare::prepare_and_write(&scene, &tmp, &RecordArgs::default(), false)?;
    std::fs::rename(&tmp, &job.bed)?;
    Ok(())
}

/// Runs one job (its bed first if needed); `Ok(false)` when it was already done.
fn run_job(job: &SweepJob) -> anyhow::Result<bool> {
    if finished(&job.output, true) {
        return Ok(false);
    }
    ensure_bed(job)?;
    let scene = job_scene(job)?;
    let (bed, bed_path) = load_bed(&scene, Some(&job.bed), Path::new("."), &RecordArgs::default())?;
    if let Some(dir) = job.output.parent() {
        std::fs::create_dir_all(dir)?;
    }
    record_and_analyse(&scene, Impact::launch(&scene, &bed), &job.output, &RecordArgs::default(), &bed_path)?;
    Ok(true)
}

impl SweepCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let sweep = SweepFile::from_path(&self.sweep)?;
        std::fs::create_dir_all(&self.out).with_context(|| format!("cannot create {}", self.out.display()))?;
        let out = self.out.canonicalize()?;
        let jobs = sweep.jobs(&out);
        let manifest = out.join("manifest.jsonl");
        let mut text = String::new();
        for job in &jobs {
            text += &serde_json::to_string(job)?;
            text.push('\n');
        }
        std::fs::write(&manifest, text).with_context(|| format!("cannot write {}", manifest.display()))?;
        if let Some(task) = self.task {
            let job = jobs.get(task).with_context(|| format!("--task {task}: the manifest has {} lines", jobs.len()))?;
            let ran = run_job(job).with_context(|| format!("task {task} ({})", job.output.display()))?;
            eprintln!("task {task}: {} {}", if ran { "done" } else { "already done" }, job.output.display());
            return Ok(());
        }
        let workers = self.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
        eprintln!("{} jobs on {workers} workers; manifest {}", jobs.len(), manifest.display());
        // Beds first, one per seed, so that no two workers pour the same bed.
        let mut beds: Vec<&SweepJob> = Vec::new();
        for job in &jobs {
            if !beds.iter().any(|b| b.bed == job.bed) {
                beds.push(job);
            }
        }
        let bar = indicatif::ProgressBar::new((beds.len() + jobs.len()) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let failures = Mutex::new(Vec::new());
        let pool = |items: &[&SweepJob], work: &(dyn Fn(&SweepJob) -> anyhow::Result<bool> + Sync)| {
            let next = AtomicUsize::new(0);
            std::thread::scope(|s| {
                for _ in 0..workers {
                    s.spawn(|| loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(job) = items.get(k) else { break };
                        if let Err(e) = work(job) {
                            // Printed whether or not stderr is a terminal (a hidden bar drops println).
                            bar.suspend(|| eprintln!("failed: task {} ({}): {e:#}", job.task, job.output.display()));
                            if let Ok(mut f) = failures.lock() {
                                f.push(job.task);
                            }
                        }
                        bar.inc(1);
                    });
                }
            });
        };
        bar.set_message("beds");
        pool(&beds, &|job| ensure_bed(job).map(|()| true));
        bar.set_message("impacts");
        let all: Vec<&SweepJob> = jobs.iter().collect();
        pool(&all, &run_job);
        bar.finish_with_message("done");
        let failures = failures.into_inner().unwrap_or_default();
        let mut stderr = std::io::stderr();
        if failures.is_empty() {
            writeln!(stderr, "all {} jobs done; analyse with: plunge-stats {}/runs/*.mcap", jobs.len(), out.display())?;
            Ok(())
        } else {
            anyhow::bail!("{} of {} jobs failed (tasks {:?}); rerun the sweep to retry them", failures.len(), jobs.len(), failures)
        }
    }
}
