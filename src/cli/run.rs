//! `plunge run`: one impact on a bed, recorded to MCAP.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use plunge::bed::BedState;
use plunge_format::output::{refuse_same_file, PartialFile};
use plunge::record::metadata::flatten;
use plunge::record::read::read_bed;
use plunge::record::{LogLevel, ProjectileContext, Recorder, RecorderOptions};
use plunge::run::ImpactSink;
use plunge::run::names::{bed_file_name, impact_file_name};
use plunge::run::{Impact, RunSummary, StopReason};
use plunge::scene::file::SceneFile;
use plunge::scene::Scene;
use plunge_schemas::metadata::PREPARATION_ONLY_PREFIX;

use super::bed_record;
use super::prepare::{is_csv, prepare_and_write};
use super::progress::{run_with_rows, ProgressArgs};
use super::record_args::{create_recorder, run_metadata, RecordArgs};
use super::scene_args::{step_line, SceneArgs, SceneChoice};
use super::signals;

/// Run one impact.
#[derive(clap::Args, Debug)]
pub struct RunCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Bed: a `.mcap` from `plunge prepare` (its last /checkpoint, springs included) or a bed
    /// CSV. Default: prepare the scene's bed into OUT_DIR/bed-seed<SEED>.mcap.
    #[arg(long)]
    bed: Option<PathBuf>,
    /// Take a CSV bed's discs as they are: the scene's `bed.count`, `bed.diameter_m` and
    /// `bed.diameter_spread` are set from them (recorded so, with `bed.defines_bed = true`).
    /// Default: a CSV bed must be the scene's bed (its count, radii, box and floor), else it is
    /// refused naming the first difference.
    #[arg(long)]
    bed_defines_bed: bool,
    /// Folder for the outputs.
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
    /// Recording file name [default run-seed<N>-v<v>mps.mcap, as `plunge sweep` names runs].
    #[arg(long, short = 'o')]
    output: Option<PathBuf>,
    /// Do not record (the stepper then pays nothing for recording).
    #[arg(long)]
    no_record: bool,
    #[command(flatten)]
    record: RecordArgs,
    #[command(flatten)]
    progress: ProgressArgs,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Scene keys a bed must share with the scene it is used in: the grains, the box, gravity, the
/// materials and the preparation (`settle.*`, which a run takes from its bed: a run on a bed of
/// another preparation was filed under the run scene's preparation, in the wrong experiment).
/// Conventions and the impact step may differ: the same bed under another contact convention
/// is a legitimate study.
const BED_KEYS: [&str; 7] = ["bed.", "box.", "thickness_m", "gravity_m_per_s2", "contact.bed_bed.", "contact.wall.", "settle."];

/// Keys under [`BED_KEYS`] that follow from others compared there (the settling step's dt and
/// checks follow from its N and the contacts), or that the projectile alone can move (t_c,min
/// counts the projectile's pairs): not the bed's to differ in.
const BED_KEYS_DERIVED: [&str; 3] = ["settle.step.dt_s", "settle.step.stability_limit_s", "settle.step.unstable"];

/// The scene with the seed and the preparation of the bed recording `bed` (a run's seed names
/// its packing, another `--seed` is refused; a run takes its bed's `[settle]` as its bed's
/// scene file states it, so that it is filed under the preparation its bed had), after
/// checking that the bed is this scene's: the first key of [`BED_KEYS`] whose value still
/// differs is named. Keys an older bed does not record are skipped; `None` for a bed without a
/// recorded seed.
fn scene_on_bed(scene_args: &SceneArgs, bed: &Path) -> anyhow::Result<Option<Scene>> {
    let of_bed = plunge::record::read::bed_scene(bed)?;
    let Some(seed) = of_bed.get("seed").and_then(|s| s.parse::<u64>().ok()) else {
        return Ok(None);
    };
    if let Some(given) = scene_args.choice.seed.filter(|s| *s != seed) {
        anyhow::bail!("--seed {given}: the bed {} was poured with seed {seed}, which is the run's seed (drop --seed)", bed.display());
    }
    let on_bed = SceneArgs { choice: SceneChoice { seed: Some(seed), ..scene_args.choice.clone() }, ..scene_args.clone() };
    let first_difference = |scene: &Scene| first_bed_difference(&of_bed, scene, &[]);
    let mut scene = on_bed.load()?;
    if let Some((key, bed_value, scene_value)) = first_difference(&scene).filter(|(key, ..)| key.starts_with(PREPARATION_ONLY_PREFIX)) {
        let recording = plunge_format::recording::Recording::open(bed)?;
        let text = recording.attachment("scene.toml")?.with_context(|| format!("the bed {} has no scene.toml attachment", bed.display()))?;
        let file: SceneFile = toml::from_str(&String::from_utf8_lossy(&text)).with_context(|| format!("the bed {}'s scene.toml", bed.display()))?;
        scene = on_bed.load_on_preparation(file.settle)?;
        plunge_format::stderrln!(
            "the run takes the preparation of its bed {} ({key} is {bed_value} there, {scene_value} in the scene): recorded so",
            bed.display()
        );
    }
    if let Some((key, bed_value, scene_value)) = first_difference(&scene) {
        anyhow::bail!("the bed {} is not this scene's bed: {key} is {bed_value} in the bed and {scene_value} in the scene", bed.display());
    }
    Ok(Some(scene))
}

