//! One impact: place the projectile a small gap above the bed under the impact point, launch
//! it, and step until a stop rule fires.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use glam::DVec2;

use crate::bed::settle::stepper_config;
use crate::bed::BedState;
use crate::physics::{ContactSet, DiscSpec, Particles, StepError, StepSink, Stepper, StepperConfig, World};
use crate::scene::Scene;

use plunge_format::descent::{DescentParams, FirstDescent, ProjectileProbe, StopReason};
use super::monitors::{ImpactMonitors, SinceLaunch};
use super::summary::RunSummary;
use super::surface::{highest_top_under_m, surface_height_m};

/// An impact that failed; the state it names is the state after the failed step.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct ImpactError<E: std::error::Error + 'static>(#[from] pub StepError<E>);

/// An impact in progress: stepper, world, stop rule and running monitors.
#[derive(Clone, Debug)]
pub struct Impact {
    /// Stepper with the scene's impact step.
    pub stepper: Stepper,
    /// The current state.
    pub world: World,
    /// Surface height y_s (m).
    pub surface_m: f64,
    /// Index of the projectile.
    pub projectile: usize,
    scene: Scene,
    rule: FirstDescent,
    since_launch: SinceLaunch,
}

/// A step sink of an impact, told after each step's observation where the impact's monitors
/// stand (a recorder puts them into that step's checkpoint).
pub trait ImpactSink: StepSink {
    /// Called once per step after the stop rules observed step `step`; `monitors` gives their
    /// state (built only when called).
    fn observed(&mut self, _step: u64, _monitors: impl FnOnce() -> ImpactMonitors) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl ImpactSink for () {}

/// Where a running impact is, reported now and then by [`Impact::run_with_progress`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactProgress {
    /// Steps taken since the launch (or the checkpoint resumed from).
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// The scene's time cap (s).
    pub time_cap_s: f64,
    /// The projectile's depth below the surface (m; negative above it).
    pub depth_m: f64,
    /// The projectile's vertical velocity (m/s, negative downward).
    pub vy_m_per_s: f64,
    /// Steps per wall-clock second since the previous report.
    pub steps_per_s: f64,
}

/// How often [`Impact::run_with_progress`] looks at the clock (steps): rarely enough to cost
/// nothing measurable, often enough for a report within a second of its time.
const PROGRESS_CHECK_STEPS: u64 = 256;

/// The stepper configuration of `scene`'s impact runs: its step, and its sleeping rule.
pub fn impact_stepper_config(scene: &Scene) -> StepperConfig {
    StepperConfig { sleep: scene.sleep_config(), ..stepper_config(scene, scene.time.dt_s) }
}

impl Impact {
    /// Places the projectile over `bed` and launches it as the scene says; the bed's
    /// springs are kept. The world numbers the bed's discs row by row of their positions
    /// ([`BedState::numbered_by_rows`]), which is the numbering its recording reports; the
    /// projectile comes after them.
    pub fn launch(scene: &Scene, bed: &BedState) -> Self {
        let bed = &bed.numbered_by_rows();
        let p = &scene.projectile;
        let surface_m = surface_height_m(&bed.discs, p.impact_x_m, p.radius_m, 2.0 * scene.bed.radius_m);
        let lowest_m = highest_top_under_m(&bed.discs, p.impact_x_m, p.radius_m) + p.start_gap_m;
        let direction = DVec2::new(p.impact_angle_rad.sin(), -p.impact_angle_rad.cos());
        let projectile = DiscSpec {
            position_m: DVec2::new(p.impact_x_m, lowest_m + p.radius_m),
            velocity_m_per_s: direction * p.impact_speed_m_per_s,
            angle_rad: 0.0,
            omega_rad_per_s: 0.0,
            radius_m: p.radius_m,
            mass_kg: p.mass_kg,
        };
        let config = impact_stepper_config(scene);
        let wall_count = config.walls.len();
        let mut stepper = Stepper::new(config);
        let mut world = World::new(Particles::new(&bed.discs, Some(projectile)));
        world.contacts = ContactSet::from_springs(&bed.springs, bed.discs.len(), Some(bed.discs.len()), wall_count);
        stepper.prime(&mut world);
        Self {
            rule: FirstDescent::new(descent_params(scene)),
            since_launch: SinceLaunch {
                launch_total_energy_j: world.ledger.total_j(),
                max_overlap_ratio: world.tally.max_overlap_ratio,
                peak_deceleration_m_per_s2: 0.0,
                asleep_disc_steps: 0,
            },
            scene: scene.clone(),
            stepper,
            world,
            surface_m,
            projectile: bed.discs.len(),
        }
    }

