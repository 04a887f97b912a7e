//! Physics validation against exact results: restitution and contact time of the damped
//! spring, momentum and energy conservation, Coulomb sliding and rolling, rest under gravity,
//! and the neighbour lists against brute force.

use glam::DVec2;
use plunge::physics::stepper::PARALLEL_MIN_DISCS;
use plunge::physics::{
    ContactLaw, ContactOptions, ContactState, ContactTally, CoulombLimit, DiscSpec, LeverArm, PairLaws, Particles, Stepper,
    StepperConfig, Wall, World,
};
use plunge::scene::PairDerived;

const RADIUS_M: f64 = 0.5e-3;
const THICKNESS_M: f64 = 1.0e-3;

/// The paper's bed–bed law (Table 1 in SI).
fn bed_law() -> ContactLaw {
    ContactLaw {
        normal_stiffness_n_per_m: 1241.946,
        normal_damping_n_s_per_m: 2.1067e-2,
        tangential_stiffness_n_per_m: 1241.946,
        friction_coefficient: 0.1,
    }
}

/// The paper's disc–wall law.
fn wall_law() -> ContactLaw {
    ContactLaw {
        normal_stiffness_n_per_m: 1477.386,
        normal_damping_n_s_per_m: 1.9908e-2,
        tangential_stiffness_n_per_m: 294.899,
        friction_coefficient: 0.1,
    }
}

fn disc(x: f64, y: f64, vx: f64, vy: f64) -> DiscSpec {
    DiscSpec {
        position_m: DVec2::new(x, y),
        velocity_m_per_s: DVec2::new(vx, vy),
        angle_rad: 0.0,
        omega_rad_per_s: 0.0,
        radius_m: RADIUS_M,
        mass_kg: 1000.0 * std::f64::consts::PI * RADIUS_M * RADIUS_M * THICKNESS_M,
    }
}

fn mass() -> f64 {
    disc(0.0, 0.0, 0.0, 0.0).mass_kg
}

struct Harness {
    stepper: Stepper,
    world: World,
}

impl Harness {
    fn new(discs: &[DiscSpec], laws: PairLaws, walls: Vec<Wall>, gravity: DVec2, dt_s: f64, options: ContactOptions) -> Self {
        let config = StepperConfig { dt_s, gravity_m_per_s2: gravity, skin_m: 0.1e-3, laws, options, walls, parallel_min_discs: PARALLEL_MIN_DISCS, sleep: None, kernel: Default::default() };
        let mut stepper = Stepper::new(config);
        let mut world = World::new(Particles::new(discs, None));
        stepper.prime(&mut world);
        Self { stepper, world }
    }

    fn step(&mut self) {
        self.stepper.step(&mut self.world, &mut ()).expect("step");
    }

    fn time_s(&self) -> f64 {
        self.world.step as f64 * self.stepper.config().dt_s
    }
}

fn laws(bed: ContactLaw, wall: ContactLaw) -> PairLaws {
    PairLaws { bed_bed: bed, projectile_bed: bed, wall }
}

/// Impact of one disc on the floor (no gravity): measured restitution and duration of the
/// force pulse.
fn wall_impact(law: ContactLaw, options: ContactOptions, steps_per_contact: f64) -> (f64, f64, PairDerived) {
    let derived = PairDerived::new(&law, (mass(), RADIUS_M), None, options.attractive_normal);
    let dt = derived.contact_time_s / steps_per_contact;
    let v0 = 1.0;
    let floor = vec![Wall::open_box(1.0)[0]];
    // Start exactly one step of flight above the wall, so contact starts at a known time.
    let mut h = Harness::new(&[disc(0.5, RADIUS_M + 0.1e-6, 0.0, -v0)], laws(law, law), floor, DVec2::ZERO, dt, options);
    let mut pushing_steps = 0u64;
    while h.world.particles.velocity_m_per_s[0].y <= 0.0 || h.world.particles.position_m[0].y < RADIUS_M {
        h.step();
        if h.world.particles.contact_force_n[0].y != 0.0 {
            pushing_steps += 1;
        }
        assert!(h.world.step < 100_000, "no rebound");
    }
    (h.world.particles.velocity_m_per_s[0].y / v0, pushing_steps as f64 * dt, derived)
}

