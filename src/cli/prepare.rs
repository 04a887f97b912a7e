//! `plunge prepare`: pour and settle a bed, write it as CSV.

use std::path::{Path, PathBuf};

use anyhow::Context;
use plunge::bed::{self, SettledBed};
use plunge::scene::Scene;

use super::scene_args::{report_step, SceneArgs};

/// Pour and settle a bed.
#[derive(clap::Args, Debug)]
pub struct PrepareCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output bed file (CSV).
    #[arg(long, short = 'o', default_value = "bed.csv")]
    output: PathBuf,
}

impl PrepareCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        let bed = prepare_and_write(&scene, &self.output)?;
        println!(
            "settled {} discs in {:.4} s simulated ({} steps), kinetic energy per disc {:.3e} J -> {}",
            bed.discs.len(),
            bed.time_s,
            bed.steps,
            bed.kinetic_energy_per_disc_j,
            self.output.display()
        );
        Ok(())
    }
}

/// Prepares the bed of `scene` (progress on stderr) and writes it to `path`.
pub fn prepare_and_write(scene: &Scene, path: &Path) -> anyhow::Result<SettledBed> {
    report_step("settle step", &scene.settle.step);
    eprintln!("pouring {} discs (seed {})…", scene.bed.count, scene.seed);
    let clock = std::time::Instant::now();
    let mut last_report = 0.0;
    let bed = bed::prepare(scene, |t, ke| {
        if t - last_report >= 0.05 {
            last_report = t;
            eprintln!("  t = {t:.3} s, kinetic energy per disc {ke:.3e} J");
        }
    })?;
    eprintln!("settled in {:.1} s wall time", clock.elapsed().as_secs_f64());
    let file = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    bed::csv::write(std::io::BufWriter::new(file), &bed.discs)?;
    Ok(bed)
}
