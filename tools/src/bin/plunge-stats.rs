//! `plunge-stats FILES…`: penetration statistics from impact recordings alone — one row per
//! run, ensembles over bed seeds per group with power-law fits, tables, CSV, JSON and plots.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use plunge_tools::analysis::structure;
use plunge_tools::analysis::surface::SurfaceDefinition;
use plunge_format::descent::StopRule;
use plunge_tools::analysis::{analyse_in_full_with, Rejudge, RunStats};
use plunge_tools::figure_file::FigureFormat;
use plunge_tools::provenance;
use plunge_format::recording::Recording;
use plunge_tools::run_plot::write_run_figure;
use plunge_tools::compare::{experiments, Experiment};
use plunge_tools::stats::{exponent_difference, group_stats, ExponentDifference, FitOptions, GroupStats};

/// Penetration-depth statistics of plunge impact recordings (SI units; depths in m unless a
/// column says mm).
#[derive(Parser, Debug)]
#[command(name = "plunge-stats", version)]
struct Args {
    /// Impact recordings (`plunge run` / `plunge sweep` outputs).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Group runs by this key: a column of the per-run table (default
    /// `projectile_diameter_m`) or a metadata key, `scene.<key>` / `run.<key>`.
    #[arg(long, default_value = "projectile_diameter_m")]
    group_by: String,
    /// Print the per-run table as CSV instead of the readable table.
    #[arg(long)]
    csv: bool,
    /// Print everything (runs and groups) as one JSON object.
    #[arg(long)]
    json: bool,
    /// Write Figure 2 (depth vs speed) and Figure 3 (log-log with fits) into this folder
    /// (`fig2-depth-vs-speed.FORMAT`, `fig3-depth-vs-speed-loglog.FORMAT`).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write one figure per run into this folder, named after its recording
    /// (`run-seed1-v35mps.FORMAT`): depth and v_y against time, −dv/dt against the speed with
    /// the eq. 1 fit, and the energy partition over time.
    #[arg(long, value_name = "DIR")]
    run_plots: Option<PathBuf>,
    /// File format of the --plot and --run-plots figures.
    #[arg(long, value_enum, default_value_t = FigureFormat::Svg)]
    format: FigureFormat,
    /// Lowest impact speed in the power-law fit (m/s); the table still lists every speed.
    #[arg(long)]
    fit_min_speed_m_per_s: Option<f64>,
    /// Highest impact speed in the power-law fit (m/s).
    #[arg(long)]
    fit_max_speed_m_per_s: Option<f64>,
    /// Average and fit runs that were not arrested too (stopped by the time cap, the floor or
    /// the user: their depth is a bound). Default: arrested runs only, the others counted.
    #[arg(long)]
    include_not_arrested: bool,
    /// Analyse runs that are not complete impacts as if they were: failed, interrupted,
    /// resumed (samples start at the resume), sliced or recovered files. Default: listed with
    /// the reason and kept out of the groups.
    #[arg(long)]
    include_partial: bool,
    /// The surface depths are measured from: the recording's (`column-mean`: the mean column
    /// top within ±3 projectile radii of the impact point, at launch) or `highest-top` (the
    /// highest disc top within ±5 mm of it, on the first frame).
    #[arg(long, value_enum, default_value_t = SurfaceDefinition::ColumnMean)]
    surface: SurfaceDefinition,
    /// Report the structure of each recording's bed instead of its impact: packing fraction,
    /// coordination number, rattlers and crystallinity (|ψ₆|) away from walls and top
    /// (docs/physics.md); of a bed recording its settled bed, of an impact its bed at launch.
    /// Readable, `--csv` or `--json`; the figures and the impact's options do not apply.
    #[arg(long, conflicts_with_all = ["plot", "run_plots", "compare", "stop_rule"])]
    bed_structure: bool,
    /// Analyse together runs whose scenes differ in more than the grouping key, the impact
    /// speed and the seed (another bed size, box, contact law, step, …). Default: refused,
    /// naming the first differing scene key.
    #[arg(long)]
    allow_mixed: bool,
    /// Compare experiments side by side: runs grouped by their scene as run (all of it but the
    /// impact speed, the seed and the projectile size), named A, B, … in the order of their
    /// first files and labelled by the scene keys in which they differ; one series each in the
    /// tables and figures (one per projectile size when there are several), and each
    /// exponent's difference from A's (at the same size) with its 95 % bootstrap CI over beds (paired by
    /// bed seed when both experiments ran on the same seeds).
    #[arg(long, conflicts_with_all = ["group_by", "allow_mixed"])]
    compare: bool,
    /// Judge the runs by this stop rule instead of the one they ran with, replayed on their
    /// samples: `rest` (at rest, out of the bed, floor or cap; the depth the maximum of the
    /// whole motion) or `first-descent`. A run whose recording ends before the rule decides
    /// counts as not arrested (its depth a lower bound).
    #[arg(long, value_enum)]
    stop_rule: Option<StopRuleArg>,
    /// With --stop-rule rest: the rest speed (m/s; default the recording's, else 0.001).
    #[arg(long, requires = "stop_rule", allow_hyphen_values = true, value_parser = plunge_format::command_line::positive_number)]
    rest_speed_m_per_s: Option<f64>,
    /// With --stop-rule rest: the rest window (s; default the recording's, else 0.001).
    #[arg(long, requires = "stop_rule", allow_hyphen_values = true, value_parser = plunge_format::command_line::positive_number)]
    rest_window_s: Option<f64>,
}

