//! `plunge accuracy`: speed against error. Runs an ensemble of beds × impact speeds at several
//! settings (time steps N = t_c/dt, contact stiffnesses) and compares each setting's
//! ensemble-mean max depth with the reference setting's (the scene's own dt), beside the
//! reference ensemble's own 95 % CI, with the wall time per run. Writes a JSON file, a Markdown
//! table and a log-log plot of error against wall time.

use std::fmt::Write as _;
use std::collections::{BTreeMap, HashMap};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use anyhow::Context;
use plunge::bed::BedState;
use plunge::run::{Impact, RunSummary, StopReason};
use plunge::scene::file::{ContactsFile, ProjectileFile, SceneFile, SleepFile, TimeFile};
use plunge::scene::Scene;
use plunge_format::output::PartialFile;
use plunge_tools::plot::{loglog_curves, Curve};
use plunge_tools::stats::{percentile_interval, power_law, t95, Interval, BOOTSTRAP_RESAMPLES};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::pool::{default_workers, run_pool};
use super::bed_cache::{prepare_bed, BedCache};
use super::run::load_bed;
use super::signals;

/// Measure speed against error on an ensemble of beds.
#[derive(clap::Args, Debug)]
pub struct AccuracyCmd {
    /// Base scene TOML [default: the `paper` preset]; its own dt is the reference setting.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Set a field of the base scene by its dotted name (`--set contact.bed_bed.friction_coefficient=0.3`),
    /// as `plunge run --set` does. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Bed seeds of the ensemble.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5")]
    seeds: Vec<u64>,
    /// Impact speeds (m/s).
    #[arg(long = "impact-speeds-m-per-s", value_delimiter = ',', default_value = "5,35,65", allow_hyphen_values = true, value_parser = super::scene_args::positive_speed)]
    impact_speeds_m_per_s: Vec<f64>,
    /// Projectile diameters (m) [default: the scene's].
    #[arg(long = "projectile-diameters-m", value_delimiter = ',')]
    projectile_diameters_m: Vec<f64>,
    /// Time steps to compare, as N = t_c,min/dt (dimensionless).
    #[arg(long, value_delimiter = ',', default_value = "200,100,50,25,10")]
    steps_per_contact: Vec<f64>,
    /// Contact-stiffness factors f to compare: k_n and k_t × f, c_n × √f (same damping ratio
    /// and restitution) for bed–bed (also projectile–bed) and wall contacts, each at
    /// N = --stiffness-steps-per-contact, on beds settled with those contacts. The flag
    /// without a value: none.
    #[arg(long, value_delimiter = ',', num_args = 0.., default_value = "4,16")]
    stiffness_factors: Vec<f64>,
    /// N = t_c,min/dt of the stiffness settings.
    #[arg(long, default_value_t = 100.0)]
    stiffness_steps_per_contact: f64,
    /// Time steps N = t_c,min/dt at which to run with sleeping discs on (the scene's `[sleep]`
    /// thresholds), each compared with the same N without sleeping (dimensionless). The flag
    /// without a value: none.
    #[arg(long, value_delimiter = ',', num_args = 0.., default_value = "200,50")]
    sleep_steps_per_contact: Vec<f64>,
    /// Output folder: beds/ (prepared when missing, reused otherwise), runs.jsonl (one line per
    /// finished run; a rerun reuses the runs it lists, so a stopped study goes on where it
    /// stopped), accuracy.json, accuracy.md, accuracy-error-vs-time.svg.
    #[arg(long, default_value = "accuracy-out")]
    out: PathBuf,
    /// Parallel runs [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
    /// Copy beds from this bed cache, and keep the ones prepared here in it (as `plunge sweep
    /// --bed-cache`: a study and a sweep of the same preparation share their beds).
    #[arg(long, value_name = "DIR")]
    bed_cache: Option<PathBuf>,
}

/// One setting: a name and the scene file it runs.
struct Setting {
    label: String,
    /// A time-step setting (a candidate for the default N), not a physics change.
    is_time_step: bool,
    file: SceneFile,
    /// Which beds it runs on: settings with other contacts have beds settled with them
    /// (`bed-<tag>seed<N>.mcap`), the others share the base beds (empty tag).
    bed_tag: String,
    /// For a speed-up: the label of the same setting without it.
    without: Option<String>,
}

/// One run to do: a setting on a bed at one speed and projectile size.
struct WorkItem {
    setting: usize,
    speed: f64,
    diameter: f64,
    /// Index into the seeds.
    bed: usize,
    scene: Scene,
    /// What identifies the run in the journal ([`run_key`]).
    key: String,
}

