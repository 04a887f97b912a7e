//! The unchecked and the AVX2 bed–bed kernels (physics::kernel) give the checked reference's
//! bits: a 65 m/s impact with the paper's contacts, a frictionless one and one with LAMMPS's
//! conventions (contact-point lever arm, pulling contacts with a Coulomb cap), stepped through
//! each path, end with every disc's position, velocity, angle, ω, force and torque, every
//! spring, the ledger and the overlap monitor equal bit for bit; so does a bed of two disc
//! sizes, and a polydisperse bed as `bed.diameter_spread` prepares it. tests/run.sh runs it with debug assertions on (the `ci`
//! profile), where every unchecked access asserts its bound. (On a CPU without AVX2 the SIMD case runs the scalar
//! unchecked path, and says so through `kernel_in_use`.)

use std::sync::OnceLock;

use plunge::bed::BedState;
use plunge::physics::contacts::{ContactEvent, ContactEventKind};
use plunge::physics::kernel::Kernel;
use plunge::physics::sink::{StepSink, StepView};
use plunge::physics::World;
use plunge::run::Impact;
use plunge::scene::Scene;

/// 600 discs (three blocks of the bed loop's 256 rows), settled fast; a 65 m/s impact.
const SCENE: &str = r#"
[bed]
count = 600
[box]
width_m = 0.03
[projectile]
impact_speed_m_per_s = 65.0
[time]
steps_per_contact = 50
[settle]
steps_per_contact = 10
"#;

/// The same scene without friction anywhere (the kernel compiled without tangential springs).
const FRICTIONLESS: &str = r#"
[contact.bed_bed]
friction_coefficient = 0.0
[contact.wall]
friction_coefficient = 0.0
"#;

/// The same scene with LAMMPS `pair granular`'s conventions (the kernel compiled with the
/// contact-point lever arm; the normal force may pull).
const LAMMPS_CONVENTIONS: &str = r#"
[model]
attractive_normal = true
coulomb_limit = "total_magnitude"
lever_arm = "contact_point"
"#;

/// The same scene with the Coulomb cap on the elastic normal force only.
const ELASTIC_CAP: &str = r#"
[model]
coulomb_limit = "elastic"
"#;


/// The settled bed of `SCENE`, prepared once for all the tests of this file.
fn settled_bed() -> &'static BedState {
    static BED: OnceLock<BedState> = OnceLock::new();
    BED.get_or_init(|| prepare(SCENE))
}

fn prepare(text: &str) -> BedState {
    let scene = Scene::from_toml(text, "kernel test").expect("scene");
    plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("bed").state()
}

/// Every number of the state, as bits.
fn state_bits(world: &World) -> Vec<(&'static str, usize, u64)> {
    let p = &world.particles;
    let mut out = Vec::new();
    for i in 0..p.len() {
        for (name, v) in [
            ("x", p.position_m[i].x),
            ("y", p.position_m[i].y),
            ("vx", p.velocity_m_per_s[i].x),
            ("vy", p.velocity_m_per_s[i].y),
            ("angle", p.angle_rad[i]),
            ("omega", p.omega_rad_per_s[i]),
            ("fx", p.contact_force_n[i].x),
            ("fy", p.contact_force_n[i].y),
            ("torque", p.contact_torque_n_m[i]),
        ] {
            out.push((name, i, v.to_bits()));
        }
    }
    for (k, (a, b, spring)) in world.contacts.springs(p.projectile()).iter().enumerate() {
        out.push(("spring pair", k, (u64::from(*a) << 32) | u64::from(*b)));
        out.push(("spring", k, spring.to_bits()));
    }
    let l = &world.ledger;
    let t = &world.tally;
    let monitors = [("kinetic", l.kinetic_j), ("elastic", l.elastic_j), ("normal loss", l.dissipated_normal_j), ("friction loss", l.dissipated_friction_j), ("lever-arm work", l.lever_arm_work_j), ("max overlap ratio", t.max_overlap_ratio)];
    for (name, v) in monitors {
        out.push((name, 0, v.to_bits()));
    }
    out
}

/// A sink that asks for contact events and keeps each as (step, its numbers' bits).
#[derive(Default)]
struct EventLog(Vec<(u64, [u64; 9])>);

impl StepSink for EventLog {
    type Error = std::convert::Infallible;

    fn wants_contact_events(&self) -> bool {
        true
    }

    fn end_step(&mut self, view: &StepView<'_>) -> Result<(), Self::Error> {
        self.0.extend(view.contact_events.iter().map(|e: &ContactEvent| {
            let kind = u64::from(e.kind == ContactEventKind::Begin);
            (view.step, [kind, u64::from(e.first), u64::from(e.second), e.point_m.x.to_bits(), e.point_m.y.to_bits(), e.normal.x.to_bits(), e.normal.y.to_bits(), e.overlap_m.to_bits(), e.peak_normal_force_n.to_bits()])
        }));
        Ok(())
    }
}