    /// Continues an impact from a restored `world` (a checkpoint) of `scene`, measuring depth
    /// from `surface_m`, with the `monitors` the checkpoint carries: it stops and reports as
    /// the uninterrupted run would have.
    pub fn resume(scene: &Scene, mut world: World, surface_m: f64, monitors: &ImpactMonitors) -> Option<Self> {
        let projectile = world.particles.projectile()?;
        let mut stepper = Stepper::new(impact_stepper_config(scene));
        stepper.resume(&mut world);
        Some(Self {
            rule: FirstDescent::restored(descent_params(scene), monitors.descent),
            since_launch: monitors.since_launch,
            scene: scene.clone(),
            stepper,
            world,
            surface_m,
            projectile,
        })
    }

    /// What the impact has observed so far (what a checkpoint carries).
    pub fn monitors(&self) -> ImpactMonitors {
        ImpactMonitors { descent: self.rule.state(), since_launch: self.since_launch }
    }

    /// Steps until a stop rule fires or `interrupt` is set, showing every step to `sink`.
    pub fn run<S: ImpactSink>(&mut self, sink: &mut S, interrupt: &AtomicBool) -> Result<RunSummary, ImpactError<S::Error>> {
        self.run_with_progress(sink, interrupt, None)
    }

    /// [`Impact::run`], calling `progress.1` with where the impact is whenever `progress.0`
    /// of wall-clock time has passed since the last call (or the start).
    pub fn run_with_progress<S: ImpactSink>(
        &mut self,
        sink: &mut S,
        interrupt: &AtomicBool,
        mut progress: Option<(Duration, &mut dyn FnMut(&ImpactProgress))>,
    ) -> Result<RunSummary, ImpactError<S::Error>> {
        let clock = Instant::now();
        let first_step = self.world.step;
        let mut last_report = (clock, first_step);
        let reason = loop {
            if interrupt.load(Ordering::Relaxed) {
                break StopReason::Interrupted;
            }
            self.stepper.step(&mut self.world, sink)?;
            let stop = self.observe();
            sink.observed(self.world.step, || self.monitors()).map_err(StepError::Sink)?;
            if let Some(reason) = stop {
                break reason;
            }
            if let Some((every, report)) = progress.as_mut().filter(|_| self.world.step % PROGRESS_CHECK_STEPS == 0) {
                let now = Instant::now();
                let elapsed = now - last_report.0;
                if elapsed >= *every {
                    report(&self.progress(self.world.step - last_report.1, elapsed));
                    last_report = (now, self.world.step);
                }
            }
        };
        let wall_time_s = clock.elapsed().as_secs_f64();
        Ok(self.summary(reason, self.world.step - first_step, wall_time_s))
    }

    fn progress(&self, steps_since: u64, elapsed: Duration) -> ImpactProgress {
        let i = self.projectile;
        let p = &self.world.particles;
        ImpactProgress {
            step: self.world.step,
            time_s: self.world.step as f64 * self.scene.time.dt_s,
            time_cap_s: self.scene.stop.time_cap_s,
            depth_m: self.surface_m - (p.position_m[i].y - p.radius_m[i]),
            vy_m_per_s: p.velocity_m_per_s[i].y,
            steps_per_s: steps_since as f64 / elapsed.as_secs_f64(),
        }
    }