#[test]
fn wall_impact_matches_damped_oscillator_without_attraction() {
    // The error is first order in dt with a coefficient that depends on where the contact's
    // start and end fall inside a step, so it is bounded at every N rather than fitted.
    for n in [50.0, 100.0, 200.0, 400.0, 800.0, 1600.0] {
        let (e, duration, d) = wall_impact(wall_law(), ContactOptions::default(), n);
        let dt = d.contact_time_s / n;
        // Duration: force steps are counted whole, so the error is at most two steps.
        assert!((duration - d.contact_duration_s).abs() <= 2.0 * dt, "N={n}: duration {duration} vs {}", d.contact_duration_s);
        // Restitution: the dashpot sees half-step velocities, a first-order error of about
        // β·dt relative; allow 2 β dt.
        let beta = wall_law().normal_damping_n_s_per_m / (2.0 * d.effective_mass_kg);
        assert!((e - d.restitution).abs() / d.restitution <= 2.0 * beta * dt, "N={n}: e {e} vs {}", d.restitution);
    }
}

#[test]
fn wall_impact_matches_damped_oscillator_with_attraction() {
    let options = ContactOptions { attractive_normal: true, ..ContactOptions::default() };
    for n in [50.0, 100.0, 200.0, 400.0, 800.0, 1600.0] {
        let (e, duration, d) = wall_impact(wall_law(), options, n);
        let expected = (-d.damping_ratio * std::f64::consts::PI / (1.0 - d.damping_ratio.powi(2)).sqrt()).exp();
        assert!((d.restitution - expected).abs() < 1e-12);
        let dt = d.contact_time_s / n;
        let beta = wall_law().normal_damping_n_s_per_m / (2.0 * d.effective_mass_kg);
        assert!((e - expected).abs() / expected <= 2.0 * beta * dt, "N={n}: e {e} vs {expected}");
        assert!((duration - d.contact_time_s).abs() <= 2.0 * dt, "N={n}: duration {duration}");
    }
}

#[test]
fn head_on_equal_discs_restitution_contact_time_and_momentum() {
    let law = bed_law();
    let d = PairDerived::new(&law, (mass(), RADIUS_M), Some((mass(), RADIUS_M)), false);
    let n = 400.0;
    let dt = d.contact_time_s / n;
    let v0 = 0.5;
    let discs = [disc(0.0, 0.0, v0, 0.0), disc(2.0 * RADIUS_M + 1e-7, 0.0, -v0, 0.0)];
    let mut h = Harness::new(&discs, laws(law, wall_law()), vec![], DVec2::ZERO, dt, ContactOptions::default());
    let momentum = |w: &World| (0..2).map(|i| w.particles.mass_kg[i] * w.particles.velocity_m_per_s[i]).sum::<DVec2>();
    let p0 = momentum(&h.world);
    let mut pushing = 0u64;
    let mut worst_drift = 0.0f64;
    while h.world.particles.velocity_m_per_s[0].x >= 0.0
        || (h.world.particles.position_m[1] - h.world.particles.position_m[0]).length() < 2.0 * RADIUS_M
    {
        h.step();
        if h.world.particles.contact_force_n[0].x != 0.0 {
            pushing += 1;
        }
        worst_drift = worst_drift.max((momentum(&h.world) - p0).length());
    }
    // Approach speed 2 v0, separation speed 2 v0·e.
    let e = (h.world.particles.velocity_m_per_s[1].x - h.world.particles.velocity_m_per_s[0].x) / (2.0 * v0);
    let beta = law.normal_damping_n_s_per_m / (2.0 * d.effective_mass_kg);
    assert!((e - d.restitution).abs() / d.restitution <= 2.0 * beta * dt, "e {e} vs {}", d.restitution);
    assert!((pushing as f64 * dt - d.contact_duration_s).abs() <= 2.0 * dt);
    // Forces are applied as exact opposites: momentum is kept to round-off.
    assert!(worst_drift <= 1e-14 * mass() * v0, "momentum drift {worst_drift}");
}