impl RunCmd {
    pub fn run(self) -> anyhow::Result<std::process::ExitCode> {
        // The scene and the flags are validated before any bed is read.
        let progress = self.progress.interval()?;
        let mut scene = self.scene.load()?;
        match self.bed.as_deref() {
            Some(bed) if is_csv(bed) && self.bed_defines_bed => scene = scene_of_csv_bed(&self.scene, bed)?,
            Some(bed) if self.bed_defines_bed => {
                anyhow::bail!("--bed-defines-bed is for CSV beds: the bed recording {} is its own scene's bed", bed.display())
            }
            None if self.bed_defines_bed => anyhow::bail!("--bed-defines-bed needs a CSV bed (--bed FILE.csv)"),
            Some(bed) if !is_csv(bed) => scene = scene_on_bed(&self.scene, bed)?.unwrap_or(scene),
            _ => {}
        }
        std::fs::create_dir_all(&self.out_dir)
            .with_context(|| format!("cannot create {}", self.out_dir.display()))?;
        let path = self.out_dir.join(self.output.clone().unwrap_or_else(|| {
            PathBuf::from(impact_file_name(scene.seed, None, None, scene.projectile.impact_speed_m_per_s))
        }));
        if self.bed.is_none() {
            let bed_path = default_bed_path(&self.out_dir, &scene);
            PartialFile::check_destination(&bed_path)?;
            refuse_to_replace_another_bed(&bed_path, &scene)?;
        }
        if !self.no_record {
            PartialFile::check_destination(&path)?;
            match &self.bed {
                Some(bed) => refuse_same_file(bed, "bed", &path)?,
                None => anyhow::ensure!(
                    path != default_bed_path(&self.out_dir, &scene),
                    "output {} is where the bed is prepared (no --bed given): choose another output",
                    path.display()
                ),
            }
        }
        let bed = load_bed(&scene, self.bed.as_deref(), &self.out_dir, self.bed_defines_bed)?;
        if !self.no_record {
            // The bed just prepared may be the output under another spelling.
            refuse_same_file(&bed.path, "bed", &path)?;
        }
        plunge_format::stderrln!("{}", step_line("impact step", &scene.time));
        plunge_format::stderrln!(
            "impact at {} m/s on {} discs, time cap {} s…",
            scene.projectile.impact_speed_m_per_s,
            bed.state.discs.len(),
            scene.stop.time_cap_s
        );
        let mut impact = Impact::launch(&scene, &bed.state);
        if self.no_record {
            let summary = run_with_rows(&mut impact, &mut (), progress)?;
            return report(&summary, &scene, self.json);
        }
        record_impact(&scene, impact, &path, &self.record, &bed, self.json, progress)
    }
}

/// The scene with the disc count and sizes of the CSV bed at `path` (`--bed-defines-bed`),
/// set as `--set` would set them, so that they are validated and recorded as the scene's.
fn scene_of_csv_bed(scene_args: &SceneArgs, path: &Path) -> anyhow::Result<Scene> {
    let file = std::fs::File::open(path).with_context(|| format!("cannot open bed {}", path.display()))?;
    // Masses do not matter here: the bed is read again with the scene's density.
    let discs = plunge::bed::csv::read(std::io::BufReader::new(file), 1.0, 1.0).with_context(|| format!("bed {}", path.display()))?;
    let (count, radius_m, spread) = plunge::bed::fit::described_by(&discs);
    let mut choice = scene_args.choice.clone();
    choice.set.extend([format!("bed.count={count}"), format!("bed.diameter_m={}", 2.0 * radius_m), format!("bed.diameter_spread={spread}")]);
    SceneArgs { choice, ..scene_args.clone() }.load().with_context(|| format!("--bed-defines-bed: the scene of the bed {}", path.display()))
}