/// One run's result.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct RunResult {
    /// The run's identity: [`run_key`] of its scene.
    key: String,
    setting: String,
    seed: u64,
    impact_speed_m_per_s: f64,
    projectile_diameter_m: f64,
    dt_s: f64,
    steps_per_contact: f64,
    max_depth_m: f64,
    final_depth_m: f64,
    arrested: bool,
    steps: u64,
    wall_time_s: f64,
    max_overlap_ratio: f64,
    energy_balance_error: f64,
    mean_asleep_fraction: f64,
}

/// One row of the table: a setting at one speed, against the reference at that speed.
#[derive(Clone, Debug, Serialize)]
struct Row {
    setting: String,
    /// The setting it is compared with: the reference, or the same setting without a speed-up.
    compared_with: String,
    impact_speed_m_per_s: f64,
    projectile_diameter_m: f64,
    steps_per_contact: f64,
    runs: usize,
    /// Beds where the runs of both arrested (the paired comparison's n).
    pairs: usize,
    mean_max_depth_m: f64,
    /// Half-width of the 95 % CI of the mean (m).
    ci95_half_width_max_depth_m: f64,
    /// (mean − reference mean) / reference mean.
    relative_error: f64,
    /// Mean paired (same-bed) difference over the [`pairs`](Self::pairs), relative to their
    /// reference mean: the bias.
    paired_relative_error: f64,
    /// 95 % CI half-width of that mean, relative to the same reference mean.
    paired_ci95_relative: f64,
    /// |mean − reference mean| ≤ the reference ensemble's 95 % CI half-width.
    inside_reference_ci: bool,
    /// Runs not arrested before the time cap, and their mean final-depth error (relative).
    not_arrested: usize,
    final_depth_relative_error: Option<f64>,
    mean_wall_time_s: f64,
    /// Mean wall time of the compared-with runs at this speed / this setting's.
    speed_up: f64,
    mean_max_overlap_ratio: f64,
    /// Mean |energy balance error| over the runs (relative to the launch energy).
    mean_energy_balance_error: f64,
    /// Mean steps per run.
    mean_steps: f64,
    /// Mean fraction of the bed asleep over a run.
    mean_asleep_fraction: f64,
}

/// Mean and 95 % CI half-width (Student t) of `x`.
fn mean_ci(x: &[f64]) -> (f64, f64) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    if n < 2 {
        // No spread from one run: nothing can be "inside" it.
        return (mean, f64::NAN);
    }
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, t95(n - 1) * (var / n as f64).sqrt())
}

/// The runs of `label` at `speed` and `diameter` against those of `against` on the same beds
/// (paired by seed).
fn compare(results: &[RunResult], label: &str, against: &str, speed: f64, diameter: f64) -> Row {
    let of = |label: &str| -> BTreeMap<u64, &RunResult> {
        results
            .iter()
            .filter(|r| r.setting == label && r.impact_speed_m_per_s == speed && r.projectile_diameter_m == diameter)
            .map(|r| (r.seed, r))
            .collect()
    };
    let (runs, reference) = (of(label), of(against));
    let pairs: Vec<(&RunResult, &RunResult)> = runs.iter().filter_map(|(seed, r)| Some((*r, *reference.get(seed)?))).collect();
    let runs: Vec<&RunResult> = runs.into_values().collect();
    let reference: Vec<&RunResult> = reference.into_values().collect();
    let depths: Vec<f64> = runs.iter().map(|r| r.max_depth_m).collect();
    let (ref_mean, ref_ci) = mean_ci(&reference.iter().map(|r| r.max_depth_m).collect::<Vec<_>>());
    let (mean, ci) = mean_ci(&depths);
    // The bias of the depth the statistics use: a run still sinking at the time cap has no
    // penetration depth (plunge-stats leaves it out of its fits), and its depth at the cap
    // carries the creep's chaos, not the step's error.
    let arrested: Vec<&(&RunResult, &RunResult)> = pairs.iter().filter(|(r, q)| r.arrested && q.arrested).collect();
    let arrested_ref_mean = arrested.iter().map(|(_, q)| q.max_depth_m).sum::<f64>() / arrested.len() as f64;
    let paired: Vec<f64> = arrested.iter().map(|(r, q)| (r.max_depth_m - q.max_depth_m) / arrested_ref_mean).collect();
    let (paired_mean, paired_ci) = mean_ci(&paired);
    let both_capped: Vec<(f64, f64)> =
        pairs.iter().filter(|(r, q)| !r.arrested && !q.arrested).map(|(r, q)| (r.final_depth_m, q.final_depth_m)).collect();
    let final_error = (!both_capped.is_empty()).then(|| {
        let m = both_capped.iter().map(|p| p.0).sum::<f64>();
        let q = both_capped.iter().map(|p| p.1).sum::<f64>();
        (m - q) / q
    });
    let mean_of = |runs: &[&RunResult], f: fn(&RunResult) -> f64| runs.iter().map(|r| f(r)).sum::<f64>() / runs.len() as f64;
    Row {
        setting: label.to_string(),
        compared_with: against.to_string(),
        impact_speed_m_per_s: speed,
        projectile_diameter_m: diameter,
        steps_per_contact: runs.first().map_or(f64::NAN, |r| r.steps_per_contact),
        runs: runs.len(),
        pairs: arrested.len(),
        mean_max_depth_m: mean,
        ci95_half_width_max_depth_m: ci,
        relative_error: (mean - ref_mean) / ref_mean,
        paired_relative_error: paired_mean,
        paired_ci95_relative: paired_ci,
        inside_reference_ci: (mean - ref_mean).abs() <= ref_ci,
        not_arrested: runs.iter().filter(|r| !r.arrested).count(),
        final_depth_relative_error: final_error,
        mean_wall_time_s: mean_of(&runs, |r| r.wall_time_s),
        speed_up: mean_of(&reference, |r| r.wall_time_s) / mean_of(&runs, |r| r.wall_time_s),
        mean_max_overlap_ratio: mean_of(&runs, |r| r.max_overlap_ratio),
        mean_energy_balance_error: mean_of(&runs, |r| r.energy_balance_error.abs()),
        mean_steps: mean_of(&runs, |r| r.steps as f64),
        mean_asleep_fraction: mean_of(&runs, |r| r.mean_asleep_fraction),
    }
}