/// The walls of an 8 mm closed box.
fn closed_box() -> Vec<Wall> {
    let width = 8e-3;
    let mut walls = Wall::open_box(width).to_vec();
    walls.push(Wall { name: "top", point_m: DVec2::new(0.0, width), inward_normal: DVec2::NEG_Y });
    walls
}

/// A 5×5 lattice of discs in the closed box with fixed, varied velocities of magnitude
/// `speed_m_per_s` and spins up to `spin_rad_per_s` (no randomness needed).
fn lattice_gas(speed_m_per_s: f64, spin_rad_per_s: f64) -> Vec<DiscSpec> {
    (0..25)
        .map(|k| {
            let (i, j) = ((k % 5) as f64, (k / 5) as f64);
            let angle = 2.399963 * k as f64;
            let mut s = disc(1e-3 + 1.5e-3 * i, 1e-3 + 1.5e-3 * j, speed_m_per_s * angle.cos(), speed_m_per_s * angle.sin());
            s.omega_rad_per_s = spin_rad_per_s * (1.3 * k as f64).sin();
            s
        })
        .collect()
}

/// A frictionless, undamped gas of discs in a closed box: relative energy error over a run.
fn elastic_gas_energy_error(steps_per_contact: f64) -> f64 {
    let law = ContactLaw { normal_damping_n_s_per_m: 0.0, friction_coefficient: 0.0, tangential_stiffness_n_per_m: 0.0, ..bed_law() };
    let d = PairDerived::new(&law, (mass(), RADIUS_M), Some((mass(), RADIUS_M)), false);
    let dt = d.contact_time_s / steps_per_contact;
    let mut h = Harness::new(&lattice_gas(0.3, 0.0), laws(law, law), closed_box(), DVec2::ZERO, dt, ContactOptions::default());
    let e0 = h.world.ledger.total_j();
    let mut worst = 0.0f64;
    while h.time_s() < 0.02 {
        h.step();
        worst = worst.max((h.world.ledger.total_j() - e0).abs());
    }
    worst / e0
}

#[test]
fn undamped_collisions_conserve_energy_to_second_order() {
    let coarse = elastic_gas_energy_error(25.0);
    let fine = elastic_gas_energy_error(50.0);
    assert!(coarse < 0.02, "energy error {coarse} at N = 25");
    let ratio = coarse / fine;
    assert!((3.0..5.5).contains(&ratio), "halving dt divided the energy error by {ratio} ({coarse} → {fine})");
}

/// A disc resting on the floor under `gravity`, released with velocity `v0`; returns the
/// harness after `time_s`, plus the slip history as (time, slip velocity) per step.
fn floor_run(gravity: DVec2, v0: f64, dt: f64, time_s: f64) -> (Harness, Vec<(f64, f64)>) {
    let law = wall_law();
    let sag = mass() * gravity.y.abs() / law.normal_stiffness_n_per_m;
    let floor = vec![Wall::open_box(1.0)[0]];
    let mut h = Harness::new(&[disc(0.0, RADIUS_M - sag, v0, 0.0)], laws(law, law), floor, gravity, dt, ContactOptions::default());
    let mut slip = Vec::new();
    while h.time_s() < time_s {
        h.step();
        let p = &h.world.particles;
        slip.push((h.time_s(), p.velocity_m_per_s[0].x + p.omega_rad_per_s[0] * RADIUS_M));
    }
    (h, slip)
}