    fn observe(&mut self) -> Option<StopReason> {
        let i = self.projectile;
        let p = &self.world.particles;
        let (y, r) = (p.position_m[i].y, p.radius_m[i]);
        let mass = p.mass_kg[i];
        let dt = self.scene.time.dt_s;
        let seen = &mut self.since_launch;
        seen.peak_deceleration_m_per_s2 = seen.peak_deceleration_m_per_s2.max(p.contact_force_n[i].y / mass + self.scene.gravity_m_per_s2.y);
        seen.max_overlap_ratio = seen.max_overlap_ratio.max(self.world.tally.max_overlap_ratio);
        seen.asleep_disc_steps += self.world.sleep.asleep_count() as u64;
        self.rule.observe(ProjectileProbe {
            time_s: self.world.step as f64 * dt,
            depth_m: self.surface_m - (y - r),
            vx_m_per_s: p.velocity_m_per_s[i].x,
            vy_m_per_s: p.velocity_m_per_s[i].y,
            lowest_point_m: y - r,
            touching: self.world.tally.projectile_contact_count > 0,
        })
    }

    fn summary(&self, reason: StopReason, steps: u64, wall_time_s: f64) -> RunSummary {
        let scene = &self.scene;
        let i = self.projectile;
        let p = &self.world.particles;
        let speed = scene.projectile.impact_speed_m_per_s;
        let launch_energy_j = 0.5 * scene.projectile.mass_kg * speed * speed;
        let ledger = self.world.ledger;
        RunSummary {
            impact_speed_m_per_s: speed,
            projectile_diameter_m: 2.0 * scene.projectile.radius_m,
            seed: scene.seed,
            surface_height_m: self.surface_m,
            max_depth_m: self.rule.max_depth.0,
            max_depth_over_grain_diameter: self.rule.max_depth.0 / (2.0 * scene.bed.radius_m),
            time_of_max_depth_s: self.rule.max_depth.1,
            first_descent_max_depth_m: self.rule.first_descent_max_depth.0,
            time_of_first_descent_max_depth_s: self.rule.first_descent_max_depth.1,
            exit_speed_m_per_s: self.rule.exit_speed_m_per_s,
            first_contact_s: self.rule.first_contact_s,
            final_depth_m: self.surface_m - (p.position_m[i].y - p.radius_m[i]),
            stop_reason: reason,
            peak_deceleration_m_per_s2: self.since_launch.peak_deceleration_m_per_s2,
            max_overlap_ratio: self.since_launch.max_overlap_ratio,
            overlap_beyond_validity: self.since_launch.max_overlap_ratio > scene.stop.overlap_warning_ratio,
            energy_balance_error: if launch_energy_j > 0.0 {
                (ledger.total_j() - self.since_launch.launch_total_energy_j).abs() / launch_energy_j
            } else {
                0.0
            },
            dissipated_normal_j: ledger.dissipated_normal_j,
            dissipated_friction_j: ledger.dissipated_friction_j,
            lever_arm_work_j: ledger.lever_arm_work_j,
            // Since launch (step 0), as the monitors are, also for a resumed run.
            mean_asleep_fraction: self.since_launch.asleep_disc_steps as f64 / (self.world.step.max(1) * p.bed_len().max(1) as u64) as f64,
            dt_s: scene.time.dt_s,
            steps_per_contact: scene.time.steps_per_contact,
            steps: self.world.step,
            neighbour_rebuilds: self.stepper.rebuilds(),
            wall_time_s,
            steps_per_s: steps as f64 / wall_time_s.max(1e-12),
        }
    }
}

/// The stop rules of `scene` (shared with the offline analysis).
fn descent_params(scene: &Scene) -> DescentParams {
    DescentParams {
        impact_speed_m_per_s: scene.projectile.impact_speed_m_per_s,
        arrest_velocity_fraction: scene.stop.arrest_velocity_fraction,
        arrest_window_s: scene.stop.arrest_window_s,
        time_cap_s: scene.stop.time_cap_s,
        rule: scene.stop.rule,
        rest_speed_m_per_s: scene.stop.rest_speed_m_per_s,
        rest_window_s: scene.stop.rest_window_s,
        gravity_m_per_s2: scene.gravity_m_per_s2.length(),
        grain_diameter_m: 2.0 * scene.bed.radius_m,
    }
}
