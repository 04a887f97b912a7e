//! `plunge accuracy`: speed against error. Runs an ensemble of beds × impact speeds at several
//! settings (time steps N = t_c/dt, contact stiffnesses) and compares each setting's
//! ensemble-mean max depth with the reference setting's (the scene's own dt), beside the
//! reference ensemble's own 95 % CI, with the wall time per run. Writes a JSON file, a Markdown
//! table and a log-log plot of error against wall time.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use plunge::run::{Impact, RunSummary, StopReason};
use plunge::scene::file::{LawFile, ProjectileFile, SceneFile, SleepFile, TimeFile};
use plunge::scene::{Scene, SceneError};
use plunge_tools::output::PartialFile;
use plunge_tools::plot::{loglog_curves, Curve};
use plunge_tools::stats::t95;
use serde::Serialize;

use super::pool::{default_workers, run_pool};
use super::prepare::prepare_and_write;
use super::record_args::RecordArgs;
use super::run::load_bed;
use super::signals;

/// Measure speed against error on an ensemble of beds.
#[derive(clap::Args, Debug)]
pub struct AccuracyCmd {
    /// Base scene TOML [default: the `paper` preset]; its own dt is the reference setting.
    #[arg(long, short = 's')]
    scene: Option<PathBuf>,
    /// Bed seeds of the ensemble.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5")]
    seeds: Vec<u64>,
    /// Impact speeds (m/s).
    #[arg(long = "impact-speeds-m-per-s", value_delimiter = ',', default_value = "5,35,65")]
    impact_speeds_m_per_s: Vec<f64>,
    /// Time steps to compare, as N = t_c,min/dt (dimensionless).
    #[arg(long, value_delimiter = ',', default_value = "200,100,50,25,10")]
    steps_per_contact: Vec<f64>,
    /// Contact-stiffness factors f to compare: k_n and k_t × f, c_n × √f (same damping ratio
    /// and restitution) for bed–bed (also projectile–bed) and wall contacts, each at
    /// N = --stiffness-steps-per-contact, on beds settled with those contacts.
    #[arg(long, value_delimiter = ',', default_value = "4,16")]
    stiffness_factors: Vec<f64>,
    /// N = t_c,min/dt of the stiffness settings.
    #[arg(long, default_value_t = 100.0)]
    stiffness_steps_per_contact: f64,
    /// Time steps N = t_c,min/dt at which to run with sleeping discs on (the scene's `[sleep]`
    /// thresholds), each compared with the same N without sleeping (dimensionless).
    #[arg(long, value_delimiter = ',', default_value = "200,50")]
    sleep_steps_per_contact: Vec<f64>,
    /// Output folder: beds/ (prepared when missing, reused otherwise), accuracy.json,
    /// accuracy.md, accuracy-error-vs-time.svg.
    #[arg(long, default_value = "accuracy-out")]
    out: PathBuf,
    /// Parallel runs [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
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

/// One run's result.
#[derive(Clone, Debug, Serialize)]
struct RunResult {
    setting: String,
    seed: u64,
    impact_speed_m_per_s: f64,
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
    steps_per_contact: f64,
    runs: usize,
    mean_max_depth_m: f64,
    ci95_max_depth_m: f64,
    /// (mean − reference mean) / reference mean.
    relative_error: f64,
    /// 95 % CI half-width of the mean paired (same-bed) difference, relative to the reference mean.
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

/// The runs of `label` at `speed` against those of `against` (the same beds, in order).
fn compare(results: &[RunResult], label: &str, against: &str, speed: f64) -> Row {
    let of = |label: &str| -> Vec<&RunResult> { results.iter().filter(|r| r.setting == label && r.impact_speed_m_per_s == speed).collect() };
    let (runs, reference) = (of(label), of(against));
    let depths: Vec<f64> = runs.iter().map(|r| r.max_depth_m).collect();
    let (ref_mean, ref_ci) = mean_ci(&reference.iter().map(|r| r.max_depth_m).collect::<Vec<_>>());
    let (mean, ci) = mean_ci(&depths);
    let paired: Vec<f64> = runs.iter().zip(&reference).map(|(r, q)| (r.max_depth_m - q.max_depth_m) / ref_mean).collect();
    let (_, paired_ci) = mean_ci(&paired);
    let both_capped: Vec<(f64, f64)> = runs
        .iter()
        .zip(&reference)
        .filter(|(r, q)| !r.arrested && !q.arrested)
        .map(|(r, q)| (r.final_depth_m, q.final_depth_m))
        .collect();
    let final_error = (!both_capped.is_empty()).then(|| {
        let m = both_capped.iter().map(|p| p.0).sum::<f64>();
        let q = both_capped.iter().map(|p| p.1).sum::<f64>();
        (m - q) / q
    });
    let n = runs.len() as f64;
    let mean_of = |runs: &[&RunResult], f: fn(&RunResult) -> f64| runs.iter().map(|r| f(r)).sum::<f64>() / runs.len() as f64;
    Row {
        setting: label.to_string(),
        compared_with: against.to_string(),
        impact_speed_m_per_s: speed,
        steps_per_contact: runs.first().map_or(f64::NAN, |r| r.steps_per_contact),
        runs: runs.len(),
        mean_max_depth_m: mean,
        ci95_max_depth_m: ci,
        relative_error: (mean - ref_mean) / ref_mean,
        paired_ci95_relative: paired_ci,
        inside_reference_ci: (mean - ref_mean).abs() <= ref_ci,
        not_arrested: runs.iter().filter(|r| !r.arrested).count(),
        final_depth_relative_error: final_error,
        mean_wall_time_s: runs.iter().map(|r| r.wall_time_s).sum::<f64>() / n,
        speed_up: mean_of(&reference, |r| r.wall_time_s) / mean_of(&runs, |r| r.wall_time_s),
        mean_max_overlap_ratio: runs.iter().map(|r| r.max_overlap_ratio).sum::<f64>() / n,
        mean_asleep_fraction: mean_of(&runs, |r| r.mean_asleep_fraction),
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
            let scale = |law: &mut Option<LawFile>| {
                if let Some(law) = law {
                    law.normal_stiffness_n_per_m = law.normal_stiffness_n_per_m.map(|k| k * f);
                    law.tangential_stiffness_n_per_m = law.tangential_stiffness_n_per_m.map(|k| k * f);
                    law.normal_damping_n_s_per_m = law.normal_damping_n_s_per_m.map(|c| c * f.sqrt());
                }
            };
            if let Some(contact) = &mut stiff.contact {
                scale(&mut contact.bed_bed);
                scale(&mut contact.wall);
            }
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
        let base_file: SceneFile = match &self.scene {
            Some(path) => {
                let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
                toml::from_str(&text).map_err(|e| SceneError::Parse { path: path.display().to_string(), message: e.to_string() })?
            }
            None => SceneFile::default(),
        };
        let base = Scene::try_from(base_file.clone())?;
        let settings = self.settings(&base);
        let scene_of = |setting: &Setting, seed: u64, speed: f64| -> anyhow::Result<Scene> {
            let mut f = setting.file.clone();
            f.seed = Some(seed);
            f.projectile.get_or_insert_with(ProjectileFile::default).impact_speed_m_per_s = Some(speed);
            Scene::try_from(f).with_context(|| format!("setting {}", setting.label))
        };
        // Validate every setting before any work.
        for s in &settings {
            scene_of(s, self.seeds[0], self.impact_speeds_m_per_s[0])?;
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
        // One bed per seed and contact law: a bed settled with softer springs would start
        // pre-stressed under stiffer ones.
        let mut tags: Vec<&Setting> = Vec::new();
        for s in &settings {
            if !tags.iter().any(|t| t.bed_tag == s.bed_tag) {
                tags.push(s);
            }
        }
        let bed_items: Vec<(usize, u64)> = (0..tags.len()).flat_map(|t| self.seeds.iter().map(move |&seed| (t, seed))).collect();
        plunge_tools::stderrln!("preparing or loading {} beds…", bed_items.len());
        let beds = run_pool(&bed_items, workers, |&(t, seed)| -> anyhow::Result<_> {
            let mut f = tags[t].file.clone();
            f.seed = Some(seed);
            let scene = Scene::try_from(f)?;
            let path = beds_dir.join(format!("bed-{}seed{seed}.mcap", tags[t].bed_tag));
            if path.exists() {
                Ok(load_bed(&scene, Some(&path), &beds_dir, &RecordArgs::default())?.0)
            } else {
                Ok(prepare_and_write(&scene, &path, &RecordArgs::default(), false)?.state())
            }
        });
        let beds = beds.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
        let bed_of = |setting: &Setting, b: usize| {
            let t = tags.iter().position(|t| t.bed_tag == setting.bed_tag).expect("every tag has beds");
            &beds[t * self.seeds.len() + b]
        };
        let mut work = Vec::new();
        for s in 0..settings.len() {
            for &speed in &self.impact_speeds_m_per_s {
                for (b, &seed) in self.seeds.iter().enumerate() {
                    work.push((s, speed, b, seed));
                }
            }
        }
        let bar = indicatif::ProgressBar::new(work.len() as u64);
        let results = run_pool(&work, workers, |&(s, speed, b, seed)| -> anyhow::Result<RunResult> {
            let setting = &settings[s];
            let scene = scene_of(setting, seed, speed)?;
            let summary: RunSummary = Impact::launch(&scene, bed_of(setting, b)).run(&mut (), signals::stop_flag())?;
            anyhow::ensure!(summary.stop_reason != StopReason::Interrupted, "stopped by {}", signals::name());
            bar.inc(1);
            Ok(RunResult {
                setting: setting.label.clone(),
                seed,
                impact_speed_m_per_s: speed,
                dt_s: summary.dt_s,
                steps_per_contact: summary.steps_per_contact,
                max_depth_m: summary.max_depth_m,
                final_depth_m: summary.final_depth_m,
                arrested: summary.stop_reason == StopReason::Arrested,
                steps: summary.steps,
                wall_time_s: summary.wall_time_s,
                max_overlap_ratio: summary.max_overlap_ratio,
                energy_balance_error: summary.energy_balance_error,
                mean_asleep_fraction: summary.mean_asleep_fraction,
            })
        });
        bar.finish_and_clear();
        let results = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
        let rows = self.rows(&settings, &results);
        let speed_ups = self.speed_up_rows(&settings, &results);
        let chosen = choose(&settings, &rows);
        self.write_outputs(&base, &settings, &results, &rows, &speed_ups, chosen.as_deref())
    }

    /// The table: each setting at each speed against the reference at that speed.
    fn rows(&self, settings: &[Setting], results: &[RunResult]) -> Vec<Row> {
        let reference = &settings[0].label;
        settings
            .iter()
            .flat_map(|s| self.impact_speeds_m_per_s.iter().map(move |&speed| compare(results, &s.label, reference, speed)))
            .collect()
    }

    /// Each speed-up at each speed against the same setting without it.
    fn speed_up_rows(&self, settings: &[Setting], results: &[RunResult]) -> Vec<Row> {
        settings
            .iter()
            .filter_map(|s| s.without.as_ref().map(|without| (s, without)))
            .flat_map(|(s, without)| self.impact_speeds_m_per_s.iter().map(move |&speed| compare(results, &s.label, without, speed)))
            .collect()
    }

    #[allow(clippy::too_many_arguments)]
    fn write_outputs(&self, base: &Scene, settings: &[Setting], results: &[RunResult], rows: &[Row], speed_ups: &[Row], chosen: Option<&str>) -> anyhow::Result<()> {
        let json = serde_json::json!({ "runs": results, "rows": rows, "speed_ups": speed_ups, "chosen": chosen });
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
            "Scene: {}; beds: seeds {:?}; reference dt = {:.4e} s (N = {:.1}); errors relative to the reference ensemble mean.\n",
            self.scene.as_ref().map_or("paper preset".to_string(), |p| p.display().to_string()),
            self.seeds,
            base.time.dt_s,
            base.time.steps_per_contact
        );
        md += "| setting | v0 (m/s) | mean max depth (mm) ± 95 % CI | error vs reference | paired 95 % CI | within 1 % and reference CI | not arrested | max overlap / r | wall time per run (s) | speed-up |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|\n";
        for r in rows {
            let _ = writeln!(
                md,
                "| {} | {} | {:.3} ± {:.3} | {:+.2} % | ± {:.2} % | {} | {}{} | {:.2} | {:.3} | {:.1}× |",
                r.setting,
                r.impact_speed_m_per_s,
                r.mean_max_depth_m * 1e3,
                r.ci95_max_depth_m * 1e3,
                r.relative_error * 100.0,
                r.paired_ci95_relative * 100.0,
                if r.relative_error.abs() <= 0.01 && r.inside_reference_ci { "yes" } else { "no" },
                r.not_arrested,
                r.final_depth_relative_error.map_or(String::new(), |e| format!(" (final depth {:+.2} %)", e * 100.0)),
                r.mean_max_overlap_ratio,
                r.mean_wall_time_s,
                ref_wall / wall(&r.setting),
            );
        }
        let _ = writeln!(
            md,
            "\nChosen N for `dt = auto` (fastest time-step setting within 1 % and inside the reference CI at every speed): {}",
            chosen.unwrap_or("none")
        );
        if !speed_ups.is_empty() {
            md += "\nSpeed-ups on and off: each against the same setting without it, on the same beds. \"default\" means |error| ≤ 0.5 % and inside the other's 95 % CI, the rule for turning a speed-up on by default (BENCHMARKS.md, speed against error).\n\n";
            md += "| speed-up | v0 (m/s) | mean max depth (mm) ± 95 % CI | without it (mm) | error | paired 95 % CI | default | bed asleep (mean) | wall time per run (s) | speed-up |\n";
            md += "|---|---|---|---|---|---|---|---|---|---|\n";
            for r in speed_ups {
                let without = rows.iter().find(|w| w.setting == r.compared_with && w.impact_speed_m_per_s == r.impact_speed_m_per_s);
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.3} ± {:.3} | {:.3} | {:+.2} % | ± {:.2} % | {} | {:.1} % | {:.3} | {:.2}× |",
                    r.setting,
                    r.impact_speed_m_per_s,
                    r.mean_max_depth_m * 1e3,
                    r.ci95_max_depth_m * 1e3,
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
        plunge_tools::stdout!("{md}");
        // Error against wall time, one curve per speed over the time-step settings, and each
        // speed's reference CI as a level.
        let mut curves = Vec::new();
        for &speed in &self.impact_speeds_m_per_s {
            let at: Vec<&Row> = rows.iter().filter(|r| r.impact_speed_m_per_s == speed).collect();
            let steps: Vec<&Row> = at.iter().copied().filter(|r| settings.iter().any(|s| s.is_time_step && s.label == r.setting)).collect();
            curves.push(Curve {
                label: format!("{speed} m/s (N = {})", steps.iter().skip(1).map(|r| format!("{:.0}", r.steps_per_contact)).collect::<Vec<_>>().join(", ")),
                points: steps.iter().skip(1).map(|r| (r.mean_wall_time_s, r.relative_error.abs() * 100.0)).collect(),
                reference: false,
            });
            let ci = at[0].ci95_max_depth_m / at[0].mean_max_depth_m * 100.0;
            let (lo, hi) = steps.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(r.mean_wall_time_s), hi.max(r.mean_wall_time_s)));
            curves.push(Curve { label: format!("{speed} m/s: reference ensemble 95 % CI"), points: vec![(lo, ci), (hi, ci)], reference: true });
        }
        let plot_path = self.out.join("accuracy-error-vs-time.svg");
        loglog_curves(&plot_path, "Max-depth error vs wall time per run", "wall time per run (s)", "|error of the ensemble-mean max depth| (%)", &curves)?;
        plunge_tools::stderrln!("wrote {}, {}, {}", json_path.display(), md_path.display(), plot_path.display());
        Ok(())
    }
}

/// The fastest time-step setting within 1 % of the reference and inside its CI at every speed.
fn choose(settings: &[Setting], rows: &[Row]) -> Option<String> {
    settings
        .iter()
        .skip(1)
        .filter(|s| s.is_time_step)
        .filter(|s| rows.iter().filter(|r| r.setting == s.label).all(|r| r.relative_error.abs() <= 0.01 && r.inside_reference_ci))
        .map(|s| {
            let r: Vec<&Row> = rows.iter().filter(|r| r.setting == s.label).collect();
            (s.label.clone(), r.iter().map(|r| r.mean_wall_time_s).sum::<f64>())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(label, _)| label)
}