fn floor_dt() -> f64 {
    PairDerived::new(&wall_law(), (mass(), RADIUS_M), None, false).contact_time_s / 50.0
}

#[test]
fn sliding_disc_rolls_at_two_thirds_speed_after_the_slip_time() {
    let g = 9.81;
    let (mu, v0) = (wall_law().friction_coefficient, 0.5);
    let slip_time = v0 / (3.0 * mu * g);
    let (h, slip) = floor_run(DVec2::new(0.0, -g), v0, floor_dt(), 1.5 * slip_time);
    let p = &h.world.particles;
    let v = p.velocity_m_per_s[0].x;
    assert!((v - 2.0 / 3.0 * v0).abs() / v0 < 2e-3, "rolling speed {v}, expected {}", 2.0 / 3.0 * v0);
    // Rolling: the contact point is at rest (ω r = −v with ω counter-clockwise).
    assert!((v + p.omega_rad_per_s[0] * RADIUS_M).abs() < 1e-3 * v0);
    // The slip ends (slip speed below 1 % of v0 for good) at v0 / (3 μ g).
    let end = slip.iter().rev().find(|(_, s)| s.abs() >= 0.01 * v0).map(|(t, _)| *t).unwrap_or(0.0);
    assert!((end - slip_time).abs() / slip_time < 0.02, "slip ended at {end} s, expected {slip_time} s");
}

fn incline_acceleration(tan_theta: f64) -> (f64, f64) {
    let theta = tan_theta.atan();
    let g = DVec2::new(theta.sin(), -theta.cos()) * 9.81;
    let (h1, _) = floor_run(g, 0.0, floor_dt(), 0.05);
    let (h2, slip) = floor_run(g, 0.0, floor_dt(), 0.10);
    let v1 = h1.world.particles.velocity_m_per_s[0].x;
    let v2 = h2.world.particles.velocity_m_per_s[0].x;
    let late_slip = slip.last().map(|s| s.1.abs()).unwrap_or(0.0);
    ((v2 - v1) / (h2.time_s() - h1.time_s()), late_slip / v2)
}

#[test]
fn disc_on_incline_rolls_when_tan_theta_at_most_three_mu() {
    let mu = wall_law().friction_coefficient;
    let tan_theta = 2.0 * mu;
    let theta = tan_theta.atan();
    let (a, slip) = incline_acceleration(tan_theta);
    let rolling = 2.0 / 3.0 * 9.81 * theta.sin();
    assert!((a - rolling).abs() / rolling < 0.01, "a = {a}, rolling {rolling}");
    assert!(slip < 0.01, "slip/v = {slip}");
}

#[test]
fn disc_on_incline_slides_when_tan_theta_above_three_mu() {
    let mu = wall_law().friction_coefficient;
    let tan_theta = 4.0 * mu;
    let theta = tan_theta.atan();
    let (a, slip) = incline_acceleration(tan_theta);
    let sliding = 9.81 * (theta.sin() - mu * theta.cos());
    assert!((a - sliding).abs() / sliding < 0.01, "a = {a}, sliding {sliding}");
    assert!(slip > 0.1, "slip/v = {slip}: should slide");
}


/// A small box of 120 discs, quick to pour and settle.
const SMALL_SCENE: &str = r#"
seed = 7
[bed]
count = 120
[box]
width_m = 0.012
height_m = 0.02
[projectile]
diameter_m = 2.0e-3
impact_speed_m_per_s = 65.0
[time]
steps_per_contact = 50
"#;

fn small_scene() -> plunge::scene::Scene {
    plunge::scene::Scene::from_toml(SMALL_SCENE, "small").expect("scene")
}