/// Refuses to prepare the bed of `scene` onto `path` when a file there is not a bed of this
/// scene's preparation (another scene's bed, or no bed recording): `run` without `--bed`
/// replaced it, whatever it was. A bed of this scene is prepared anew (the same bed: the
/// preparation is deterministic).
fn refuse_to_replace_another_bed(path: &Path, scene: &Scene) -> anyhow::Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let keep = "give it with --bed, move it, or choose another --out-dir";
    let of_bed = plunge::record::read::bed_scene(path)
        .map_err(|e| anyhow::anyhow!("{} exists and is no bed recording to prepare anew ({e}): {keep}", path.display()))?;
    if let Some((key, bed_value, scene_value)) = first_bed_difference(&of_bed, scene, &["seed"]) {
        anyhow::bail!(
            "{} is another scene's bed ({key} is {bed_value} there, {scene_value} in this scene): preparing this scene's bed would replace it; {keep}",
            path.display()
        );
    }
    Ok(())
}

/// The first key a bed shares with its scene ([`bed_key`], and the keys `also`) whose value
/// in the bed's flattened scene `of_bed` is not `scene`'s: the key, the bed's value and the
/// scene's. Keys the scene does not have (an older bed's) are skipped.
fn first_bed_difference(of_bed: &BTreeMap<String, String>, scene: &Scene, also: &[&str]) -> Option<(String, String, String)> {
    let of_scene = flatten(scene);
    of_bed.iter().filter(|(k, _)| bed_key(k) || also.contains(&k.as_str())).find_map(|(key, bed_value)| {
        of_scene.get(key).filter(|v| *v != bed_value).map(|scene_value| (key.clone(), bed_value.clone(), scene_value.clone()))
    })
}

/// Where `run` prepares the bed of `scene` when none is given.
fn default_bed_path(out_dir: &Path, scene: &Scene) -> PathBuf {
    out_dir.join(bed_file_name(scene.seed))
}

/// Key of the surface height (m) in the `run` metadata of an impact recording.
pub const SURFACE_KEY: &str = "surface_height_m";

/// Runs `impact` to its end recorded at `path`, finishing the file whatever happens, with a
/// progress row on stderr every `progress` of wall-clock time, and prints the summary.
pub fn record_impact(
    scene: &Scene,
    impact: Impact,
    path: &Path,
    record: &RecordArgs,
    bed: &LoadedBed,
    json: bool,
    progress: Option<Duration>,
) -> anyhow::Result<std::process::ExitCode> {
    let online = record_run(scene, impact, path, record.options(RecorderOptions::impact())?, bed, progress)?;
    report_recorded(scene, &online, path, json)
}

/// Prints what the recording at `path` of a run that ended with `online` says: the offline
/// analysis of the file just written (the same numbers as `plunge-stats` gives for it, by
/// construction) and the online timing; the exit status says how the run ended.
pub fn report_recorded(scene: &Scene, online: &RunSummary, path: &Path, json: bool) -> anyhow::Result<std::process::ExitCode> {
    let stats = plunge_tools::analysis::analyse(&plunge_format::recording::Recording::open(path)?)?;
    plunge_format::stderrln!("wrote {}", path.display());
    if stats.overlap_beyond_validity {
        plunge_format::stderrln!("warning: {}", overlap_warning(stats.max_overlap_ratio, scene));
    }
    if json {
        plunge_format::stdoutln!("{}", serde_json::json!({ "analysis": stats, "timing": timing(online) }));
    } else {
        plunge_format::stdout!("{}", stats.report());
        print_timing(online);
    }
    Ok(exit_status(online))
}

/// Runs `impact`, just launched, recorded at `path`, finishing the file whatever happens, with
/// a progress row on stderr every `progress` of wall-clock time; returns the online summary.
pub fn record_run(
    scene: &Scene,
    impact: Impact,
    path: &Path,
    options: RecorderOptions,
    bed: &LoadedBed,
    progress: Option<Duration>,
) -> anyhow::Result<RunSummary> {
    let dt = scene.time.dt_s;
    let mut run = run_metadata("impact", scene, &scene.time, Some(&bed.path), &options);
    run.insert(SURFACE_KEY.into(), impact.surface_m.to_string());
    run.insert(plunge_schemas::metadata::BED_CONTENT_SHA256.into(), plunge::run::identity::launch_bed_sha256(&impact.world, impact.projectile));
    let mut recorder = create_recorder(path, scene, options, dt, Some(projectile_context(&impact)), run)?;
    recorder.metadata(plunge_schemas::metadata::BED, bed.record.clone())?;
    recorder.start(&impact.world, dt)?;
    recorder.observed(impact.world.step, || impact.monitors())?;
    run_recorded(scene, impact, recorder, progress)
}

