//! The stepper: velocity-Verlet integration of discs under gravity and contact forces.
//!
//! One step (the same sequence as LAMMPS's `fix nve/sphere`):
//! 1. half kick `v += (F/m + g)·dt/2`, `ω += T/I·dt/2`, then drift `x += v·dt`, `θ += ω·dt`;
//! 2. rebuild the neighbour lists if some disc moved more than half the skin;
//! 3. contact forces at the new positions, with the half-step velocities in the dashpot and
//!    the slip (so damping is first-order accurate in dt, as in LAMMPS);
//! 4. second half kick (booking each force's work at the full-step velocities,
//!    [`super::energy`]), energy ledger, finite-state and blow-up checks, then the sink.
//!
//! On a rayon pool of more than one thread, forces and integration of large beds run in
//! parallel. Every sum is taken in chunks of a fixed size and the chunks in order, and the
//! bed–bed forces in the fixed block order of [`BedBlocks`], serial or parallel alike, so a run
//! is bit for bit the same on any number of threads.

use glam::DVec2;
use rayon::prelude::*;

use super::bed_blocks::BedBlocks;
use super::contact_forces::{self, ContactForceRecord};
use super::contacts::{ContactEvent, ContactSet};
use super::energy::{DiscWork, EnergyLedger};
use super::error::StepError;
use super::forces::{evaluate, ForceContext, PairLaws};
use super::kernel::Kernel;
use super::law::{ContactOptions, ContactTally};
use super::neighbours::NeighbourBuilder;
use super::particles::Particles;
use super::sleep::{Incidence, Sleep, SleepConfig, SleepInputs};
use super::sink::{StepSink, StepView};
use super::walls::Wall;

/// Everything the stepper needs to know about the physics, fixed for a run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepperConfig {
    /// Time step (s).
    pub dt_s: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity_m_per_s2: DVec2,
    /// Verlet-list skin (m).
    pub skin_m: f64,
    /// Contact laws per pair type.
    pub laws: PairLaws,
    /// Model conventions.
    pub options: ContactOptions,
    /// Walls, in the order of [`ContactSet::walls`].
    pub walls: Vec<Wall>,
    /// Fewest discs stepped in parallel (on a rayon pool of more than one thread); the result
    /// is the same either way, only the speed differs. [`PARALLEL_MIN_DISCS`] by default.
    pub parallel_min_discs: usize,
    /// Whether and when bed discs at rest fall asleep ([`super::sleep`]); `None`: never.
    pub sleep: Option<SleepConfig>,
    /// Indexing of the bed–bed loop (the same bits either way; [`super::kernel`]).
    pub kernel: Kernel,
}

impl StepperConfig {
    fn force_context(&self, dt_s: f64) -> ForceContext<'_> {
        ForceContext { walls: &self.walls, laws: &self.laws, options: self.options, dt_s, kernel: self.kernel }
    }
}

/// The evolving state of a simulation: particles, contacts, clock and ledger.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// The discs.
    pub particles: Particles,
    /// Candidate contacts and their springs.
    pub contacts: ContactSet,
    /// Steps completed.
    pub step: u64,
    /// Energy ledger at the current step.
    pub ledger: EnergyLedger,
    /// Contact monitors of the last force evaluation.
    pub tally: ContactTally,
    /// Sleep state (empty unless the stepper's configuration has sleeping).
    pub sleep: Sleep,
}

impl World {
    /// What a sink sees of this world after a step of `dt_s`, with the step's contact events.
    pub fn view<'a>(&'a self, dt_s: f64, contact_events: &'a [ContactEvent]) -> StepView<'a> {
        StepView {
            step: self.step,
            time_s: self.step as f64 * dt_s,
            dt_s,
            particles: &self.particles,
            contacts: &self.contacts,
            ledger: &self.ledger,
            tally: &self.tally,
            contact_events,
            contact_forces: &[],
            calm_steps: self.sleep.calm_steps(),
        }
    }

    /// A world at step 0 with no contact history; call [`Stepper::prime`] before stepping.
    pub fn new(particles: Particles) -> Self {
        Self {
            particles,
            contacts: ContactSet::default(),
            step: 0,
            ledger: EnergyLedger::default(),
            tally: ContactTally::default(),
            sleep: Sleep::default(),
        }
    }
}

/// Parameters plus scratch memory; holds no simulation state of its own beyond the
/// neighbour lists' reference positions.
#[derive(Clone, Debug)]
pub struct Stepper {
    config: StepperConfig,
    neighbours: NeighbourBuilder,
    events: Vec<ContactEvent>,
    /// The step's contact forces, when the sink asks for them.
    contact_forces: Vec<ContactForceRecord>,
    blow_up_scale_j: f64,
    energy_floor_j: f64,
    /// Block layout of the current bed pair list.
    blocks: BedBlocks,
    /// The bed pairs of each disc (indexed only with sleeping).
    incidence: Incidence,
}