#[test]
fn settled_bed_stays_at_rest_for_1e5_steps() {
    let scene = small_scene();
    // The settled world itself, springs included, continued at the impact step.
    let settled = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("settle");
    let bed = settled.state();
    let config = plunge::bed::settle::stepper_config(&scene, scene.time.dt_s);
    let mut stepper = Stepper::new(config);
    let mut world = settled.world;
    stepper.resume(&mut world);
    let threshold = scene.settle.kinetic_energy_per_disc_j;
    let mechanical0 = world.ledger.mechanical_j();
    let count = bed.discs.len() as f64;
    let mut worst_kinetic = 0.0f64;
    let mut worst_gain = f64::NEG_INFINITY;
    // Positions are not asserted here: a poured bed has rattlers, discs free in a cavity,
    // and with no rolling resistance in the model a rattler on a flat rolls on for ever
    // (seen: one at 0.16 mm/s on the floor). Creep of a load-bearing packing is tested on
    // a column below.
    for _ in 0..100_000 {
        stepper.step(&mut world, &mut ()).expect("step");
        worst_kinetic = worst_kinetic.max((world.ledger.kinetic_j + world.ledger.rotational_j) / count);
        worst_gain = worst_gain.max(world.ledger.mechanical_j() - mechanical0);
    }
    assert!(worst_kinetic < threshold, "kinetic energy per disc reached {worst_kinetic:e} J (threshold {threshold:e})");
    // No energy from nowhere: mechanical energy never rises above its start by more than one
    // disc's worth of the settling threshold.
    assert!(worst_gain < threshold, "mechanical energy rose by {worst_gain:e} J");
}

#[test]
fn settled_column_does_not_creep_in_1e5_steps() {
    // Ten discs stacked on the floor in a channel 2 % wider than a disc, with friction.
    let law = bed_law();
    let d = PairDerived::new(&law, (mass(), RADIUS_M), Some((mass(), RADIUS_M)), false);
    let dt = d.contact_time_s / 50.0;
    let width = 2.04 * RADIUS_M;
    let discs: Vec<DiscSpec> = (0..10).map(|k| disc(0.5 * width, RADIUS_M * (1.0 + 2.02 * k as f64), 0.0, 0.0)).collect();
    let mut h = Harness::new(&discs, laws(law, wall_law()), Wall::open_box(width).to_vec(), DVec2::new(0.0, -9.81), dt, ContactOptions::default());
    let mass_total = 10.0 * mass();
    // Settle: 0.05 s is many damping times of every contact.
    while h.time_s() < 0.05 {
        h.step();
    }
    let kinetic_settled = h.world.ledger.kinetic_j + h.world.ledger.rotational_j;
    assert!(kinetic_settled < 1e-15 * mass_total / mass(), "column still moving: {kinetic_settled:e} J");
    let settled = h.world.particles.position_m.clone();
    let mechanical0 = h.world.ledger.mechanical_j();
    let mut gain = f64::NEG_INFINITY;
    for _ in 0..100_000 {
        h.step();
        gain = gain.max(h.world.ledger.mechanical_j() - mechanical0);
    }
    let creep = (0..10).map(|i| (h.world.particles.position_m[i] - settled[i]).length()).fold(0.0, f64::max);
    // 1e-6 r is 1 % of the column's static sag at its base (10 m g / k_n,wall ≈ 1e-4 r).
    assert!(creep < 1e-6 * RADIUS_M, "a disc of the column moved {creep:e} m");
    assert!(gain <= 1e-12 * mechanical0.abs(), "mechanical energy rose by {gain:e} J");
}

/// Every touching pair, found by testing all pairs: (i, j) with j = u32::MAX − w for walls.
fn brute_force_contacts(p: &Particles, walls: &[Wall]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let reach = p.radius_m[i] + p.radius_m[j];
            if (p.position_m[j] - p.position_m[i]).length_squared() < reach * reach {
                out.push((i as u32, j as u32));
            }
        }
        for (w, wall) in walls.iter().enumerate() {
            if wall.distance_m(p.position_m[i]) < p.radius_m[i] {
                out.push((i as u32, u32::MAX - w as u32));
            }
        }
    }
    out.sort_unstable();
    out
}