/// Where the recorder of `impact` finds the projectile and measures depth from.
pub fn projectile_context(impact: &Impact) -> ProjectileContext {
    ProjectileContext { index: impact.projectile, surface_m: impact.surface_m }
}

/// Steps `impact` to its end into `recorder` (started, or continued from a checkpoint),
/// finishing the file whatever happens; returns the online summary.
pub fn run_recorded(scene: &Scene, mut impact: Impact, mut recorder: Recorder, progress: Option<Duration>) -> anyhow::Result<RunSummary> {
    let dt = scene.time.dt_s;
    let result = run_with_rows(&mut impact, &mut recorder, progress);
    let (step, time_s) = (impact.world.step, impact.world.step as f64 * dt);
    let close = || -> Result<(), plunge::record::RecordError> {
        match &result {
            Ok(s) => {
                if s.overlap_beyond_validity {
                    recorder.log(step, time_s, LogLevel::Warning, overlap_warning(s.max_overlap_ratio, scene))?;
                }
                let mut outcome = flatten(s);
                // Wall-clock figures differ between identical runs, and the neighbour-list
                // rebuilds between a run and its resumed twin (a resume rebuilds): printed,
                // never recorded.
                for key in ["wall_time_s", "steps_per_s", "neighbour_rebuilds"] {
                    outcome.remove(key);
                }
                recorder.metadata("outcome", outcome)?;
            }
            Err(e) => {
                recorder.log(step, time_s, LogLevel::Error, e.to_string())?;
                recorder.metadata("outcome", [("error".to_string(), e.to_string())].into())?;
            }
        }
        recorder.finish_with(&impact.world, dt, Some(impact.monitors())).map(|_| ())
    };
    let closed = close();
    // The run's own error comes first: when it is the recorder's (a full disk), what the
    // closing attempts say after it ("writer stopped") would hide it.
    let summary = result?;
    closed?;
    Ok(summary)
}

fn timing(s: &RunSummary) -> serde_json::Value {
    serde_json::json!({
        "steps": s.steps,
        "dt_s": s.dt_s,
        "steps_per_contact": s.steps_per_contact,
        "neighbour_rebuilds": s.neighbour_rebuilds,
        "wall_time_s": s.wall_time_s,
        "steps_per_s": s.steps_per_s,
    })
}

fn print_timing(s: &RunSummary) {
    plunge_format::stdoutln!("steps                 {} (dt = {:.4e} s, N = {:.1})", s.steps, s.dt_s, s.steps_per_contact);
    plunge_format::stdoutln!("wall time             {:.2} s ({:.0} steps/s)", s.wall_time_s, s.steps_per_s);
}

fn exit_status(s: &RunSummary) -> std::process::ExitCode {
    if s.stop_reason == StopReason::Interrupted {
        plunge_format::stderrln!("interrupted by {}: the recording is complete up to step {}", signals::name(), s.steps);
        std::process::ExitCode::from(signals::exit_status().unwrap_or(130))
    } else {
        std::process::ExitCode::SUCCESS
    }
}

/// Prints the online summary of an unrecorded run; the exit status says how it ended.
fn report(summary: &RunSummary, scene: &Scene, json: bool) -> anyhow::Result<std::process::ExitCode> {
    if summary.overlap_beyond_validity {
        plunge_format::stderrln!("warning: {}", overlap_warning(summary.max_overlap_ratio, scene));
    }
    if json {
        plunge_format::stdoutln!("{}", serde_json::to_string(summary)?);
    } else {
        print_summary(summary, scene);
    }
    Ok(exit_status(summary))
}

fn overlap_warning(max_overlap_ratio: f64, scene: &Scene) -> String {
    format!(
        "max overlap {:.3} × the smaller radius (> stop.overlap_warning_ratio = {}): the contacts are too soft \
         for this speed, the linear spring model is beyond its validity",
        max_overlap_ratio, scene.stop.overlap_warning_ratio
    )
}

/// The bed of a run, where it came from and what a run on it records of it.
pub struct LoadedBed {
    /// Its discs and springs.
    pub state: BedState,
    /// Its file (given, or prepared by the run).
    pub path: PathBuf,
    /// The `bed` metadata record a run on it records (`bed_record`).
    pub record: BTreeMap<String, String>,
}

/// Whether a scene key is one a bed must share with the scene it is used in ([`BED_KEYS`]).
fn bed_key(key: &str) -> bool {
    BED_KEYS.iter().any(|p| key.starts_with(p)) && !BED_KEYS_DERIVED.contains(&key)
}