/// The stop rules `--stop-rule` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum StopRuleArg {
    /// Where the first descent ends.
    FirstDescent,
    /// At rest, out of the bed, at the floor or the cap.
    Rest,
}

impl Args {
    fn fit_options(&self) -> FitOptions {
        FitOptions {
            min_speed_m_per_s: self.fit_min_speed_m_per_s,
            max_speed_m_per_s: self.fit_max_speed_m_per_s,
            include_not_arrested: self.include_not_arrested,
        }
    }

    fn rejudge(&self) -> Option<Rejudge> {
        self.stop_rule.map(|rule| Rejudge {
            rule: match rule {
                StopRuleArg::FirstDescent => StopRule::FirstDescent,
                StopRuleArg::Rest => StopRule::Rest,
            },
            rest_speed_m_per_s: self.rest_speed_m_per_s,
            rest_window_s: self.rest_window_s,
        })
    }
}

/// Millimetres with `decimals`, or "n/a".
fn mm(value_m: Option<f64>, decimals: usize) -> String {
    value_m.map_or("n/a".to_string(), |v| format!("{:.decimals$}", v * 1e3))
}

/// `writeln!` into a String (which cannot fail).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {
        writeln!($out, $($arg)*).expect("writing to a String")
    };
}

const CSV_COLUMNS: &str = "file,impact_speed_m_per_s,projectile_diameter_m,projectile_density_kg_per_m3,seed,max_depth_m,max_depth_over_grain_diameter,final_depth_m,time_of_max_depth_s,stop_reason,peak_deceleration_m_per_s2,crater_width_m,energy_to_normal_damping,energy_to_friction,energy_left_in_bed,energy_balance_error,max_overlap_ratio,froude_number,contact_number,drag_alpha_per_m,drag_beta_per_s,drag_gamma_m_per_s2,drag_relative_residual,drag_poor_fit,poncelet_alpha_per_m,poncelet_gamma_m_per_s2,poncelet_relative_residual,first_descent_max_depth_m,stop_rule,exit_speed_m_per_s,group";