/// The touching pairs among the stepper's candidates, in the same form.
fn listed_contacts(p: &Particles, c: &plunge::physics::ContactSet, walls: &[Wall]) -> Vec<(u32, u32)> {
    let touching = |i: usize, j: usize| {
        let reach = p.radius_m[i] + p.radius_m[j];
        (p.position_m[j] - p.position_m[i]).length_squared() < reach * reach
    };
    let mut out = Vec::new();
    for i in 0..c.bed.first.len() - 1 {
        for k in c.bed.first[i] as usize..c.bed.first[i + 1] as usize {
            let j = c.bed.second[k] as usize;
            if touching(i, j) {
                out.push((i as u32, j as u32));
            }
        }
    }
    if let Some(proj) = p.projectile() {
        for &j in &c.projectile.index {
            if touching(proj, j as usize) {
                out.push(((j as usize).min(proj) as u32, (j as usize).max(proj) as u32));
            }
        }
    }
    for (w, list) in c.walls.iter().enumerate() {
        for &j in &list.index {
            if walls[w].distance_m(p.position_m[j as usize]) < p.radius_m[j as usize] {
                out.push((j, u32::MAX - w as u32));
            }
        }
    }
    out.sort_unstable();
    out
}

#[test]
fn neighbour_lists_find_every_contact_of_a_fast_projectile() {
    let scene = small_scene();
    let bed = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("settle").state();
    let mut start = plunge::run::Impact::launch(&scene, &bed);
    let walls = scene.walls();
    let mut projectile_contacts = 0;
    for _ in 0..4000 {
        start.stepper.step(&mut start.world, &mut ()).expect("step");
        let p = &start.world.particles;
        let brute = brute_force_contacts(p, &walls);
        assert_eq!(listed_contacts(p, &start.world.contacts, &walls), brute, "step {}", start.world.step);
        projectile_contacts = projectile_contacts.max(start.world.tally.projectile_contact_count);
    }
    assert!(start.stepper.rebuilds() > 5, "the lists were rebuilt only {} times", start.stepper.rebuilds());
    assert!(projectile_contacts >= 3, "the projectile touched at most {projectile_contacts} grains");
}

/// A damped gas of spinning discs falling in a box under gravity, with friction coefficient
/// `mu` everywhere; returns the final world.
fn falling_gas(mu: f64) -> World {
    let law = ContactLaw { friction_coefficient: mu, ..bed_law() };
    let wall = ContactLaw { friction_coefficient: mu, ..wall_law() };
    let d = PairDerived::new(&law, (mass(), RADIUS_M), Some((mass(), RADIUS_M)), false);
    let discs: Vec<DiscSpec> = (0..40)
        .map(|k| {
            let (i, j) = ((k % 5) as f64, (k / 5) as f64);
            let angle = 2.399963 * k as f64;
            DiscSpec { omega_rad_per_s: 50.0 * angle.sin(), ..disc(1e-3 + 1.5e-3 * i, 1e-3 + 1.2e-3 * j, 0.2 * angle.cos(), 0.2 * angle.sin()) }
        })
        .collect();
    let walls = Wall::open_box(8e-3).to_vec();
    let mut h = Harness::new(&discs, laws(law, wall), walls, DVec2::new(0.0, -9.81), d.contact_time_s / 50.0, ContactOptions::default());
    // 80 ms: the discs have fallen (≈ 45 ms from the top row) and pile up on the floor.
    while h.time_s() < 0.08 {
        h.step();
    }
    h.world
}

