//! `prepare`: pour the bed and let it settle under gravity with the settling step, until the
//! kinetic energy per disc has stayed below the scene's threshold for its quiet time.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::physics::{DiscSpec, Particles, SpringRecord, StepError, StepSink, Stepper, StepperConfig, World};
use crate::scene::Scene;

use super::agitation::agitate;
use super::lattice::lattice_drop;
use super::pour::{pour, PourError};
use super::square_lattice::square_lattice_drop;
use super::{sizes, Protocol};

/// Steps between two checks of the settling criterion.
const CHECK_EVERY_STEPS: u64 = 200;

/// A bed to shoot at: its discs and the tangential springs of its contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct BedState {
    /// The discs (bed only).
    pub discs: Vec<DiscSpec>,
    /// Non-zero springs (empty for a bed read from CSV).
    pub springs: Vec<SpringRecord>,
}

/// A settled bed and how it got there.
#[derive(Clone, Debug, PartialEq)]
pub struct SettledBed {
    /// The settled world (its last state).
    pub world: World,
    /// The settling step (s).
    pub dt_s: f64,
    /// Simulated settling time (s).
    pub time_s: f64,
    /// Kinetic energy per disc at the end (J).
    pub kinetic_energy_per_disc_j: f64,
}

impl SettledBed {
    /// The discs and springs of the settled bed.
    pub fn state(&self) -> BedState {
        let p = &self.world.particles;
        BedState { discs: (0..p.len()).map(|i| p.disc(i)).collect(), springs: self.world.contacts.springs(None) }
    }
}