/// A CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line end.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// One run's CSV row; `group` is its group (with --compare its experiment, and projectile
/// size when there are several: `A, D = 0.003 m`).
fn csv_row(r: &RunStats, group: &str) -> String {
    let drag = r.drag.map_or([f64::NAN; 4], |d| [d.alpha_per_m, d.beta_per_s, d.gamma_m_per_s2, d.relative_residual]);
    let poncelet = r.drag.map_or([f64::NAN; 3], |d| [d.poncelet.alpha_per_m, d.poncelet.gamma_m_per_s2, d.poncelet.relative_residual]);
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        csv_field(&r.file),
        r.impact_speed_m_per_s,
        r.projectile_diameter_m,
        r.projectile_density_kg_per_m3,
        r.seed,
        r.max_depth_m,
        r.max_depth_over_grain_diameter,
        r.final_depth_m,
        r.time_of_max_depth_s,
        r.stop_reason.name(),
        r.peak_deceleration_m_per_s2,
        r.crater_width_m,
        r.energy_to_normal_damping,
        r.energy_to_friction,
        r.energy_left_in_bed,
        r.energy_balance_error,
        r.max_overlap_ratio,
        r.froude_number,
        r.contact_number,
        drag[0],
        drag[1],
        drag[2],
        drag[3],
        r.drag.is_some_and(|d| d.poor_fit),
        poncelet[0],
        poncelet[1],
        poncelet[2],
        r.first_descent_max_depth_m,
        r.stop_rule.name(),
        r.exit_speed_m_per_s.map_or(String::new(), |v| v.to_string()),
        csv_field(group)
    )
}

/// The value of `key` for a run: a RunStats field, or a metadata entry.
fn group_value(key: &str, stats: &RunStats, rec: &Recording) -> anyhow::Result<String> {
    if let Some((record, name)) = key.split_once('.') {
        let metadata = rec.metadata()?;
        // A scene key is the scene as run: the preparation's keys are the bed's.
        let scene = (record == plunge_schemas::metadata::SCENE).then(|| provenance::scene_as_run(&metadata));
        return scene
            .as_ref()
            .or_else(|| metadata.get(record))
            .and_then(|m| m.get(name))
            .cloned()
            .ok_or_else(|| anyhow::anyhow!("{}: no metadata {key} to group by", rec.path()));
    }
    let value = serde_json::to_value(stats)?;
    value.get(key).map(|v| v.to_string()).ok_or_else(|| {
        let columns: Vec<&str> = value.as_object().map(|o| o.keys().map(String::as_str).collect()).unwrap_or_default();
        anyhow::Error::new(UnknownColumn(format!("--group-by {key}: no such column (columns: {}; or RECORD.KEY of the metadata)", columns.join(", "))))
    })
}

/// A `--group-by` naming no column of the statistics: a usage error, the same for every file.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct UnknownColumn(String);

/// Below this many beds the bootstrap over beds has too few distinct resamples to give a
/// 95 % interval (8 beds: 6,435).
const FEW_BEDS: usize = 8;

/// Distinct multisets of n beds drawn from n with replacement: C(2n − 1, n).
fn distinct_resamples(n: usize) -> u64 {
    (1..=n as u64).fold(1u64, |c, k| c.saturating_mul(n as u64 - 1 + k) / k)
}

/// The version of `--json`'s layout (its `layout` field): 3 averages every run of a speed and
/// flags a mean with censored runs as a lower bound (`arrested`, `not_arrested`,
/// `mean_is_lower_bound`; local slopes' `censored`), where 2 averaged the arrested runs only;
/// 2 names CI half-widths and intervals apart (`ci95_half_width_max_depth_m`;
/// `exponent_ci95: {low, high}`) and labels the local slopes; 1 (no `layout` field) had
/// `ci95_max_depth_m`, `[low, high]` pairs.
const JSON_LAYOUT: &str = "plunge-stats/3";

/// An experiment's exponent against the first experiment's.
#[derive(serde::Serialize)]
struct NamedDifference<'a> {
    experiment: &'a str,
    baseline: &'a str,
    #[serde(flatten)]
    difference: ExponentDifference,
}

/// `--compare`'s part of the readable report: what each experiment is, before the tables.
fn print_experiments(out: &mut String, experiments: &[Experiment]) {
    outln!(out, "experiments (runs grouped by scene; A is the baseline, each other is labelled by the scene keys in which it differs from A):");
    for e in experiments {
        outln!(out, "  {:<4} {:>4} runs  {}", e.name, e.runs.len(), e.description());
    }
    outln!(out, "");
}