#[test]
fn frictionless_scene_runs_the_kernel_without_friction_and_matches_the_general_one() {
    // μ = 0 compiles the kernel without tangential springs and torques; a vanishing μ takes
    // the general kernel, whose tangential forces (~1e-300 N) change no bit of the motion.
    let special = falling_gas(0.0);
    let general = falling_gas(1e-300);
    let p = &special.particles;
    assert_eq!(p.position_m, general.particles.position_m, "positions");
    assert_eq!(p.velocity_m_per_s, general.particles.velocity_m_per_s, "velocities");
    assert!(special.tally.contact_count > 20, "a settled, touching gas ({} contacts)", special.tally.contact_count);
    // Nothing exerts torque: every disc keeps its initial spin, and no spring was stored.
    for k in 0..p.len() {
        let angle = 2.399963 * k as f64;
        assert_eq!(p.omega_rad_per_s[k], 50.0 * angle.sin(), "disc {k} spin");
        assert_eq!(p.contact_torque_n_m[k], 0.0);
    }
    assert!(special.contacts.springs(None).is_empty(), "no tangential springs without friction");
    assert_eq!(special.ledger.dissipated_friction_j, 0.0);
    // Rest under gravity with friction for comparison: the general kernel does store springs.
    assert!(!falling_gas(0.1).contacts.springs(None).is_empty());
}

// ---------------------------------------------------------------------------------------
// Conventions of LAMMPS `pair granular`: the lever arm and the Coulomb cap of a pulling contact.
// ---------------------------------------------------------------------------------------

/// Two overlapping discs of different radii, sliding past each other: the torque of each
/// after one step, under the given lever arm, with the contact's δ and tangential force.
fn one_contact_torques(lever_arm: LeverArm) -> ([f64; 2], f64, f64) {
    let law = bed_law();
    let (r0, r1) = (RADIUS_M, 0.75 * RADIUS_M);
    let overlap = 0.2 * r1;
    let mut small = disc(r0 + r1 - overlap, 0.0, 0.0, 0.01);
    small.radius_m = r1;
    small.mass_kg *= 0.5625;
    let discs = [disc(0.0, 0.0, 0.0, -0.01), small];
    let options = ContactOptions { lever_arm, ..ContactOptions::default() };
    let mut h = Harness::new(&discs, laws(law, wall_law()), vec![], DVec2::ZERO, 1e-7, options);
    h.step();
    let p = &h.world.particles;
    let d = p.position_m[1] - p.position_m[0];
    let tangent = (d / d.length()).perp();
    let tangential_n = p.contact_force_n[1].dot(tangent);
    (
        [p.contact_torque_n_m[0], p.contact_torque_n_m[1]],
        r0 + r1 - d.length(),
        tangential_n,
    )
}

#[test]
fn contact_point_lever_arm_puts_each_torque_at_r_minus_half_the_overlap() {
    let (radius, delta, ft) = one_contact_torques(LeverArm::Radius);
    let (contact_point, delta_cp, ft_cp) = one_contact_torques(LeverArm::ContactPoint);
    // The lever arm changes no force in the first step (the state it starts from is the same).
    assert_eq!((delta, ft), (delta_cp, ft_cp));
    assert!(ft.abs() > 1e-6, "the contact has a tangential force ({ft} N)");
    let radii = [RADIUS_M, 0.75 * RADIUS_M];
    for k in 0..2 {
        let at_radius = -ft * radii[k];
        let at_contact_point = -ft * (radii[k] - 0.5 * delta);
        assert!((radius[k] - at_radius).abs() <= 1e-12 * at_radius.abs(), "disc {k}: {} vs −F_t r = {at_radius}", radius[k]);
        assert!(
            (contact_point[k] - at_contact_point).abs() <= 1e-12 * at_contact_point.abs(),
            "disc {k}: {} vs −F_t (r − δ/2) = {at_contact_point}",
            contact_point[k]
        );
    }
}

