//! `plunge bench`: the impact stepper's speed on a bed, for side-by-side comparisons.

use std::path::PathBuf;

use anyhow::Context;

use super::scene_args::SceneArgs;

/// Time a fixed number of impact steps.
#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Bed CSV to launch the projectile on.
    #[arg(long)]
    bed: PathBuf,
    /// Steps to time.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
}

impl BenchCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        let file = std::fs::File::open(&self.bed).with_context(|| format!("cannot open {}", self.bed.display()))?;
        let bed = plunge::bed::csv::read(std::io::BufReader::new(file), scene.bed.density_kg_per_m3, scene.thickness_m)?;
        let mut start = plunge::run::impact::launch(&scene, &bed);
        let clock = std::time::Instant::now();
        for _ in 0..self.steps {
            start.stepper.step(&mut start.world, &mut ())?;
        }
        let seconds = clock.elapsed().as_secs_f64();
        let p = start.projectile;
        println!("plunge_steps_per_s={:.1}", self.steps as f64 / seconds);
        println!("atoms={}", start.world.particles.len());
        println!("neighbour_rebuilds={}", start.stepper.rebuilds());
        println!("candidate_pairs={}", start.world.contacts.bed.second.len());
        println!("contacts={}", start.world.tally.contact_count);
        println!("projectile_y_m={}", start.world.particles.position_m[p].y);
        println!("projectile_vy_m_per_s={}", start.world.particles.velocity_m_per_s[p].y);
        Ok(())
    }
}