/// `--compare`'s exponent differences, after the groups.
fn print_differences(out: &mut String, differences: &[NamedDifference<'_>]) {
    if differences.is_empty() {
        return;
    }
    outln!(out, "\nexponent differences (95 % bootstrap CI over beds, {} resamples):", plunge_tools::stats::BOOTSTRAP_RESAMPLES);
    for d in differences {
        let x = &d.difference;
        let ci = x.ci95.map_or("no CI (fewer than two beds)".to_string(), |i| format!("95 % CI [{:+.4}, {:+.4}]", i.low, i.high));
        let how = match x.resampling {
            plunge_tools::stats::Resampling::PairedBySeed => format!("paired by bed seed, {} beds", x.beds.0),
            plunge_tools::stats::Resampling::Independent => format!("independent, {} and {} beds", x.beds.0, x.beds.1),
        };
        outln!(out, "  b({}) − b({}) = {:+.4}, {ci} ({how})", d.experiment, d.baseline, x.difference);
    }
}

/// The readable report: the per-run table, warnings, then each group's points and fit. Columns
/// of known width by `format!` (a table crate would add borders, not alignment).
fn print_table(out: &mut String, runs: &[(String, RunStats)], groups: &[GroupStats], group_by: &str) {
    outln!(out, 
        "{:<10} {:>8} {:>6} {:>9} {:>7} {:>9} {:>14} {:>9} {:>8} {:>8}",
        "group", "v0_m/s", "seed", "depth_mm", "depth_d", "t_max_ms", "stop", "crater_mm", "overlap", "E_err"
    );
    for (g, r) in runs {
        outln!(out, 
            "{:<10} {:>8} {:>6} {:>9.3} {:>7.2} {:>9.4} {:>14} {:>9.2} {:>8.3} {:>8.1e}",
            g,
            r.impact_speed_m_per_s,
            r.seed,
            r.max_depth_m * 1e3,
            r.max_depth_over_grain_diameter,
            r.time_of_max_depth_s * 1e3,
            r.stop_reason.name(),
            r.crater_width_m * 1e3,
            r.max_overlap_ratio,
            r.energy_balance_error
        );
    }
    for g in groups {
        outln!(out, "\n{group_by} = {}", g.group);
        outln!(out, "  {:>8} {:>5} {:>8} {:>12} {:>13} {:>12} {:>10} {:>4}", "v0_m/s", "n", "arrested", "not_arrested", "mean_depth_mm", "±ci95_mm", "sd_mm", "fit");
        for p in &g.points {
            let mean = mm(p.mean_max_depth_m, 4);
            outln!(out,
                "  {:>8} {:>5} {:>8} {:>12} {:>13} {:>12} {:>10} {:>4}",
                p.impact_speed_m_per_s,
                p.runs,
                p.arrested,
                p.not_arrested,
                if p.mean_is_lower_bound { format!("≥{mean}") } else { mean },
                mm(p.ci95_half_width_max_depth_m, 4),
                mm(p.std_max_depth_m, 4),
                if p.in_fit { "yes" } else { "no" }
            );
        }
        let censored: Vec<String> = g.points.iter().filter(|p| p.mean_is_lower_bound).map(|p| p.impact_speed_m_per_s.to_string()).collect();
        if !censored.is_empty() {
            outln!(out,
                "  note: censored at {} m/s: runs stopped by the time cap or the floor (depth a lower bound): the mean (≥) is a lower bound, left out of the fit, its local slopes not measured (--include-not-arrested averages them in as depths)",
                censored.join(", ")
            );
        }
        match &g.fit {
            Some(f) => {
                outln!(out, 
                    "  power law depth = {:.4e}·v^b over {} speeds, {}–{} m/s: b = {:.4}{} (R² = {:.4})",
                    f.prefactor,
                    f.points,
                    f.speed_range_m_per_s.0,
                    f.speed_range_m_per_s.1,
                    f.exponent,
                    f.exponent_ci95.map_or(" (one bed: no CI)".to_string(), |i| format!(", 95 % CI [{:.4}, {:.4}]", i.low, i.high)),
                    f.r_squared
                );
                if f.points == 2 {
                    outln!(out, "  note: a line through two points fits them exactly; R² = 1 tests nothing");
                }
            }
            None => outln!(out, "  power law: needs two fitted speeds or more"),
        }
        if !g.local_slopes.is_empty() {
            let slopes: Vec<String> = g
                .local_slopes
                .iter()
                .map(|s| format!("{:.1} m/s: {:.3}{}", s.geometric_mean_speed_m_per_s, s.exponent, if s.censored { " (censored: a bound's slope)" } else { "" }))
                .collect();
            outln!(out, "  local slopes: {}", slopes.join(", "));
        }
    }
}

/// Creates the folder that the figures of `flag` go into (with its parents).
fn create_plot_folder(flag: &str, dir: &std::path::Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{flag} {}: cannot create this folder for the plots: {e}", dir.display()))
}

/// Writes the report to stdout; false (after saying why) if that failed. A reader that closed
/// stdout early (`| head`) is not an error: the rest is dropped quietly.
fn print_report(out: &str) -> bool {
    plunge_format::stdout!("{out}");
    match plunge_format::console::stdout_failure() {
        Some(e) => {
            plunge_format::stderrln!("error: cannot write the report: {e}");
            false
        }
        None => true,
    }
}

/// What `--bed-structure` says of a recording's bed beside its numbers.
struct BedOrigin {
    /// `prepared` (a bed recording), `recording` or `csv` (a run's bed), or `unknown`
    /// (a run recorded before runs recorded their bed's preparation).
    bed: &'static str,
    /// `recorded` (read from the recording's `bed` record) or `computed` (from its frames).
    structure_from: &'static str,
}

impl BedOrigin {
    fn of(metadata: &provenance::Metadata, recorded: bool) -> BedOrigin {
        use plunge_schemas::metadata::{BED, BED_SOURCE, BED_SOURCE_CSV, BED_SOURCE_PREPARED, BED_SOURCE_RECORDING};
        let kind = metadata.get("run").and_then(|m| m.get("kind")).map(String::as_str);
        let source = metadata.get(BED).and_then(|b| b.get(BED_SOURCE)).map(String::as_str);
        let bed = match (kind, source) {
            (Some("prepare"), _) => BED_SOURCE_PREPARED,
            (_, Some(s)) if s == BED_SOURCE_CSV => BED_SOURCE_CSV,
            (_, Some(s)) if s == BED_SOURCE_RECORDING => BED_SOURCE_RECORDING,
            _ => "unknown",
        };
        BedOrigin { bed, structure_from: if recorded { "recorded" } else { "computed" } }
    }
}

/// `--bed-structure`: one row (or JSON object) per recording; exit status 1 if one failed.
fn report_bed_structures(args: &Args) -> ExitCode {
    let mut rows = Vec::new();
    let mut failed = 0;
    for file in &args.files {
        match Recording::open(file).map_err(anyhow::Error::from).and_then(|rec| {
            let metadata = rec.metadata()?;
            if let Some(why) = provenance::unsettled_bed(&metadata) {
                anyhow::bail!("not a settled bed: {why}");
            }
            let seed = metadata.get("scene").and_then(|m| m.get("seed")).cloned().unwrap_or_default();
            // The structure recorded with the bed (when it was prepared, or when a run
            // took it), else computed from the recording's frames.
            let recorded = metadata.get(plunge_schemas::metadata::BED).and_then(structure::BedStructure::from_metadata);
            let origin = BedOrigin::of(&metadata, recorded.is_some());
            let structure = match recorded {
                Some(parsed) => parsed.map_err(|e| anyhow::anyhow!("metadata record bed: {e}"))?,
                None => structure::of_recording(&rec)?,
            };
            Ok((seed, structure, origin))
        }) {
            Ok((seed, b, origin)) => rows.push((file.display().to_string(), seed, b, origin)),
            Err(e) => {
                plunge_format::stderrln!("error: {}: {}", file.display(), plunge_format::command_line::error_text(&e));
                failed += 1;
            }
        }
    }
    let mut out = String::new();
    if args.json {
        let beds: Vec<_> = rows
            .iter()
            .map(|(file, seed, b, o)| serde_json::json!({ "file": file, "seed": seed, "bed": o.bed, "structure_from": o.structure_from, "structure": b }))
            .collect();
        outln!(out, "{}", serde_json::json!({ "beds": beds }));
    } else if args.csv {
        outln!(out, "file,seed,window_discs,packing_fraction,coordination_number,rattler_fraction,mean_psi6,crystalline_fraction,structure_from,bed");
        for (file, seed, b, o) in &rows {
            outln!(
                out,
                "{},{seed},{},{},{},{},{},{},{},{}",
                csv_field(file),
                b.window_discs,
                b.packing_fraction,
                b.coordination_number,
                b.rattler_fraction,
                b.mean_psi6,
                b.crystalline_fraction,
                o.structure_from,
                o.bed
            );
        }
    } else {
        outln!(
            out,
            "{:<40} {:>5} {:>7} {:>8} {:>6} {:>9} {:>6} {:>12}  {:<9} {}",
            "file", "seed", "discs", "phi", "Z", "rattlers", "psi6", "crystalline", "structure", "bed"
        );
        for (file, seed, b, o) in &rows {
            outln!(
                out,
                "{file:<40} {seed:>5} {:>7} {:>8.4} {:>6.3} {:>9.3} {:>6.3} {:>12.3}  {:<9} {}",
                b.window_discs, b.packing_fraction, b.coordination_number, b.rattler_fraction, b.mean_psi6, b.crystalline_fraction,
                o.structure_from, o.bed
            );
        }
    }
    if !print_report(&out) {
        return ExitCode::FAILURE;
    }
    if failed > 0 {
        plunge_format::stderrln!("{failed} of {} recordings could not be analysed", args.files.len());
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args = Args::parse();
    // A folder is not read as a file (it was: "reading bytes 0–8: Is a directory", under an
    // empty table): say what to give instead, before any output.
    if let Some(dir) = args.files.iter().find(|f| f.is_dir()) {
        let d = dir.display();
        plunge_format::stderrln!("error: {d} is a folder, not a recording: give its recordings ({d}/*.mcap; a sweep's: {d}/*/runs/*.mcap)");
        return ExitCode::FAILURE;
    }
    if args.bed_structure {
        return report_bed_structures(&args);
    }
    let mut runs: Vec<(String, RunStats)> = Vec::new();
    let mut scenes: Vec<provenance::Metadata> = Vec::new();
    let mut left_out: Vec<(String, String)> = Vec::new();
    let mut analysed: Vec<(String, RunStats, provenance::Metadata, Option<String>)> = Vec::new();
    let mut failed = 0;
    if let Some(dir) = &args.run_plots {
        if let Err(e) = create_plot_folder("--run-plots", dir) {
            plunge_format::stderrln!("error: {}", plunge_format::command_line::error_text(&e));
            return ExitCode::FAILURE;
        }
    }
    for file in &args.files {
        let outcome = Recording::open(file).map_err(anyhow::Error::from).and_then(|rec| {
            let analysis = analyse_in_full_with(&rec, args.surface, args.rejudge())?;
            if let Some(dir) = &args.run_plots {
                let name = std::path::Path::new(file).file_stem().unwrap_or_default().to_string_lossy().into_owned();
                let path = dir.join(format!("{name}.{}", args.format.extension()));
                write_run_figure(&analysis, &path, args.format).map_err(|e| anyhow::anyhow!("--run-plots {}: {e}", path.display()))?;
            }
            let stats = analysis.stats;
            let metadata = rec.metadata()?;
            let partial = provenance::incomplete(&metadata, stats.stop_reason);
            Ok((group_value(&args.group_by, &stats, &rec)?, stats, metadata, partial))
        });
        match outcome {
            Ok(entry) => analysed.push(entry),
            Err(e) if e.is::<UnknownColumn>() => {
                plunge_format::stderrln!("error: {e}");
                return ExitCode::from(plunge_format::command_line::USAGE_ERROR);
            }
            Err(e) => {
                plunge_format::stderrln!("error: {}", plunge_format::command_line::error_text(&e));
                failed += 1;
            }
        }
    }
    // One impact counts once, whichever copy of it comes first on the command line.
    let copies: Vec<provenance::RunCopy<'_>> = analysed
        .iter()
        .map(|(_, stats, metadata, partial)| provenance::RunCopy { file: &stats.file, key: provenance::content_key(metadata), partial: partial.clone() })
        .collect();
    let verdicts = provenance::count_once(&copies, args.include_partial);
    for ((group, stats, metadata, _), verdict) in analysed.into_iter().zip(verdicts) {
        match verdict {
            Some(why) => {
                plunge_format::stderrln!("left out: {}: {why}", stats.file);
                left_out.push((stats.file, why));
            }
            None => {
                runs.push((group, stats));
                scenes.push(metadata);
            }
        }
    }
    if runs.is_empty() {
        plunge_format::stderrln!(
            "error: no run to analyse: of {} files, {} left out (listed above), {failed} unreadable",
            args.files.len(),
            left_out.len()
        );
        return ExitCode::FAILURE;
    }
    if !args.allow_mixed && !args.compare {
        let allowed = provenance::keys_of_grouping(&args.group_by);
        let mixed = scenes.iter().zip(&runs).skip(1).find_map(|(scene, (_, run))| {
            provenance::scene_difference(&scenes[0], scene, &allowed).map(|d| (run, d))
        });
        if let Some((run, d)) = mixed {
            plunge_format::stderrln!(
                "error: {} and {} differ in scene.{} ({} vs {}), not only in --group-by {}, the impact speed and the seed: \
                 their statistics would mix two experiments (--allow-mixed analyses them together anyway)",
                runs[0].1.file, run.file, d.key, d.first, d.second, args.group_by
            );
            return ExitCode::FAILURE;
        }
    }
    let experiments = args.compare.then(|| experiments(&scenes));
    // Each group's label and runs, in the order the report shows them; in --compare, the
    // baseline group each is compared with.
    let mut baseline_of: Vec<Option<usize>> = Vec::new();
    // In --compare, each group's experiment and projectile size, when there is more than one.
    let mut group_origin: Vec<(usize, Option<String>)> = Vec::new();
    let grouping: Vec<(String, Vec<&RunStats>)> = match &experiments {
        Some(experiments) => {
            // An experiment's projectile sizes are its groups (runs[i].0 is the diameter, the
            // default --group-by), named after it when the runs have more than one size.
            let mut sizes: Vec<String> = runs.iter().map(|(d, _)| d.clone()).collect();
            sizes.sort_by(|a, b| a.parse::<f64>().unwrap_or(f64::NAN).total_cmp(&b.parse::<f64>().unwrap_or(f64::NAN)));
            sizes.dedup();
            // The cells (experiment, size, its runs) in report order: the baseline's first.
            let mut cells: Vec<(usize, &String, Vec<usize>)> = Vec::new();
            for (k, e) in experiments.iter().enumerate() {
                for size in &sizes {
                    let members: Vec<usize> = e.runs.iter().copied().filter(|&i| runs[i].0 == *size).collect();
                    if !members.is_empty() {
                        cells.push((k, size, members));
                    }
                }
            }
            let several = sizes.len() > 1;
            for (k, size, members) in &cells {
                let name = &experiments[*k].name;
                let label = if several { format!("{name}, D = {size} m") } else { name.clone() };
                for &i in members {
                    runs[i].0.clone_from(&label);
                }
                baseline_of.push(cells.iter().position(|(b, d, _)| *b == 0 && d == size).filter(|_| *k > 0));
                group_origin.push((*k, several.then(|| (*size).clone())));
            }
            cells.iter().map(|(_, _, members)| (runs[members[0]].0.clone(), members.iter().map(|&i| &runs[i].1).collect())).collect()
        }
        None => {
            let mut labels: Vec<String> = runs.iter().map(|(g, _)| g.clone()).collect();
            labels.sort();
            labels.dedup();
            labels.into_iter().map(|label| {
                let members = runs.iter().filter(|(g, _)| *g == label).map(|(_, r)| r).collect();
                (label, members)
            }).collect()
        }
    };
    let heading = if args.compare { "experiment" } else { args.group_by.as_str() };
    let groups: Vec<GroupStats> = grouping
        .iter()
        .map(|(label, members)| {
            let mut beds: Vec<&str> = members.iter().map(|r| r.bed.as_str()).collect();
            beds.sort_unstable();
            beds.dedup();
            if (2..FEW_BEDS).contains(&beds.len()) {
                plunge_format::stderrln!(
                    "warning: {heading} = {label}: the exponent's bootstrap CI resamples only {} beds ({} distinct resamples): read it as a rough range, not a 95 % interval",
                    beds.len(),
                    distinct_resamples(beds.len())
                );
            }
            group_stats(label, members, &args.fit_options())
        })
        .collect();
    // Each group of another experiment against the baseline's group of its projectile size.
    let differences: Vec<NamedDifference<'_>> = grouping
        .iter()
        .zip(&baseline_of)
        .filter_map(|((experiment, members), baseline)| {
            let (baseline, baseline_runs) = &grouping[(*baseline)?];
            let difference = exponent_difference(baseline_runs, members, &args.fit_options())?;
            Some(NamedDifference { experiment, baseline, difference })
        })
        .collect();
    // Warnings on stderr, whatever the output's form (they were inside the readable table).
    for (_, r) in &runs {
        if let Some(d) = r.drag.filter(|d| d.poor_fit) {
            plunge_format::stderrln!(
                "warning: {}: eq. 1 (α, β, γ ≥ 0) leaves {:.0} % of the deceleration unexplained (Poncelet αv² + γ: {:.0} %): the drag law does not describe this descent",
                r.file,
                d.relative_residual * 100.0,
                d.poncelet.relative_residual * 100.0
            );
        }
    }
    let mut out = String::new();
    if args.json {
        let all: Vec<&RunStats> = runs.iter().map(|(_, r)| r).collect();
        let left_out: Vec<_> = left_out.iter().map(|(file, reason)| serde_json::json!({ "file": file, "reason": reason })).collect();
        let mut json = serde_json::json!({
            "layout": JSON_LAYOUT, "group_by": heading, "fit_options": args.fit_options(), "surface": args.surface,
            "runs": all, "left_out": left_out, "groups": groups
        });
        if let Some(experiments) = &experiments {
            json["experiments"] = serde_json::json!(experiments);
            json["exponent_differences"] = serde_json::json!(differences);
        }
        outln!(out, "{json}");
    } else if args.csv {
        outln!(out, "{CSV_COLUMNS}");
        for (group, r) in &runs {
            outln!(out, "{}", csv_row(r, group));
        }
    } else {
        if let Some(experiments) = &experiments {
            print_experiments(&mut out, experiments);
        }
        print_table(&mut out, &runs, &groups, heading);
        print_differences(&mut out, &differences);
    }
    if !print_report(&out) {
        return ExitCode::FAILURE;
    }
    if let Some(dir) = &args.plot {
        let extension = args.format.extension();
        let (fig2, fig3) = (format!("fig2-depth-vs-speed.{extension}"), format!("fig3-depth-vs-speed-loglog.{extension}"));
        let names: Vec<String> = match &experiments {
            Some(experiments) => group_origin
                .iter()
                .zip(&groups)
                .map(|((k, size), g)| {
                    let against = differences.iter().find(|d| d.experiment == g.group).map(|d| {
                        let ci = d.difference.ci95.map_or(String::new(), |i| format!(" [{:+.2}, {:+.2}]", i.low, i.high));
                        format!("\nb − b({}) = {:+.3}{ci}", d.baseline, d.difference.difference)
                    });
                    let size = size.as_ref().map_or(String::new(), |d| format!("\nD = {d} m"));
                    experiments[*k].legend_name() + &size + &against.unwrap_or_default()
                })
                .collect(),
            None => groups.iter().map(|g| plunge_tools::plot::group_label(&args.group_by, &g.group)).collect(),
        };
        let result = create_plot_folder("--plot", dir).and_then(|()| {
            plunge_tools::plot::depth_vs_speed(&groups, &names, &dir.join(&fig2), false)?;
            plunge_tools::plot::depth_vs_speed(&groups, &names, &dir.join(&fig3), true)?;
            Ok(())
        });
        if let Err(e) = result {
            plunge_format::stderrln!("error: {}", plunge_format::command_line::error_text(&e));
            return ExitCode::FAILURE;
        }
        plunge_format::stderrln!("wrote {}/{fig2} and {fig3}", dir.display());
    }
    if failed > 0 {
        plunge_format::stderrln!("{failed} of {} recordings could not be analysed", args.files.len());
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
