//! `plunge run`: one impact on a bed.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use plunge::physics::DiscSpec;
use plunge::run::{run_impact, RunSummary};
use plunge::scene::Scene;

use super::prepare::prepare_and_write;
use super::scene_args::{report_step, SceneArgs};

/// Run one impact.
#[derive(clap::Args, Debug)]
pub struct RunCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Bed CSV; default: prepare the scene's bed and write it to OUT_DIR/bed-seed<SEED>.csv.
    #[arg(long)]
    bed: Option<PathBuf>,
    /// Folder for the outputs.
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
    /// Projectile sample interval in steps for the trajectory CSV.
    #[arg(long, default_value_t = 20)]
    sample_every_steps: u64,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

impl RunCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        std::fs::create_dir_all(&self.out_dir)
            .with_context(|| format!("cannot create {}", self.out_dir.display()))?;
        let bed = load_bed(&scene, self.bed.as_ref(), &self.out_dir)?;
        report_step("impact step", &scene.time);
        eprintln!(
            "impact at {} m/s on {} discs, time cap {} s…",
            scene.projectile.impact_speed_m_per_s,
            bed.len(),
            scene.stop.time_cap_s
        );
        let outcome = run_impact(&scene, &bed, &mut (), self.sample_every_steps)?;
        let s = &outcome.summary;
        let stem = format!("run-{}mps-seed{}", scene.projectile.impact_speed_m_per_s, scene.seed);
        let trace_path = self.out_dir.join(format!("{stem}-projectile.csv"));
        let mut trace = std::io::BufWriter::new(
            std::fs::File::create(&trace_path).with_context(|| format!("cannot create {}", trace_path.display()))?,
        );
        writeln!(trace, "{}", plunge::run::trace::ProjectileSample::CSV_HEADER)?;
        for sample in &outcome.samples {
            writeln!(trace, "{}", sample.csv_row())?;
        }
        let summary_path = self.out_dir.join(format!("{stem}.json"));
        std::fs::write(&summary_path, serde_json::to_string_pretty(s)? + "\n")
            .with_context(|| format!("cannot write {}", summary_path.display()))?;
        if s.overlap_beyond_validity {
            eprintln!(
                "warning: max overlap {:.3} × the smaller radius (> {} of stop.overlap_warning_ratio): \
                 the contacts are too soft for this speed, the linear spring model is beyond its validity",
                s.max_overlap_ratio, scene.stop.overlap_warning_ratio
            );
        }
        eprintln!("wrote {} and {}", summary_path.display(), trace_path.display());
        if self.json {
            println!("{}", serde_json::to_string(s)?);
        } else {
            print_summary(s, &scene);
        }
        Ok(())
    }
}

fn load_bed(scene: &Scene, bed: Option<&PathBuf>, out_dir: &std::path::Path) -> anyhow::Result<Vec<DiscSpec>> {
    match bed {
        Some(path) => {
            let file = std::fs::File::open(path).with_context(|| format!("cannot open bed {}", path.display()))?;
            Ok(plunge::bed::csv::read(std::io::BufReader::new(file), scene.bed.density_kg_per_m3, scene.thickness_m)
                .with_context(|| format!("bed {}", path.display()))?)
        }
        None => {
            let path = out_dir.join(format!("bed-seed{}.csv", scene.seed));
            Ok(prepare_and_write(scene, &path)?.discs)
        }
    }
}

fn print_summary(s: &RunSummary, scene: &Scene) {
    println!("impact speed          {} m/s", s.impact_speed_m_per_s);
    println!(
        "max depth             {:.3} mm = {:.2} d (grain) = {:.2} D (projectile)",
        s.max_depth_m * 1e3,
        s.max_depth_over_grain_diameter,
        s.max_depth_m / s.projectile_diameter_m
    );
    println!("time of max depth     {:.4} ms", s.time_of_max_depth_s * 1e3);
    println!("final depth           {:.3} mm", s.final_depth_m * 1e3);
    println!("stop                  {}", s.stop_reason.label());
    println!("peak deceleration     {:.4e} m/s²", s.peak_deceleration_m_per_s2);
    println!(
        "max overlap ratio     {:.3} (δ / smaller radius){}",
        s.max_overlap_ratio,
        if s.overlap_beyond_validity {
            format!(" — beyond the {} validity threshold", scene.stop.overlap_warning_ratio)
        } else {
            String::new()
        }
    );
    println!("energy-balance error  {:.3e} (of the launch kinetic energy)", s.energy_balance_error);
    println!("steps                 {} (dt = {:.4e} s, N = {:.1})", s.steps, s.dt_s, s.steps_per_contact);
    println!("wall time             {:.2} s ({:.0} steps/s)", s.wall_time_s, s.steps_per_s);
}
