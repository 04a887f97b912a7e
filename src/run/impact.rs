//! One impact: place the projectile a small gap above the bed under the impact point, launch
//! it, and step until a stop rule fires.

use std::time::Instant;

use glam::DVec2;

use crate::bed::settle::bed_stepper_config;
use crate::physics::{DiscSpec, Particles, StepError, StepSink, StepView, Stepper, World};
use crate::scene::Scene;

use super::stop::{ProjectileProbe, StopReason, StopRule};
use super::summary::RunSummary;
use super::surface::{highest_top_under_m, surface_height_m};
use super::trace::ProjectileSample;

/// An impact that failed; the state it names is the state after the failed step.
#[derive(Debug, thiserror::Error)]
#[error("impact run: {0}")]
pub struct ImpactError<E: std::error::Error + 'static>(#[from] pub StepError<E>);

/// A finished impact: its summary and the projectile's trajectory.
#[derive(Clone, Debug)]
pub struct ImpactOutcome {
    /// The summary.
    pub summary: RunSummary,
    /// Projectile samples, every `sample_every_steps` steps and at the last step.
    pub samples: Vec<ProjectileSample>,
}

/// The world and stepper of an impact at launch, with the surface it is measured from.
#[derive(Clone, Debug)]
pub struct ImpactStart {
    /// Stepper with the scene's impact step.
    pub stepper: Stepper,
    /// State at launch, primed.
    pub world: World,
    /// Surface height y_s (m).
    pub surface_m: f64,
    /// Index of the projectile.
    pub projectile: usize,
}

/// Places the projectile over `bed` and launches it as the scene says.
pub fn launch(scene: &Scene, bed: &[DiscSpec]) -> ImpactStart {
    let p = &scene.projectile;
    let surface_m = surface_height_m(bed, p.impact_x_m, p.radius_m, 2.0 * scene.bed.radius_m);
    let lowest_m = highest_top_under_m(bed, p.impact_x_m, p.radius_m) + p.start_gap_m;
    let direction = DVec2::new(p.impact_angle_rad.sin(), -p.impact_angle_rad.cos());
    let projectile = DiscSpec {
        position_m: DVec2::new(p.impact_x_m, lowest_m + p.radius_m),
        velocity_m_per_s: direction * p.impact_speed_m_per_s,
        angle_rad: 0.0,
        omega_rad_per_s: 0.0,
        radius_m: p.radius_m,
        mass_kg: p.mass_kg,
    };
    let mut stepper = Stepper::new(bed_stepper_config(scene, scene.time.dt_s));
    let mut world = World::new(Particles::new(bed, Some(projectile)));
    stepper.prime(&mut world);
    ImpactStart { stepper, world, surface_m, projectile: bed.len() }
}

/// Runs the impact of `scene` on `bed`, showing every step to `sink`.
pub fn run_impact<S: StepSink>(
    scene: &Scene,
    bed: &[DiscSpec],
    sink: &mut S,
    sample_every_steps: u64,
) -> Result<ImpactOutcome, ImpactError<S::Error>> {
    let ImpactStart { mut stepper, mut world, surface_m, projectile } = launch(scene, bed);
    let speed = scene.projectile.impact_speed_m_per_s;
    let mass = scene.projectile.mass_kg;
    let g = scene.gravity_m_per_s2;
    let launch_energy_j = 0.5 * mass * speed * speed;
    let total_start_j = world.ledger.total_j();
    let mut rule = StopRule::new(scene.stop.clone(), speed);
    let mut samples = Vec::new();
    let mut peak_deceleration = 0.0f64;
    let mut max_overlap_ratio = world.tally.max_overlap_ratio;
    let sample = |w: &World| {
        let view = StepView {
            step: w.step,
            time_s: w.step as f64 * scene.time.dt_s,
            dt_s: scene.time.dt_s,
            particles: &w.particles,
            contacts: &w.contacts,
            ledger: &w.ledger,
            tally: &w.tally,
            contact_events: &[],
        };
        ProjectileSample::from_view(&view, projectile, surface_m)
    };
    samples.push(sample(&world));
    let clock = Instant::now();
    let reason = loop {
        stepper.step(&mut world, sink)?;
        let p = &world.particles;
        let time_s = world.step as f64 * scene.time.dt_s;
        let y = p.position_m[projectile].y;
        let r = p.radius_m[projectile];
        peak_deceleration = peak_deceleration.max(p.contact_force_n[projectile].y / mass + g.y);
        max_overlap_ratio = max_overlap_ratio.max(world.tally.max_overlap_ratio);
        let probe = ProjectileProbe {
            time_s,
            depth_m: surface_m - (y - r),
            vy_m_per_s: p.velocity_m_per_s[projectile].y,
            lowest_point_m: y - r,
            touching: world.tally.projectile_contact_count > 0,
        };
        let stop = rule.observe(probe);
        if world.step % sample_every_steps.max(1) == 0 || stop.is_some() {
            samples.push(sample(&world));
        }
        if let Some(reason) = stop {
            break reason;
        }
    };
    let wall_time_s = clock.elapsed().as_secs_f64();
    let last = samples.last().map(|s| s.depth_m).unwrap_or(0.0);
    let ledger = world.ledger;
    let summary = RunSummary {
        impact_speed_m_per_s: speed,
        projectile_diameter_m: 2.0 * scene.projectile.radius_m,
        seed: scene.seed,
        surface_height_m: surface_m,
        max_depth_m: rule.max_depth.0,
        max_depth_over_grain_diameter: rule.max_depth.0 / (2.0 * scene.bed.radius_m),
        time_of_max_depth_s: rule.max_depth.1,
        first_contact_s: rule.first_contact_s,
        final_depth_m: last,
        stop_reason: reason,
        peak_deceleration_m_per_s2: peak_deceleration,
        max_overlap_ratio,
        overlap_beyond_validity: max_overlap_ratio > scene.stop.overlap_warning_ratio,
        energy_balance_error: if launch_energy_j > 0.0 {
            (ledger.total_j() - total_start_j).abs() / launch_energy_j
        } else {
            0.0
        },
        dissipated_normal_j: ledger.dissipated_normal_j,
        dissipated_friction_j: ledger.dissipated_friction_j,
        dt_s: scene.time.dt_s,
        steps_per_contact: scene.time.steps_per_contact,
        steps: world.step,
        neighbour_rebuilds: stepper.rebuilds(),
        wall_time_s,
        steps_per_s: world.step as f64 / wall_time_s.max(1e-12),
    };
    Ok(ImpactOutcome { summary, samples })
}

impl StopReason {
    /// Short human label.
    pub fn label(&self) -> &'static str {
        match self {
            StopReason::Arrested => "arrested",
            StopReason::NotArrested => "not arrested (time cap)",
            StopReason::BottomedOut => "bottomed out",
        }
    }
}