/// Discs per chunk of the integration sums (kinetic, rotational and gravitational energy).
const DISCS_PER_CHUNK: usize = 1024;

/// Fewest discs for which parallel stepping pays: below, waking the pool's threads four times
/// a step costs more than it saves (benches/speedups.sh).
pub const PARALLEL_MIN_DISCS: usize = 20_000;

impl Stepper {
    /// A stepper for `config`.
    pub fn new(config: StepperConfig) -> Self {
        let neighbours = NeighbourBuilder::new(config.skin_m);
        Self {
            config,
            neighbours,
            events: Vec::new(),
            contact_forces: Vec::new(),
            blow_up_scale_j: 0.0,
            energy_floor_j: 0.0,
            blocks: BedBlocks::default(),
            incidence: Incidence::default(),
        }
    }

    /// Chooses the indexing of the bed–bed loop (the same bits either way).
    pub fn set_kernel(&mut self, kernel: Kernel) {
        self.config.kernel = kernel;
    }

    /// The code the bed–bed loop of `world`'s next step runs: the chosen kernel, but the
    /// checked one on a pair list that failed validation and the scalar unchecked one where
    /// AVX2 is missing or some disc sleeps.
    pub fn kernel_in_use(&self, world: &World) -> Kernel {
        self.blocks.kernel_in_use(self.config.kernel, self.sleeping(world))
    }

    /// The configuration.
    pub fn config(&self) -> &StepperConfig {
        &self.config
    }

