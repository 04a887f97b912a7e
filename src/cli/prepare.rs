//! `plunge prepare`: pour and settle a bed; write it as MCAP (recorded) or CSV.

use std::path::{Path, PathBuf};

use plunge::bed::settle::{settle, PrepareError, Preparation};
use plunge::bed::{self, SettledBed};
use plunge_format::output::PartialFile;
use plunge::record::metadata::{settled_bed_outcome, OUTCOME, STOP_REASON};
use plunge::record::RecorderOptions;
use plunge::scene::Scene;

use super::record_args::{create_recorder, run_metadata, RecordArgs};
use super::scene_args::{step_line, SceneChoice};
use super::signals;

/// Pour and settle a bed.
#[derive(clap::Args, Debug)]
pub struct PrepareCmd {
    #[command(flatten)]
    scene: SceneChoice,
    /// Output bed file: `.mcap` records the settling (its last /checkpoint is the bed, with
    /// its contact springs); `.csv` writes the discs only.
    #[arg(long, short = 'o', default_value = "bed.mcap")]
    output: PathBuf,
    #[command(flatten)]
    record: RecordArgs,
}

impl PrepareCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        check_bed_extension(&self.output)?;
        PartialFile::check_destination(&self.output)?;
        let bed = prepare_and_write(&scene, &self.output, &self.record, true)?;
        plunge_format::stdoutln!(
            "settled {} discs in {:.4} s simulated ({} steps), kinetic energy per disc {:.3e} J -> {}",
            bed.world.particles.len(),
            bed.time_s,
            bed.world.step,
            bed.kinetic_energy_per_disc_j,
            self.output.display()
        );
        Ok(())
    }
}

/// Where the finished recording of a preparation that did not settle was kept.
fn kept_as(kept: Option<std::path::PathBuf>) -> String {
    kept.map_or_else(String::new, |p| format!("its recording (finished, no bed) is kept as {}", p.display()))
}

/// The error of a preparation stopped by a signal at `time_s` of settling.
fn interrupted(path: &Path, time_s: f64) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: stopped by {} at t = {time_s} s of settling, before the bed settled{}",
        path.display(),
        signals::name(),
        if is_csv(path) { " (nothing written)" } else { "" }
    )
}

/// Refuses a bed output named neither `.mcap` nor `.csv`: the extension says which file is
/// written, and a recording under another name (`bed.txt`) would pass for something else.
fn check_bed_extension(path: &Path) -> anyhow::Result<()> {
    let mcap = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    anyhow::ensure!(
        mcap || is_csv(path),
        "-o {}: a bed is written as .mcap (the settling recorded, the bed its last checkpoint, with its springs) or .csv (the discs only); name the file with one of them",
        path.display()
    );
    Ok(())
}

/// True when `path` names a CSV bed file.
pub fn is_csv(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Prepares the bed of `scene` (progress on stderr when `verbose`) and writes it to `path`.
pub fn prepare_and_write(scene: &Scene, path: &Path, record: &RecordArgs, verbose: bool) -> anyhow::Result<SettledBed> {
    if verbose {
        plunge_format::stderrln!("{}", step_line("settle step", &scene.settle.step));
        let start = match scene.settle.protocol {
            plunge::bed::Protocol::Pour => "pouring",
            plunge::bed::Protocol::LatticeDrop => "dropping a jittered lattice of",
            plunge::bed::Protocol::SquareLatticeDrop => "dropping an offset square lattice of",
        };
        plunge_format::stderrln!("{start} {} discs (seed {})…", scene.bed.count, scene.seed);
    }
    let clock = std::time::Instant::now();
    let mut last_report = 0.0;
    let progress = |t: f64, ke: f64| {
        if verbose && t - last_report >= 0.05 {
            last_report = t;
            plunge_format::stderrln!("  t = {t:.3} s, kinetic energy per disc {ke:.3e} J");
        }
    };
    let preparation = Preparation::of(scene)?;
    let (mut stepper, world) = preparation.start();
    let dt = scene.settle.step.dt_s;
    let stop = signals::stop_flag();
    let bed = if is_csv(path) {
        let bed = settle(&preparation.rule, &mut stepper, world, &mut (), stop, progress).map_err(|e| match e {
            PrepareError::Interrupted { time_s, .. } => interrupted(path, time_s),
            e => e.into(),
        })?;
        let mut text = Vec::new();
        bed::csv::write(&mut text, &bed.state().discs)?;
        PartialFile::write(path, &text)?;
        bed
    } else {
        let options = record.options(RecorderOptions::prepare())?;
        let run = run_metadata("prepare", scene, &scene.settle.step, None, &options);
        let mut recorder = create_recorder(path, scene, options, dt, None, run)?;
        recorder.start(&world, dt)?;
        match settle(&preparation.rule, &mut stepper, world, &mut recorder, stop, progress) {
            Ok(bed) => {
                let outcome = settled_bed_outcome(bed.world.step, bed.time_s, bed.kinetic_energy_per_disc_j);
                recorder.metadata(OUTCOME, outcome)?;
                recorder.metadata(plunge_schemas::metadata::BED, super::bed_record::of_prepared(&bed.state().discs, scene.container.width_m))?;
                recorder.finish(&bed.world, dt)?;
                bed
            }
            // Nothing recorded is lost: the file is finished with the state reached and says it
            // is no bed, but keeps its temporary name, so that it never replaces a bed.
            Err(PrepareError::Interrupted { world, time_s }) => {
                let kept = recorder.unpublish();
                let outcome = [(STOP_REASON.to_string(), "interrupted".to_string()), ("time_s".to_string(), time_s.to_string())];
                recorder.metadata(OUTCOME, outcome.into())?;
                recorder.finish(&world, dt)?;
                return Err(interrupted(path, time_s).context(kept_as(kept)));
            }
            Err(e) => {
                let kept = recorder.unpublish();
                let _ = recorder.log(0, 0.0, plunge::record::LogLevel::Error, e.to_string());
                let _ = recorder.metadata(OUTCOME, [("error".to_string(), e.to_string())].into());
                recorder.close()?;
                return Err(anyhow::Error::new(e).context(kept_as(kept)));
            }
        }
    };
    if verbose {
        plunge_format::stderrln!("settled in {:.1} s wall time", clock.elapsed().as_secs_f64());
    }
    Ok(bed)
}