/// Whether a row's paired 95 % CI of the bias lies inside ±`bound` (relative): the step's
/// bias is shown to be smaller than `bound`, not merely not shown to be larger.
fn bias_within(row: &Row, bound: f64) -> bool {
    row.pairs >= 2 && row.paired_relative_error.abs() + row.paired_ci95_relative <= bound
}

/// The exponent b of depth = A·v^b at one setting and projectile size.
#[derive(Clone, Debug, Serialize)]
struct ExponentRow {
    setting: String,
    projectile_diameter_m: f64,
    steps_per_contact: f64,
    /// Beds with a run at every speed, in the fit and the bootstrap.
    beds: usize,
    /// Log-space least-squares exponent of the ensemble-mean max depths (every run counted:
    /// the same definition at every step, so the pairs compare like with like).
    exponent: f64,
    /// 95 % bootstrap CI of b over beds (2.5 and 97.5 percentiles).
    exponent_ci95: Option<Interval>,
    /// b − b of the reference, and its 95 % CI from the same resamples (paired by bed).
    difference_from_reference: f64,
    difference_ci95: Option<Interval>,
}

/// b per setting and size, with bootstrap CIs over beds; each resample draws beds once and
/// fits every setting on them, so the difference from the reference is paired.
fn exponent_rows(settings: &[Setting], diameters: &[f64], results: &[RunResult]) -> Vec<ExponentRow> {
    let mut rows = Vec::new();
    for &diameter in diameters {
        // depth[setting][seed][speed]
        let mut speeds: Vec<f64> = results.iter().filter(|r| r.projectile_diameter_m == diameter).map(|r| r.impact_speed_m_per_s).collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        if speeds.len() < 2 {
            continue;
        }
        let table: Vec<BTreeMap<u64, Vec<f64>>> = settings
            .iter()
            .map(|s| {
                let mut by_seed: BTreeMap<u64, Vec<Option<f64>>> = BTreeMap::new();
                for r in results.iter().filter(|r| r.setting == s.label && r.projectile_diameter_m == diameter) {
                    let k = speeds.iter().position(|v| *v == r.impact_speed_m_per_s).expect("speed listed");
                    by_seed.entry(r.seed).or_insert_with(|| vec![None; speeds.len()])[k] = Some(r.max_depth_m);
                }
                by_seed.into_iter().filter_map(|(seed, d)| Some((seed, d.into_iter().collect::<Option<Vec<f64>>>()?))).collect()
            })
            .collect();
        // Beds every setting has complete.
        let beds: Vec<u64> = table[0].keys().copied().filter(|seed| table.iter().all(|t| t.contains_key(seed))).collect();
        if beds.len() < 2 {
            continue;
        }
        let fit = |t: &BTreeMap<u64, Vec<f64>>, draw: &[u64]| -> f64 {
            let means: Vec<(f64, f64)> =
                speeds.iter().enumerate().map(|(k, v)| (*v, draw.iter().map(|s| t[s][k]).sum::<f64>() / draw.len() as f64)).collect();
            power_law(&means).map_or(f64::NAN, |(_, b, _)| b)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let draws: Vec<Vec<u64>> =
            (0..BOOTSTRAP_RESAMPLES).map(|_| (0..beds.len()).map(|_| beds[rng.random_range(0..beds.len())]).collect()).collect();
        let reference: Vec<f64> = draws.iter().map(|d| fit(&table[0], d)).collect();
        for (s, setting) in settings.iter().enumerate() {
            let b = fit(&table[s], &beds);
            let resampled: Vec<f64> = draws.iter().map(|d| fit(&table[s], d)).collect();
            let differences: Vec<f64> = resampled.iter().zip(&reference).map(|(b, r)| b - r).collect();
            rows.push(ExponentRow {
                setting: setting.label.clone(),
                projectile_diameter_m: diameter,
                steps_per_contact: results.iter().find(|r| r.setting == setting.label).map_or(f64::NAN, |r| r.steps_per_contact),
                beds: beds.len(),
                exponent: b,
                exponent_ci95: percentile_interval(resampled),
                difference_from_reference: b - fit(&table[0], &beds),
                difference_ci95: percentile_interval(differences),
            });
        }
    }
    rows
}

/// Name of the journal of finished runs in the output folder.
const JOURNAL_FILE: &str = "runs.jsonl";

/// A run's identity: SHA-256 of its whole scene (every physics, launch, step and seed value),
/// so a journal line is reused only by the very same run.
fn run_key(scene: &Scene) -> anyhow::Result<String> {
    let text = serde_json::to_string(&scene.effective_file)?;
    Ok(Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect())
}

/// The journal of finished runs: one JSON line per run, appended as each run ends.
struct Journal {
    path: PathBuf,
    done: HashMap<String, RunResult>,
    file: Mutex<std::fs::File>,
}

impl Journal {
    /// Reads the finished runs and opens the file for appending. A last line without its
    /// newline (a run killed while its line was written) is dropped and reported; any other
    /// unreadable line is an error naming it.
    fn open(path: &Path) -> anyhow::Result<Self> {
        let mut done = HashMap::new();
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        let mut whole = text.len();
        if !text.is_empty() && !text.ends_with('\n') {
            whole = text.rfind('\n').map_or(0, |i| i + 1);
            plunge_format::stderrln!("{}: line {} is cut (a stopped run): dropped", path.display(), text[..whole].lines().count() + 1);
        }
        for (n, line) in text[..whole].lines().enumerate() {
            let run: RunResult =
                serde_json::from_str(line).with_context(|| format!("{}: line {} is not a run of `plunge accuracy`", path.display(), n + 1))?;
            done.insert(run.key.clone(), run);
        }
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(path).with_context(|| format!("cannot open {}", path.display()))?;
        if whole < text.len() {
            file.set_len(whole as u64).with_context(|| format!("cannot cut {}", path.display()))?;
        }
        file.flush()?;
        Ok(Journal { path: path.to_path_buf(), done, file: Mutex::new(file) })
    }

    /// Appends one finished run as one line.
    fn append(&self, run: &RunResult) -> anyhow::Result<()> {
        let mut line = serde_json::to_string(run)?;
        line.push('\n');
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        file.write_all(line.as_bytes()).with_context(|| format!("cannot write {}", self.path.display()))
    }
}

impl AccuracyCmd {
    /// The reference, the time-step settings and the stiffness settings, as scene files.
    fn settings(&self, base: &Scene) -> Vec<Setting> {
        let file = base.effective_file.clone();
        let with_time = |time: TimeFile| {
            let mut f = file.clone();
            let allow = f.time.as_ref().and_then(|t| t.allow_unstable_dt);
            let skin = f.time.as_ref().and_then(|t| t.skin_m);
            f.time = Some(TimeFile { allow_unstable_dt: allow, skin_m: skin, ..time });
            f
        };
        let mut settings = vec![Setting {
            label: format!("reference (dt = {:.4e} s)", base.time.dt_s),
            is_time_step: true,
            file: with_time(TimeFile { dt_s: Some(base.time.dt_s), ..TimeFile::default() }),
            bed_tag: String::new(),
            without: None,
        }];
        for &n in &self.steps_per_contact {
            settings.push(Setting {
                label: format!("N = {n}"),
                is_time_step: true,
                file: with_time(TimeFile { steps_per_contact: Some(n), ..TimeFile::default() }),
                bed_tag: String::new(),
                without: None,
            });
        }
        for &f in &self.stiffness_factors {
            let mut stiff = with_time(TimeFile { steps_per_contact: Some(self.stiffness_steps_per_contact), ..TimeFile::default() });
            // On top of the base scene's own factor: every law, the projectile's included.
            let contact = stiff.contact.get_or_insert_with(ContactsFile::default);
            contact.stiffness_factor = Some(base.contact.stiffness_factor * f);
            settings.push(Setting {
                label: format!("k × {f}, N = {}", self.stiffness_steps_per_contact),
                is_time_step: false,
                file: stiff,
                bed_tag: format!("k{f}-"),
                without: None,
            });
        }
        for &n in &self.sleep_steps_per_contact {
            let mut f = with_time(TimeFile { steps_per_contact: Some(n), ..TimeFile::default() });
            f.sleep.get_or_insert_with(SleepFile::default).enabled = Some(true);
            settings.push(Setting {
                label: format!("sleeping, N = {n}"),
                is_time_step: false,
                file: f,
                bed_tag: String::new(),
                without: Some(format!("N = {n}")),
            });
        }
        settings
    }

    pub fn run(self) -> anyhow::Result<()> {
        let overrides = super::scene_args::parse_settings(&self.set)?;
        let base_file = plunge::scene::settings::apply(SceneFile::read(self.scene.as_deref())?, &overrides)?;
        let base = Scene::try_from(base_file.clone())?;
        let settings = self.settings(&base);
        let diameters = self.diameters(&base);
        let scene_of = |setting: &Setting, seed: u64, speed: f64, diameter: f64| -> anyhow::Result<Scene> {
            let mut f = setting.file.clone();
            f.seed = Some(seed);
            let projectile = f.projectile.get_or_insert_with(ProjectileFile::default);
            projectile.impact_speed_m_per_s = Some(speed);
            projectile.diameter_m = Some(diameter);
            Scene::try_from(f).with_context(|| format!("setting {}", setting.label))
        };
        // Validate every setting before any work.
        for s in &settings {
            for &d in &diameters {
                scene_of(s, self.seeds[0], self.impact_speeds_m_per_s[0], d)?;
            }
            if let Some(without) = &s.without {
                anyhow::ensure!(
                    settings.iter().any(|t| &t.label == without),
                    "setting {} needs {without} to compare with: add it to --steps-per-contact",
                    s.label
                );
            }
        }
        let beds_dir = self.out.join("beds");
        std::fs::create_dir_all(&beds_dir).with_context(|| format!("cannot create {}", beds_dir.display()))?;
        let workers = self.jobs.unwrap_or_else(default_workers).max(1);
        let cache = self.bed_cache.as_deref().map(BedCache::open).transpose()?;
        // One bed per seed and contact law: a bed settled with softer springs would start
        // pre-stressed under stiffer ones. Beds are prepared (or loaded) when a run first needs
        // them, so a long study has whole beds' worth of pairs early.
        let mut tags: Vec<&Setting> = Vec::new();
        for s in &settings {
            if !tags.iter().any(|t| t.bed_tag == s.bed_tag) {
                tags.push(s);
            }
        }
        let beds: Vec<OnceLock<Result<BedState, String>>> = (0..tags.len() * self.seeds.len()).map(|_| OnceLock::new()).collect();
        let bed_of = |setting: &Setting, b: usize| -> anyhow::Result<&BedState> {
            let t = tags.iter().position(|t| t.bed_tag == setting.bed_tag).expect("every tag has beds");
            let seed = self.seeds[b];
            let bed = beds[t * self.seeds.len() + b].get_or_init(|| {
                let prepare = || -> anyhow::Result<BedState> {
                    let mut f = tags[t].file.clone();
                    f.seed = Some(seed);
                    let scene = Scene::try_from(f)?;
                    let path = beds_dir.join(format!("bed-{}seed{seed}.mcap", tags[t].bed_tag));
                    if !path.exists() {
                        prepare_bed(&scene, &path, cache.as_ref())?;
                    }
                    Ok(load_bed(&scene, Some(&path), &beds_dir, false)?.state)
                };
                prepare().map_err(|e| plunge_format::command_line::error_text(&e))
            });
            bed.as_ref().map_err(|e| anyhow::anyhow!("bed of seed {seed}: {e}"))
        };
        // Bed-major order: every setting, speed and size of a bed before the next bed.
        let mut work = Vec::new();
        for b in 0..self.seeds.len() {
            for &diameter in &diameters {
                for &speed in &self.impact_speeds_m_per_s {
                    for (s, setting) in settings.iter().enumerate() {
                        let scene = scene_of(setting, self.seeds[b], speed, diameter)?;
                        work.push(WorkItem { setting: s, speed, diameter, bed: b, key: run_key(&scene)?, scene });
                    }
                }
            }
        }
        let journal = Journal::open(&self.out.join(JOURNAL_FILE))?;
        let reused = work.iter().filter(|w| journal.done.contains_key(&w.key)).count();
        if reused > 0 {
            plunge_format::stderrln!("{reused} of {} runs already in {}: reused", work.len(), journal.path.display());
        }
        let bar = indicatif::ProgressBar::new(work.len() as u64);
        bar.inc(reused as u64);
        let results = run_pool(&work, workers, |item| -> anyhow::Result<RunResult> {
            if let Some(done) = journal.done.get(&item.key) {
                return Ok(done.clone());
            }
            let setting = &settings[item.setting];
            let summary: RunSummary = Impact::launch(&item.scene, bed_of(setting, item.bed)?).run(&mut (), signals::stop_flag())?;
            anyhow::ensure!(summary.stop_reason != StopReason::Interrupted, "stopped by {}", signals::name());
            let result = RunResult {
                key: item.key.clone(),
                setting: setting.label.clone(),
                seed: self.seeds[item.bed],
                impact_speed_m_per_s: item.speed,
                projectile_diameter_m: item.diameter,
                dt_s: summary.dt_s,
                steps_per_contact: summary.steps_per_contact,
                max_depth_m: summary.max_depth_m,
                final_depth_m: summary.final_depth_m,
                arrested: summary.stop_reason.depth_is_measured(),
                steps: summary.steps,
                wall_time_s: summary.wall_time_s,
                max_overlap_ratio: summary.max_overlap_ratio,
                energy_balance_error: summary.energy_balance_error,
                mean_asleep_fraction: summary.mean_asleep_fraction,
            };
            journal.append(&result)?;
            bar.inc(1);
            Ok(result)
        });
        bar.finish_and_clear();
        let results = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
        let rows = self.rows(&settings, &diameters, &results);
        let speed_ups = self.speed_up_rows(&settings, &diameters, &results);
        let exponents = exponent_rows(&settings, &diameters, &results);
        let chosen = choose(&settings, &rows);
        self.write_outputs(&base, &settings, &results, &rows, &speed_ups, &exponents, chosen.as_deref())
    }

    /// The projectile diameters of the study: the flag's, or the scene's own.
    fn diameters(&self, base: &Scene) -> Vec<f64> {
        if self.projectile_diameters_m.is_empty() {
            vec![base.projectile.radius_m * 2.0]
        } else {
            self.projectile_diameters_m.clone()
        }
    }

    /// The table: each setting at each size and speed against the reference there.
    fn rows(&self, settings: &[Setting], diameters: &[f64], results: &[RunResult]) -> Vec<Row> {
        let reference = &settings[0].label;
        settings.iter().flat_map(|s| self.cells(diameters).into_iter().map(move |(d, v)| compare(results, &s.label, reference, v, d))).collect()
    }

    /// Each speed-up at each size and speed against the same setting without it.
    fn speed_up_rows(&self, settings: &[Setting], diameters: &[f64], results: &[RunResult]) -> Vec<Row> {
        settings
            .iter()
            .filter_map(|s| s.without.as_ref().map(|without| (s, without)))
            .flat_map(|(s, without)| self.cells(diameters).into_iter().map(move |(d, v)| compare(results, &s.label, without, v, d)))
            .collect()
    }

    /// Every (projectile diameter, impact speed) of the study.
    fn cells(&self, diameters: &[f64]) -> Vec<(f64, f64)> {
        diameters.iter().flat_map(|&d| self.impact_speeds_m_per_s.iter().map(move |&v| (d, v))).collect()
    }

    #[allow(clippy::too_many_arguments)]
    fn write_outputs(
        &self,
        base: &Scene,
        settings: &[Setting],
        results: &[RunResult],
        rows: &[Row],
        speed_ups: &[Row],
        exponents: &[ExponentRow],
        chosen: Option<&str>,
    ) -> anyhow::Result<()> {
        let json = serde_json::json!({ "runs": results, "rows": rows, "speed_ups": speed_ups, "exponents": exponents, "chosen": chosen });
        let json_path = self.out.join("accuracy.json");
        PartialFile::write(&json_path, serde_json::to_string_pretty(&json)?.as_bytes())?;
        let wall = |label: &str| {
            let r: Vec<&Row> = rows.iter().filter(|r| r.setting == label).collect();
            r.iter().map(|r| r.mean_wall_time_s).sum::<f64>() / r.len() as f64
        };
        let ref_wall = wall(&settings[0].label);
        let mut md = String::new();
        let _ = writeln!(
            md,
            "Scene: {}; beds: seeds {}; reference dt = {:.4e} s (N = {:.1}); errors relative to the reference ensemble mean; \
             bias = mean paired (same-bed) difference over the beds where both runs arrested, with its 95 % CI (Student t over \
             them; a run still sinking at the time cap has no penetration depth).\n",
            self.scene.as_ref().map_or("paper preset".to_string(), |p| p.display().to_string()),
            seed_list(&self.seeds),
            base.time.dt_s,
            base.time.steps_per_contact
        );
        md += "| setting | d (mm) | v0 (m/s) | pairs arrested | mean max depth (mm) ± 95 % CI | bias ± paired 95 % CI | bias shown within ±1 % | within 1 % and reference CI | not arrested | max overlap / r | energy balance error | steps per run | wall time per run (s) | speed-up |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in rows {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.3} ± {:.3} | {:+.2} % ± {:.2} % | {} | {} | {}{} | {:.2} | {:.1e} | {:.0} | {:.3} | {:.1}× |",
                r.setting,
                r.projectile_diameter_m * 1e3,
                r.impact_speed_m_per_s,
                r.pairs,
                r.mean_max_depth_m * 1e3,
                r.ci95_half_width_max_depth_m * 1e3,
                r.paired_relative_error * 100.0,
                r.paired_ci95_relative * 100.0,
                if bias_within(r, 0.01) { "yes" } else { "no" },
                if r.relative_error.abs() <= 0.01 && r.inside_reference_ci { "yes" } else { "no" },
                r.not_arrested,
                r.final_depth_relative_error.map_or(String::new(), |e| format!(" (final depth {:+.2} %)", e * 100.0)),
                r.mean_max_overlap_ratio,
                r.mean_energy_balance_error,
                r.mean_steps,
                r.mean_wall_time_s,
                ref_wall / wall(&r.setting),
            );
        }
        let _ = writeln!(
            md,
            "\nChosen N (fewest steps whose bias is shown within ±1 % — paired CI inside ±1 % — at every size and speed): {}",
            chosen.unwrap_or("none")
        );
        if !exponents.is_empty() {
            md += "\nExponent b of depth = A·v^b over the speeds (ensemble means of every run), 95 % bootstrap CI over beds, and the paired difference from the reference:\n\n";
            md += "| setting | d (mm) | beds | b [95 % CI] | b − b_reference [95 % CI] |\n|---|---|---|---|---|\n";
            for e in exponents {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.3} {} | {:+.4} {} |",
                    e.setting,
                    e.projectile_diameter_m * 1e3,
                    e.beds,
                    e.exponent,
                    e.exponent_ci95.map_or("[no CI]".to_string(), |i| format!("[{:.3}, {:.3}]", i.low, i.high)),
                    e.difference_from_reference,
                    e.difference_ci95.map_or("[no CI]".to_string(), |i| format!("[{:+.4}, {:+.4}]", i.low, i.high))
                );
            }
        }
        if !speed_ups.is_empty() {
            md += "\nSpeed-ups on and off: each against the same setting without it, on the same beds. \"default\" means |error| ≤ 0.5 % and inside the other's 95 % CI, the rule for turning a speed-up on by default (BENCHMARKS.md, speed against error).\n\n";
            md += "| speed-up | d (mm) | v0 (m/s) | mean max depth (mm) ± 95 % CI | without it (mm) | error | paired 95 % CI | default | bed asleep (mean) | wall time per run (s) | speed-up |\n";
            md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
            for r in speed_ups {
                let without = rows.iter().find(|w| {
                    w.setting == r.compared_with && w.impact_speed_m_per_s == r.impact_speed_m_per_s && w.projectile_diameter_m == r.projectile_diameter_m
                });
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.3} ± {:.3} | {:.3} | {:+.2} % | ± {:.2} % | {} | {:.1} % | {:.3} | {:.2}× |",
                    r.setting,
                    r.projectile_diameter_m * 1e3,
                    r.impact_speed_m_per_s,
                    r.mean_max_depth_m * 1e3,
                    r.ci95_half_width_max_depth_m * 1e3,
                    without.map_or(f64::NAN, |w| w.mean_max_depth_m * 1e3),
                    r.relative_error * 100.0,
                    r.paired_ci95_relative * 100.0,
                    if r.relative_error.abs() <= 0.005 && r.inside_reference_ci { "yes" } else { "no" },
                    r.mean_asleep_fraction * 100.0,
                    r.mean_wall_time_s,
                    r.speed_up,
                );
            }
        }
        let md_path = self.out.join("accuracy.md");
        PartialFile::write(&md_path, md.as_bytes())?;
        plunge_format::stdout!("{md}");
        // Error against wall time, one curve per size and speed over the time-step settings,
        // and each one's reference CI as a level.
        let mut curves = Vec::new();
        for (diameter, speed) in self.cells(&self.diameters(base)) {
            let at: Vec<&Row> = rows.iter().filter(|r| r.impact_speed_m_per_s == speed && r.projectile_diameter_m == diameter).collect();
            let steps: Vec<&Row> = at.iter().copied().filter(|r| settings.iter().any(|s| s.is_time_step && s.label == r.setting)).collect();
            let name = format!("{} mm, {speed} m/s", diameter * 1e3);
            curves.push(Curve {
                label: name.clone(),
                points: steps.iter().skip(1).map(|r| (r.mean_wall_time_s, r.relative_error.abs() * 100.0)).collect(),
                point_labels: steps.iter().skip(1).map(|r| format!("N = {:.0}", r.steps_per_contact)).collect(),
                reference: false,
            });
            let ci = at[0].ci95_half_width_max_depth_m / at[0].mean_max_depth_m * 100.0;
            let (lo, hi) = steps.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(r.mean_wall_time_s), hi.max(r.mean_wall_time_s)));
            curves.push(Curve {
                label: format!("{name}: reference ensemble 95 % CI"),
                points: vec![(lo, ci), (hi, ci)],
                point_labels: Vec::new(),
                reference: true,
            });
        }
        let plot_path = self.out.join("accuracy-error-vs-time.svg");
        loglog_curves(&plot_path, "Max-depth error vs wall time per run", "wall time per run (s)", "|error of the ensemble-mean max depth| (%)", &curves)?;
        plunge_format::stderrln!("wrote {}, {}, {}", json_path.display(), md_path.display(), plot_path.display());
        Ok(())
    }
}