/// The bed of a run: from `bed` (MCAP checkpoint or CSV), or prepared into `out_dir`. A CSV bed
/// must be the scene's bed ([`plunge::bed::fit`]); `defines_bed` says the scene was made
/// from it (`--bed-defines-bed`), which its record says.
pub fn load_bed(scene: &Scene, bed: Option<&Path>, out_dir: &Path, defines_bed: bool) -> anyhow::Result<LoadedBed> {
    let width_m = scene.container.width_m;
    let (state, path, of_bed) = match bed {
        Some(path) if is_csv(path) => {
            let file = std::fs::File::open(path).with_context(|| format!("cannot open bed {}", path.display()))?;
            let (discs, lines) = plunge::bed::csv::read_numbered(
                std::io::BufReader::new(file),
                scene.bed.density_kg_per_m3,
                scene.thickness_m,
            )
            .with_context(|| format!("bed {}", path.display()))?;
            // A bed from another code may lie outside the box, move absurdly fast or overlap more
            // than a bed at rest can: refused, naming the lines, rather than run.
            let c = &scene.container;
            plunge::bed::bounds::check(&discs, c.width_m, c.height_m, scene.time.dt_s, Some(&lines))
                .with_context(|| format!("bed {}", path.display()))?;
            plunge::bed::overlap::check(&discs, &scene.walls(), Some(&lines))
                .with_context(|| format!("bed {}", path.display()))?;
            let described = plunge::bed::fit::Described {
                count: scene.bed.count,
                radius_m: scene.bed.radius_m,
                diameter_spread: scene.bed.diameter_spread,
                width_m,
            };
            plunge::bed::fit::check(&discs, &described, Some(&lines)).with_context(|| format!("bed {}", path.display()))?;
            let record = bed_record::of_csv(&discs, width_m, defines_bed);
            return Ok(LoadedBed { state: BedState { discs, springs: Vec::new() }, path: path.to_path_buf(), record });
        }
        Some(path) => {
            let checkpoint = read_bed(path)?;
            let p = &checkpoint.particles;
            let discs = (0..p.len()).map(|i| p.disc(i)).collect();
            (BedState { discs, springs: checkpoint.springs }, path.to_path_buf(), plunge::record::read::bed_scene(path)?)
        }
        None => {
            // The bed is recorded as `plunge prepare` records one: the run's recording flags
            // (--frame-interval-s 0, say) are the run's, not its bed's. Its scene is this one.
            let path = default_bed_path(out_dir, scene);
            (prepare_and_write(scene, &path, &RecordArgs::default(), true)?.state(), path, flatten(scene))
        }
    };
    let record = bed_record::of_recording(&of_bed, bed_key, &state.discs, width_m);
    Ok(LoadedBed { state, path, record })
}

fn print_summary(s: &RunSummary, scene: &Scene) {
    plunge_format::stdoutln!("impact speed          {} m/s", s.impact_speed_m_per_s);
    plunge_format::stdoutln!(
        "max depth             {:.3} mm = {:.2} d (grain) = {:.2} D (projectile)",
        s.max_depth_m * 1e3,
        s.max_depth_over_grain_diameter,
        s.max_depth_m / s.projectile_diameter_m
    );
    plunge_format::stdoutln!("time of max depth     {:.4} ms", s.time_of_max_depth_s * 1e3);
    if scene.stop.rule == plunge_format::descent::StopRule::Rest {
        plunge_format::stdoutln!(
            "first descent         {:.3} mm at {:.4} ms (its deepest point)",
            s.first_descent_max_depth_m * 1e3,
            s.time_of_first_descent_max_depth_s * 1e3
        );
    }
    plunge_format::stdoutln!("final depth           {:.3} mm", s.final_depth_m * 1e3);
    match s.exit_speed_m_per_s {
        Some(v) => plunge_format::stdoutln!("stop                  {} at {v:.3} m/s", s.stop_reason.label()),
        None => plunge_format::stdoutln!("stop                  {}", s.stop_reason.label()),
    }
    plunge_format::stdoutln!("peak deceleration     {:.4e} m/s²", s.peak_deceleration_m_per_s2);
    plunge_format::stdoutln!(
        "max overlap ratio     {:.3} (δ / smaller radius){}",
        s.max_overlap_ratio,
        if s.overlap_beyond_validity {
            format!(" — beyond the {} validity threshold", scene.stop.overlap_warning_ratio)
        } else {
            String::new()
        }
    );
    plunge_format::stdoutln!("energy-balance error  {:.3e} (of the launch kinetic energy)", s.energy_balance_error);
    print_timing(s);
}
