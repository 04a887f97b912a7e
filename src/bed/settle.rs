//! `prepare`: pour the bed and let it settle under gravity with the settling step, until the
//! kinetic energy per disc falls below the scene's threshold.

use crate::physics::{DiscSpec, Particles, StepError, Stepper, StepperConfig, World};
use crate::scene::Scene;

use super::pour::{pour, PourError};

/// Steps between two checks of the settling criterion.
const CHECK_EVERY_STEPS: u64 = 200;

/// A settled bed and how it got there.
#[derive(Clone, Debug, PartialEq)]
pub struct SettledBed {
    /// The discs, sorted by layer (rows one diameter high) and then by x.
    pub discs: Vec<DiscSpec>,
    /// Simulated settling time (s).
    pub time_s: f64,
    /// Settling steps.
    pub steps: u64,
    /// Kinetic energy per disc at the end (J).
    pub kinetic_energy_per_disc_j: f64,
}

/// Why a bed could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    /// The pour failed.
    #[error(transparent)]
    Pour(#[from] PourError),
    /// The settling run failed.
    #[error("settling: {0}")]
    Step(#[from] StepError<std::convert::Infallible>),
    /// The bed did not settle in time.
    #[error("bed not settled after settle.max_time_s = {max_time_s} s: kinetic energy per disc {kinetic_energy_per_disc_j:e} J > settle.kinetic_energy_per_disc_j = {threshold_j:e} J")]
    NotSettled {
        /// The limit (s).
        max_time_s: f64,
        /// Kinetic energy per disc reached (J).
        kinetic_energy_per_disc_j: f64,
        /// The threshold (J).
        threshold_j: f64,
    },
}

/// The stepper configuration of `scene` with the given step and no projectile.
pub fn bed_stepper_config(scene: &Scene, dt_s: f64) -> StepperConfig {
    StepperConfig {
        dt_s,
        gravity_m_per_s2: scene.gravity_m_per_s2,
        skin_m: scene.skin_m,
        laws: scene.laws,
        options: scene.options,
        walls: scene.walls(),
    }
}

/// Pours and settles the bed of `scene`. `progress` is called at every check with the
/// simulated time (s) and the kinetic energy per disc (J).
pub fn prepare(scene: &Scene, mut progress: impl FnMut(f64, f64)) -> Result<SettledBed, PrepareError> {
    let discs = pour(scene)?;
    let top_m = discs.iter().map(|d| d.position_m.y).fold(0.0, f64::max);
    // Nothing can be settled before the highest disc could have fallen to the floor.
    let min_time_s = (2.0 * top_m / scene.gravity_m_per_s2.length().max(f64::MIN_POSITIVE)).sqrt();
    let dt_s = scene.settle.step.dt_s;
    let mut stepper = Stepper::new(bed_stepper_config(scene, dt_s));
    let mut world = World::new(Particles::new(&discs, None));
    stepper.prime(&mut world);
    let count = world.particles.len() as f64;
    let threshold_j = scene.settle.kinetic_energy_per_disc_j;
    let max_steps = (scene.settle.max_time_s / dt_s).ceil() as u64;
    loop {
        stepper.step(&mut world, &mut ())?;
        if world.step % CHECK_EVERY_STEPS != 0 {
            continue;
        }
        let time_s = world.step as f64 * dt_s;
        let per_disc_j = (world.ledger.kinetic_j + world.ledger.rotational_j) / count;
        progress(time_s, per_disc_j);
        if time_s >= min_time_s && per_disc_j < threshold_j {
            return Ok(SettledBed {
                discs: sorted_by_layer(&world.particles, 2.0 * scene.bed.radius_m),
                time_s,
                steps: world.step,
                kinetic_energy_per_disc_j: per_disc_j,
            });
        }
        if world.step >= max_steps {
            return Err(PrepareError::NotSettled {
                max_time_s: scene.settle.max_time_s,
                kinetic_energy_per_disc_j: per_disc_j,
                threshold_j,
            });
        }
    }
}

/// The discs in rows of `row_m` height, bottom to top, each row by x: neighbours in space
/// become neighbours in memory, which keeps the contact kernel's accesses local.
fn sorted_by_layer(p: &Particles, row_m: f64) -> Vec<DiscSpec> {
    let mut discs: Vec<DiscSpec> = (0..p.len()).map(|i| p.disc(i)).collect();
    discs.sort_by(|a, b| {
        let ra = (a.position_m.y / row_m).floor();
        let rb = (b.position_m.y / row_m).floor();
        ra.total_cmp(&rb).then(a.position_m.x.total_cmp(&b.position_m.x))
    });
    discs
}