#[test]
fn a_pulling_contact_keeps_a_coulomb_cap_only_with_total_magnitude() {
    let law = bed_law();
    // Separating fast at a small overlap: the dashpot outweighs the spring, F_n < 0.
    let contact = ContactState {
        normal: DVec2::X,
        overlap_m: 1e-7,
        normal_velocity_m_per_s: 1.0,
        slip_velocity_m_per_s: 0.0,
        inv_smaller_radius_per_m: 1.0 / RADIUS_M,
    };
    let expected_normal = law.normal_stiffness_n_per_m * 1e-7 - law.normal_damping_n_s_per_m;
    assert!(expected_normal < 0.0);
    let force = |coulomb_limit| {
        let options = ContactOptions { attractive_normal: true, coulomb_limit, ..ContactOptions::default() };
        let mut spring_m = 1e-5; // far above any cap
        let f = law.force::<true>(options, &contact, &mut spring_m, 1e-7, &mut ContactTally::default());
        (f, spring_m)
    };
    let (total, spring_total) = force(CoulombLimit::Total);
    assert_eq!(total.normal_n, expected_normal);
    assert_eq!((total.tangential_n, spring_total), (0.0, 0.0), "\"total\": a pulling contact has no friction");
    let (magnitude, spring_magnitude) = force(CoulombLimit::TotalMagnitude);
    let cap = law.friction_coefficient * expected_normal.abs();
    assert_eq!(magnitude.tangential_n, -cap, "\"total_magnitude\": capped at μ|F_n|, opposing the spring");
    assert_eq!(spring_magnitude, cap / law.tangential_stiffness_n_per_m);
}

/// A frictional, undamped gas of spinning discs hit hard enough for large overlaps:
/// (worst |total − start| / start, |lever-arm work| / start, worst error without booking it).
/// Sliding makes the balance error first order in dt (6.8e-3 at N = 1000, 6.6e-4 at
/// N = 10,000), while the lever-arm work does not shrink with dt: N = 10,000 separates them.
fn spinning_gas_energy(lever_arm: LeverArm) -> (f64, f64, f64) {
    let law = ContactLaw { normal_damping_n_s_per_m: 0.0, friction_coefficient: 0.5, ..bed_law() };
    let d = PairDerived::new(&law, (mass(), RADIUS_M), Some((mass(), RADIUS_M)), false);
    let options = ContactOptions { lever_arm, ..ContactOptions::default() };
    let wall = ContactLaw { normal_damping_n_s_per_m: 0.0, ..wall_law() };
    let mut h = Harness::new(&lattice_gas(3.0, 4000.0), laws(law, wall), closed_box(), DVec2::ZERO, d.contact_time_s / 10000.0, options);
    let e0 = h.world.ledger.total_j();
    let (mut worst, mut worst_unbooked) = (0.0f64, 0.0f64);
    while h.time_s() < 5e-3 {
        h.step();
        let total = h.world.ledger.total_j();
        worst = worst.max((total - e0).abs());
        worst_unbooked = worst_unbooked.max((total + h.world.ledger.lever_arm_work_j - e0).abs());
    }
    (worst / e0, h.world.ledger.lever_arm_work_j.abs() / e0, worst_unbooked / e0)
}

#[test]
fn contact_point_lever_arm_work_is_booked_so_the_balance_still_measures_integration() {
    let (error_radius, work_radius, _) = spinning_gas_energy(LeverArm::Radius);
    assert_eq!(work_radius, 0.0, "no lever-arm work at the radius");
    let (error, work, unbooked) = spinning_gas_energy(LeverArm::ContactPoint);
    eprintln!("balance error: radius {error_radius:.3e}, contact point {error:.3e} (unbooked {unbooked:.3e}); lever-arm work {work:.3e} of the start energy");
    // Measured: errors 6.6e-4 (radius) and 6.0e-4 (contact point), 8.8e-3 unbooked, work 9.3e-3.
    assert!(work > 10.0 * error, "the lever-arm work ({work:e}) matters against the balance error ({error:e})");
    assert!(unbooked > 10.0 * error, "without booking it, the balance would be off ({unbooked:e} vs {error:e})");
    assert!(error < 1.5 * error_radius, "booked, the balance is as good as at the radius ({error:e} vs {error_radius:e})");
}