/// Seeds as a short list: runs of consecutive seeds as ranges ("1–40, 45").
fn seed_list(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < seeds.len() {
        let mut j = k;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j > k { format!("{}–{}", seeds[k], seeds[j]) } else { seeds[k].to_string() });
        k = j + 1;
    }
    parts.join(", ")
}

/// The time-step setting with the fewest steps whose bias is shown within ±1 % (its paired
/// 95 % CI inside ±1 %) at every size and speed.
fn choose(settings: &[Setting], rows: &[Row]) -> Option<String> {
    settings
        .iter()
        .skip(1)
        .filter(|s| s.is_time_step)
        .filter(|s| rows.iter().filter(|r| r.setting == s.label).all(|r| bias_within(r, 0.01)))
        .map(|s| {
            let r: Vec<&Row> = rows.iter().filter(|r| r.setting == s.label).collect();
            (s.label.clone(), r.iter().map(|r| r.mean_steps).sum::<f64>())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(label, _)| label)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(setting: &str, seed: u64, depth_m: f64, arrested: bool) -> RunResult {
        RunResult {
            key: format!("{setting}-{seed}"),
            setting: setting.to_string(),
            seed,
            impact_speed_m_per_s: 5.0,
            projectile_diameter_m: 0.003,
            dt_s: 1e-7,
            steps_per_contact: 100.0,
            max_depth_m: depth_m,
            final_depth_m: depth_m,
            arrested,
            steps: 1,
            wall_time_s: 1.0,
            max_overlap_ratio: 0.1,
            energy_balance_error: 0.0,
            mean_asleep_fraction: 0.0,
        }
    }

    #[test]
    fn the_bias_pairs_only_beds_where_both_runs_arrested() {
        // Seeds 1–3 arrest in both; seed 4's reference run is still sinking at the cap, 20 %
        // deeper at N: it must not move the bias.
        let results = vec![
            run("ref", 1, 0.010, true),
            run("ref", 2, 0.012, true),
            run("ref", 3, 0.011, true),
            run("ref", 4, 0.020, false),
            run("N", 1, 0.0101, true),
            run("N", 2, 0.0121, true),
            run("N", 3, 0.0111, true),
            run("N", 4, 0.024, true),
        ];
        let row = compare(&results, "N", "ref", 5.0, 0.003);
        assert_eq!((row.runs, row.pairs), (4, 3));
        assert!((row.paired_relative_error - 0.0001 / 0.011).abs() < 1e-12, "{}", row.paired_relative_error);
        assert_eq!(row.not_arrested, 0);
    }
}