    /// Neighbour-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.neighbours.rebuilds()
    }

    /// Builds the neighbour lists and evaluates the forces of the current state without
    /// advancing any spring, and fills the ledger (its dissipation counters are kept).
    pub fn prime(&mut self, world: &mut World) {
        self.rebuild(world);
        self.restore_sleep(world, &[]);
        world.tally = self.evaluate_forces::<false>(world, 0.0);
        self.hold_and_wake(world);
        self.events.clear();
        self.reset_guards(world);
        let p = &world.particles;
        let mut ledger = world.ledger;
        ledger.kinetic_j = 0.0;
        ledger.rotational_j = 0.0;
        ledger.gravitational_j = 0.0;
        let mut work = DiscWork::default();
        let sleeping = self.sleeping(world);
        for i in 0..p.len() {
            ledger.kinetic_j += 0.5 * p.mass_kg[i] * p.velocity_m_per_s[i].length_squared();
            ledger.rotational_j += 0.5 * p.inertia_kg_m2(i) * p.omega_rad_per_s[i].powi(2);
            ledger.gravitational_j -= p.mass_kg[i] * self.config.gravity_m_per_s2.dot(p.position_m[i]);
            if !(sleeping && p.asleep[i]) {
                let (f, t) = (p.contact_force_n[i], p.contact_torque_n_m[i]);
                work.add(f, t, p.velocity_m_per_s[i], p.omega_rad_per_s[i], p.mass_kg[i], p.inv_mass_per_kg[i], p.inv_inertia[i]);
            }
        }
        // The works of the priming forces are not booked (they are the next step's first half
        // kick): the half kick they will give is.
        ledger.half_kick_j = work.works(self.config.gravity_m_per_s2, self.config.dt_s).half_kick_j;
        ledger.elastic_j = world.tally.elastic_j;
        world.ledger = ledger;
        self.blow_up_scale_j = ledger.active_j();
    }

    /// Continues a restored world (a checkpoint with its forces, springs and ledger): builds
    /// the neighbour lists, keeping the springs, and evaluates nothing, so the next step is
    /// bit for bit the step the uninterrupted run took.
    pub fn resume(&mut self, world: &mut World) {
        self.rebuild(world);
        let calm_steps = world.sleep.calm_steps().to_vec();
        self.restore_sleep(world, &calm_steps);
        self.reset_guards(world);
        self.blow_up_scale_j = world.ledger.active_j();
    }

    fn rebuild(&mut self, world: &mut World) {
        let parallel = self.parallel(world.particles.len());
        self.neighbours.rebuild(&world.particles, &self.config.walls, &mut world.contacts, parallel);
        self.blocks.index(&world.contacts.bed);
        if self.config.sleep.is_some() {
            self.incidence.index(&world.contacts.bed);
        }
    }

    /// Evaluates the forces of `world` for a step of `dt_s` (zero: springs not advanced), in
    /// parallel on a pool of more than one thread; contact events go to `self.events`.
    fn evaluate_forces<const EVENTS: bool>(&mut self, world: &mut World, dt_s: f64) -> ContactTally {
        let ctx = self.config.force_context(dt_s);
        let parallel = self.parallel(world.particles.len());
        let sleeping = self.sleeping(world);
        evaluate::<EVENTS>(&mut world.particles, &mut world.contacts, &ctx, &mut self.events, &self.blocks, parallel, sleeping)
    }

    /// What sleeping reads besides the discs, if this stepper has sleeping.
    fn sleep_inputs<'a>(&'a self, contacts: &'a ContactSet) -> Option<SleepInputs<'a>> {
        self.config.sleep.as_ref().map(|config| SleepInputs {
            config,
            gravity_m_per_s2: self.config.gravity_m_per_s2,
            contacts,
            incidence: &self.incidence,
            laws: self.config.force_context(0.0),
        })
    }

    /// With sleeping: the sleep state of `world`'s flags and `calm_steps` (empty: none calm).
    fn restore_sleep(&self, world: &mut World, calm_steps: &[u32]) {
        if let Some(inputs) = self.sleep_inputs(&world.contacts) {
            world.sleep.restore(calm_steps, &world.particles, &inputs);
        }
    }

    /// With sleeping: adds the held loads to the evaluated forces and wakes discs.
    fn hold_and_wake(&self, world: &mut World) {
        let World { particles, contacts, sleep, tally, .. } = world;
        if let Some(inputs) = self.sleep_inputs(contacts) {
            sleep.hold_and_wake(&inputs, particles, tally);
        }
    }

    /// Whether some disc of `world` sleeps (and this stepper has sleeping: without, the flags
    /// of a world are ignored).
    fn sleeping(&self, world: &World) -> bool {
        self.config.sleep.is_some() && world.sleep.asleep_count() > 0
    }

    /// Whether to step `discs` discs in parallel: enough of them, on a pool of more than one thread.
    fn parallel(&self, discs: usize) -> bool {
        discs >= self.config.parallel_min_discs && rayon::current_num_threads() > 1
    }

    /// The fewest integration chunks one rayon job takes: 1 in parallel, all of them (one job,
    /// run on the calling thread, no other thread woken) otherwise.
    fn chunks_per_job(&self, discs: usize) -> usize {
        if self.parallel(discs) {
            1
        } else {
            usize::MAX
        }
    }

    fn reset_guards(&mut self, world: &World) {
        let p = &world.particles;
        let g = self.config.gravity_m_per_s2.length();
        self.energy_floor_j = (0..p.len()).map(|i| p.mass_kg[i] * g * p.radius_m[i]).sum::<f64>();
    }

    /// Advances `world` by one step and shows it to `sink`.
    pub fn step<S: StepSink>(&mut self, world: &mut World, sink: &mut S) -> Result<(), StepError<S::Error>> {
        let dt = self.config.dt_s;
        let total_before_j = world.ledger.total_j();
        let (gravitational_j, moved_far) = if self.sleeping(world) {
            self.kick_and_drift::<true>(&mut world.particles)
        } else {
            self.kick_and_drift::<false>(&mut world.particles)
        };
        if moved_far {
            self.check_moves(world)?;
            self.rebuild(world);
        }
        self.events.clear();
        self.contact_forces.clear();
        if sink.wants_contact_forces(world.step + 1) {
            let ctx = self.config.force_context(dt);
            contact_forces::collect(&world.particles, &world.contacts, &ctx, self.sleeping(world), &mut self.contact_forces);
        }
        world.tally = if sink.wants_contact_events() {
            self.evaluate_forces::<true>(world, dt)
        } else {
            self.evaluate_forces::<false>(world, dt)
        };
        self.hold_and_wake(world);
        let (mut kinetic_j, mut rotational_j, work) = if self.sleeping(world) {
            self.kick::<true>(&mut world.particles)
        } else {
            self.kick::<false>(&mut world.particles)
        };
        let World { particles, contacts, sleep, ledger, .. } = &mut *world;
        if let Some(inputs) = self.sleep_inputs(contacts) {
            let slept = sleep.fall_asleep(&inputs, particles);
            kinetic_j -= slept.kinetic_j;
            rotational_j -= slept.rotational_j;
            ledger.slept_j += slept.kinetic_j + slept.rotational_j;
        }
        world.step += 1;
        let ledger = &mut world.ledger;
        ledger.kinetic_j = kinetic_j;
        ledger.rotational_j = rotational_j;
        ledger.gravitational_j = gravitational_j;
        ledger.elastic_j = world.tally.elastic_j;
        ledger.dissipated_normal_j += world.tally.dissipated_normal_j;
        ledger.dissipated_friction_j += world.tally.dissipated_friction_j;
        ledger.lever_arm_work_j += world.tally.lever_arm_work_j;
        let works = work.works(self.config.gravity_m_per_s2, dt);
        ledger.contact_work_j += works.contact_j;
        ledger.gravity_work_j += works.gravity_j;
        ledger.half_kick_j = works.half_kick_j;
        self.check(world, total_before_j)?;
        let view = StepView { contact_forces: &self.contact_forces, ..world.view(dt, &self.events) };
        sink.end_step(&view).map_err(StepError::Sink)
    }

    /// First half kick and drift of the discs (with `SLEEPING`, of the awake ones); returns
    /// the gravitational energy at the new positions and whether a disc left its half-skin.
    fn kick_and_drift<const SLEEPING: bool>(&self, p: &mut Particles) -> (f64, bool) {
        let half_dt = 0.5 * self.config.dt_s;
        let dt = self.config.dt_s;
        let g = self.config.gravity_m_per_s2;
        let reference = self.neighbours.reference_m();
        let trigger_m2 = self.neighbours.trigger_m2();
        // A loop invariant: without torques the angular kick is skipped (it would add zeros).
        let rotation = self.config.laws.exert_torque();
        let Particles { position_m, velocity_m_per_s, omega_rad_per_s, angle_rad, contact_force_n, contact_torque_n_m, inv_mass_per_kg, inv_inertia, mass_kg, asleep, .. } = p;
        let chunk = |c: usize, (x, (v, (w, a))): (&mut [DVec2], (&mut [DVec2], (&mut [f64], &mut [f64])))| {
            // The loop invariants as the chunk's own copies: read through the closure's
            // captures, they were reloaded every disc (the stores might alias them).
            let (half_dt, dt, g, trigger_m2, rotation) = (half_dt, dt, g, trigger_m2, rotation);
            let mut gravitational_j = 0.0;
            let mut moved_far = false;
            // Every slice cut to the chunk's length, so that the loop needs no bounds checks.
            let (n, start) = (x.len(), c * DISCS_PER_CHUNK);
            let (v, w, a) = (&mut v[..n], &mut w[..n], &mut a[..n]);
            let (f, t) = (&contact_force_n[start..][..n], &contact_torque_n_m[start..][..n]);
            let (inv_m, inv_i, m, x0) = (&inv_mass_per_kg[start..][..n], &inv_inertia[start..][..n], &mass_kg[start..][..n], &reference[start..][..n]);
            let asleep = &asleep[start..][..n];
            for k in 0..n {
                if SLEEPING && asleep[k] {
                    gravitational_j -= m[k] * g.dot(x[k]);
                    continue;
                }
                v[k] += (f[k] * inv_m[k] + g) * half_dt;
                x[k] += v[k] * dt;
                if rotation {
                    w[k] += t[k] * inv_i[k] * half_dt;
                }
                a[k] += w[k] * dt;
                gravitational_j -= m[k] * g.dot(x[k]);
                moved_far |= (x[k] - x0[k]).length_squared() > trigger_m2;
            }
            (gravitational_j, moved_far)
        };
        let min_len = self.chunks_per_job(position_m.len());
        let partials: Vec<(f64, bool)> = position_m
            .par_chunks_mut(DISCS_PER_CHUNK)
            .zip(velocity_m_per_s.par_chunks_mut(DISCS_PER_CHUNK).zip(
                omega_rad_per_s.par_chunks_mut(DISCS_PER_CHUNK).zip(angle_rad.par_chunks_mut(DISCS_PER_CHUNK)),
            ))
            .enumerate()
            .with_min_len(min_len)
            .map(|(c, slices)| chunk(c, slices))
            .collect();
        partials.iter().fold((0.0, false), |(e, far), (pe, pf)| (e + pe, far | pf))
    }

    /// Second half kick (with `SLEEPING`, of the awake discs); returns the kinetic and
    /// rotational energies and the forces' works over their impulses.
    fn kick<const SLEEPING: bool>(&self, p: &mut Particles) -> (f64, f64, DiscWork) {
        let half_dt = 0.5 * self.config.dt_s;
        let g = self.config.gravity_m_per_s2;
        let rotation = self.config.laws.exert_torque();
        let Particles { velocity_m_per_s, omega_rad_per_s, contact_force_n, contact_torque_n_m, inv_mass_per_kg, inv_inertia, mass_kg, asleep, .. } = p;
        let chunk = |c: usize, (v, w): (&mut [DVec2], &mut [f64])| {
            // Copies of the loop invariants, as in `kick_and_drift`.
            let (half_dt, g, rotation) = (half_dt, g, rotation);
            let mut kinetic2 = 0.0;
            let mut rotational2 = 0.0;
            let mut work = DiscWork::default();
            let (n, start) = (v.len(), c * DISCS_PER_CHUNK);
            let w = &mut w[..n];
            let (f, t) = (&contact_force_n[start..][..n], &contact_torque_n_m[start..][..n]);
            let (inv_m, inv_i, m) = (&inv_mass_per_kg[start..][..n], &inv_inertia[start..][..n], &mass_kg[start..][..n]);
            let asleep = &asleep[start..][..n];
            for k in 0..n {
                if SLEEPING && asleep[k] {
                    // At rest: nothing to add to either energy.
                    continue;
                }
                v[k] += (f[k] * inv_m[k] + g) * half_dt;
                if rotation {
                    w[k] += t[k] * inv_i[k] * half_dt;
                }
                kinetic2 += m[k] * v[k].length_squared();
                rotational2 += w[k] * w[k] / inv_i[k];
                work.add(f[k], t[k], v[k], w[k], m[k], inv_m[k], inv_i[k]);
            }
            (kinetic2, rotational2, work)
        };
        let min_len = self.chunks_per_job(velocity_m_per_s.len());
        let partials: Vec<(f64, f64, DiscWork)> = velocity_m_per_s
            .par_chunks_mut(DISCS_PER_CHUNK)
            .zip(omega_rad_per_s.par_chunks_mut(DISCS_PER_CHUNK))
            .enumerate()
            .with_min_len(min_len)
            .map(|(c, slices)| chunk(c, slices))
            .collect();
        let (kinetic2, rotational2, work) =
            partials.iter().fold((0.0, 0.0, DiscWork::default()), |(k, r, w), (pk, pr, pw)| (k + pk, r + pr, w.plus(*pw)));
        (0.5 * kinetic2, 0.5 * rotational2, work)
    }

    /// Stops the run on a disc that moved more than its radius in this step (the velocity of
    /// the drift is the half-kicked one) or is wholly beyond a wall. Checked when the neighbour
    /// lists are rebuilt: a disc moving that far in one step has moved more than half the skin.
    fn check_moves<E: std::error::Error>(&self, world: &World) -> Result<(), StepError<E>> {
        let p = &world.particles;
        let dt = self.config.dt_s;
        let step = world.step + 1;
        let time_s = step as f64 * dt;
        for i in 0..p.len() {
            let (x, r) = (p.position_m[i], p.radius_m[i]);
            let speed_m_per_s = p.velocity_m_per_s[i].length();
            if speed_m_per_s * dt > r {
                return Err(StepError::TooFast { step, time_s, particle: i, displacement_m: speed_m_per_s * dt, radius_m: r, speed_m_per_s });
            }
            if let Some(wall) = self.config.walls.iter().find(|w| w.distance_m(x) < -r) {
                return Err(StepError::LeftTheBox { step, time_s, particle: i, wall: wall.name, position_m: x.to_array() });
            }
        }
        Ok(())
    }

    /// Stops the run on a non-finite state or a spurious energy gain.
    fn check<E: std::error::Error>(&mut self, world: &World, total_before_j: f64) -> Result<(), StepError<E>> {
        let ledger = &world.ledger;
        let time_s = world.step as f64 * self.config.dt_s;
        let p = &world.particles;
        if !(ledger.kinetic_j.is_finite() && ledger.gravitational_j.is_finite() && ledger.rotational_j.is_finite()) {
            let particle = (0..p.len())
                .find(|&i| !(p.position_m[i].is_finite() && p.velocity_m_per_s[i].is_finite() && p.omega_rad_per_s[i].is_finite()))
                .unwrap_or(0);
            return Err(StepError::NonFinite {
                step: world.step,
                time_s,
                particle,
                position_m: p.position_m[particle].to_array(),
                velocity_m_per_s: p.velocity_m_per_s[particle].to_array(),
            });
        }
        let gain_j = ledger.total_j() - total_before_j;
        let scale_j = self.blow_up_scale_j.max(self.energy_floor_j);
        self.blow_up_scale_j = self.blow_up_scale_j.max(ledger.active_j());
        if gain_j > 0.5 * scale_j {
            let (particle, speed) = (0..p.len())
                .map(|i| (i, p.velocity_m_per_s[i].length()))
                .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            return Err(StepError::BlowUp { step: world.step, time_s, gain_j, particle, speed_m_per_s: speed });
        }
        Ok(())
    }
}