/// The world after `steps` steps of the impact with `kernel` showing each step to `sink`, and
/// the most bed discs the projectile touched at once.
fn run<S: StepSink>(scene: &Scene, bed: &BedState, kernel: Kernel, steps: u64, sink: &mut S) -> (World, u32) {
    let mut impact = Impact::launch(scene, bed);
    impact.stepper.set_kernel(kernel);
    let mut most_touched = 0;
    for _ in 0..steps {
        impact.stepper.step(&mut impact.world, sink).expect("step");
        most_touched = most_touched.max(impact.world.tally.projectile_contact_count);
        let expected = if kernel == Kernel::Simd && !plunge::physics::kernel::simd_available() { Kernel::Unchecked } else { kernel };
        assert_eq!(impact.stepper.kernel_in_use(&impact.world), expected, "the path asked for is the path taken");
    }
    (impact.world, most_touched)
}

/// The peak normal force of every bed pair (bits), which contact events keep.
fn peak_bits(world: &World) -> Vec<u64> {
    world.contacts.bed.memory.iter().map(|m| m.peak_normal_n.to_bits()).collect()
}

#[test]
fn checked_unchecked_and_simd_kernels_give_the_same_bits() {
    let bed = settled_bed();
    let steps = 3000;
    // A bed of two sizes (every other disc 10 % smaller), whose pairs' smaller radius is
    // sometimes the first disc's and sometimes the second's (the overlap monitor's 1/r).
    let two_sizes = BedState {
        discs: bed.discs.iter().enumerate().map(|(i, d)| plunge::physics::DiscSpec { radius_m: if i % 2 == 1 { 0.9 * d.radius_m } else { d.radius_m }, ..*d }).collect(),
        springs: Vec::new(),
    };
    // The same scene on a polydisperse bed: diameters uniform in [0.8, 1.2] mm.
    let polydisperse_scene = SCENE.replace("[bed]\n", "[bed]\ndiameter_spread = 0.2\n");
    let polydisperse = prepare(&polydisperse_scene);
    let cases = [
        ("with friction", SCENE.to_string(), bed),
        ("frictionless", format!("{SCENE}{FRICTIONLESS}"), bed),
        ("LAMMPS conventions", format!("{SCENE}{LAMMPS_CONVENTIONS}"), bed),
        ("elastic Coulomb cap", format!("{SCENE}{ELASTIC_CAP}"), bed),
        ("two disc sizes", SCENE.to_string(), &two_sizes),
        ("a settled polydisperse bed", polydisperse_scene.clone(), &polydisperse),
    ];
    for (what, text, bed) in cases {
        let scene = Scene::from_toml(&text, what).expect("scene");
        let (checked, touched) = run(&scene, bed, Kernel::Checked, steps, &mut ());
        assert!(touched >= 3, "{what}: the projectile went into the bed ({touched} discs at most)");
        let a = state_bits(&checked);
        for kernel in [Kernel::Unchecked, Kernel::Simd] {
            let b = state_bits(&run(&scene, bed, kernel, steps, &mut ()).0);
            assert_eq!(a.len(), b.len(), "{what}: as many springs with {kernel:?}");
            let differing: Vec<_> = a.iter().zip(&b).filter(|(x, y)| x != y).take(5).collect();
            assert!(differing.is_empty(), "{what}: after {steps} steps {kernel:?} differs from the checked kernel: {differing:?}");
        }
    }
}

/// With contact events asked for, the three kernels find the same events (every number, in
/// the same order, at the same steps) and keep the same peak forces, with friction and with
/// LAMMPS's conventions (where a pulling contact's force can be below the peak's floor).
#[test]
fn the_kernels_find_the_same_contact_events() {
    let bed = settled_bed();
    let steps = 3000;
    for (what, text) in [("with friction", SCENE.to_string()), ("LAMMPS conventions", format!("{SCENE}{LAMMPS_CONVENTIONS}"))] {
        let scene = Scene::from_toml(&text, what).expect("scene");
        let mut reference = EventLog::default();
        let checked = run(&scene, bed, Kernel::Checked, steps, &mut reference).0;
        let ends = reference.0.iter().filter(|(_, e)| e[0] == 0).count();
        assert!(ends >= 10 && reference.0.len() - ends >= 10, "{what}: contacts began and ended ({} events, {ends} ends)", reference.0.len());
        for kernel in [Kernel::Unchecked, Kernel::Simd] {
            let mut log = EventLog::default();
            let world = run(&scene, bed, kernel, steps, &mut log).0;
            let first_difference = reference.0.iter().zip(&log.0).position(|(a, b)| a != b);
            assert!(first_difference.is_none() && reference.0.len() == log.0.len(), "{what}: {kernel:?} finds other contact events than the checked kernel (first difference at event {first_difference:?}; {} against {} events)", log.0.len(), reference.0.len());
            assert!(peak_bits(&world) == peak_bits(&checked), "{what}: {kernel:?} keeps other peak forces");
            assert!(state_bits(&world) == state_bits(&checked), "{what}: with events, {kernel:?} ends in another state");
        }
    }
}