/// Why a bed could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError<E: std::error::Error + 'static> {
    /// The pour failed.
    #[error(transparent)]
    Pour(#[from] PourError),
    /// The settling run failed.
    #[error("settling: {0}")]
    Step(#[from] StepError<E>),
    /// Gravity does not pull the discs toward the floor, so they cannot settle on it.
    #[error("a bed cannot settle: gravity.acceleration_m_per_s2 = [{}, {}] m/s² does not pull the discs down onto the floor (its y component must be < 0)", gravity_m_per_s2[0], gravity_m_per_s2[1])]
    NoGravity {
        /// The scene's gravity (m/s²).
        gravity_m_per_s2: [f64; 2],
    },
    /// A stop was requested (`interrupt` set) before the bed settled.
    #[error("stopped at t = {time_s} s of settling, before the bed settled")]
    Interrupted {
        /// The world as it stood (unsettled).
        world: Box<World>,
        /// Simulated settling time (s).
        time_s: f64,
    },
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

/// The stepper configuration of `scene` with the given step.
pub fn stepper_config(scene: &Scene, dt_s: f64) -> StepperConfig {
    StepperConfig {
        dt_s,
        gravity_m_per_s2: scene.gravity_m_per_s2,
        skin_m: scene.skin_m,
        laws: scene.contact.laws,
        options: scene.options,
        walls: scene.walls(),
        parallel_min_discs: crate::physics::stepper::PARALLEL_MIN_DISCS,
        sleep: None,
        kernel: crate::physics::kernel::Kernel::default(),
    }
}

/// The discs of `scene` as its settling run starts: their sizes (`bed::sizes`), placed as
/// `settle.protocol` says, given their initial velocities (`bed::agitation`).
pub fn starting_discs(scene: &Scene) -> Result<Vec<DiscSpec>, PourError> {
    let radii = sizes::radii(scene);
    let mut discs = match scene.settle.protocol {
        Protocol::Pour => pour(scene, &radii)?,
        Protocol::LatticeDrop => lattice_drop(scene, &radii),
        Protocol::SquareLatticeDrop => square_lattice_drop(scene, &radii),
    };
    agitate(&mut discs, scene.settle.initial_velocity_rms_m_per_s, scene.seed);
    Ok(discs)
}

/// The stepper configuration of `scene`'s settling run: its settling step, and the
/// preparation's friction coefficients (`settle.bed_bed_friction_coefficient`,
/// `settle.wall_friction_coefficient`) in place of the contacts' own. A bed settles without
/// its projectile, so the projectile's law is set to the bed's: a scene that differs only in
/// its projectile's contact has the same preparation (and shares its beds in a bed cache).
pub fn settling_stepper_config(scene: &Scene) -> StepperConfig {
    let mut config = stepper_config(scene, scene.settle.step.dt_s);
    config.laws.bed_bed.friction_coefficient = scene.settle.bed_bed_friction_coefficient;
    config.laws.wall.friction_coefficient = scene.settle.wall_friction_coefficient;
    config.laws.projectile_bed = config.laws.bed_bed;
    config
}

/// When a settling run stops (a scene's `settle` keys).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleRule {
    /// Settled when the kinetic energy per disc is below this (J) …
    pub kinetic_energy_per_disc_j: f64,
    /// … continuously for this long (s).
    pub quiet_time_s: f64,
    /// Give up after this simulated time (s).
    pub max_time_s: f64,
}

/// Everything a bed's preparation computes from: its starting discs, the settling stepper's
/// configuration and the stop rule. [`settle`] reads nothing else, so two scenes with equal
/// preparations settle to the same bits (the bed cache keys beds by it).
#[derive(Clone, Debug, PartialEq)]
pub struct Preparation {
    /// The discs as the settling run starts ([`starting_discs`]).
    pub discs: Vec<DiscSpec>,
    /// The settling run's stepper ([`settling_stepper_config`]).
    pub config: StepperConfig,
    /// When it stops.
    pub rule: SettleRule,
}

impl Preparation {
    /// The preparation of `scene`'s bed.
    pub fn of(scene: &Scene) -> Result<Preparation, PourError> {
        let rule = SettleRule {
            kinetic_energy_per_disc_j: scene.settle.kinetic_energy_per_disc_j,
            quiet_time_s: scene.settle.quiet_time_s,
            max_time_s: scene.settle.max_time_s,
        };
        Ok(Preparation { discs: starting_discs(scene)?, config: settling_stepper_config(scene), rule })
    }

    /// The stepper and primed world at the start of the settling run.
    pub fn start(&self) -> (Stepper, World) {
        let mut stepper = Stepper::new(self.config.clone());
        let mut world = World::new(Particles::new(&self.discs, None));
        stepper.prime(&mut world);
        (stepper, world)
    }
}

/// Settles a poured `world` (from [`Preparation::start`]) under the stepper's gravity, showing
/// every step to `sink`, until it meets `rule` or `interrupt` is set. `progress` is called at every check with the
/// simulated time (s) and the kinetic energy per disc (J).
pub fn settle<S: StepSink>(
    rule: &SettleRule,
    stepper: &mut Stepper,
    mut world: World,
    sink: &mut S,
    interrupt: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<SettledBed, PrepareError<S::Error>> {
    let gravity_m_per_s2 = stepper.config().gravity_m_per_s2;
    if gravity_m_per_s2.y >= 0.0 {
        return Err(PrepareError::NoGravity { gravity_m_per_s2: gravity_m_per_s2.to_array() });
    }
    let top_m = world.particles.position_m.iter().map(|p| p.y).fold(0.0, f64::max);
    // Nothing can be settled before the highest disc could have fallen to the floor.
    let min_time_s = (2.0 * top_m / gravity_m_per_s2.length().max(f64::MIN_POSITIVE)).sqrt();
    let dt_s = stepper.config().dt_s;
    let count = world.particles.len() as f64;
    let threshold_j = rule.kinetic_energy_per_disc_j;
    let max_steps = (rule.max_time_s / dt_s).ceil() as u64;
    let mut quiet_since_s = None;
    loop {
        stepper.step(&mut world, sink)?;
        if world.step % CHECK_EVERY_STEPS != 0 {
            continue;
        }
        let time_s = world.step as f64 * dt_s;
        if interrupt.load(Ordering::Relaxed) {
            return Err(PrepareError::Interrupted { world: Box::new(world), time_s });
        }
        let per_disc_j = (world.ledger.kinetic_j + world.ledger.rotational_j) / count;
        progress(time_s, per_disc_j);
        if time_s >= min_time_s && per_disc_j < threshold_j {
            let since = *quiet_since_s.get_or_insert(time_s);
            if time_s - since >= rule.quiet_time_s {
                return Ok(SettledBed { world, dt_s, time_s, kinetic_energy_per_disc_j: per_disc_j });
            }
        } else {
            quiet_since_s = None;
        }
        if world.step >= max_steps {
            return Err(PrepareError::NotSettled { max_time_s: rule.max_time_s, kinetic_energy_per_disc_j: per_disc_j, threshold_j });
        }
    }
}

/// Pours and settles the bed of `scene` with no sink, until it settles or `interrupt` is set.
pub fn prepare(
    scene: &Scene,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64, f64),
) -> Result<SettledBed, PrepareError<std::convert::Infallible>> {
    let preparation = Preparation::of(scene)?;
    let (mut stepper, world) = preparation.start();
    settle(&preparation.rule, &mut stepper, world, &mut (), interrupt, progress)
}
