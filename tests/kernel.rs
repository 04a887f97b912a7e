//! The unchecked and the AVX2 bed–bed kernels (physics::kernel) give the checked reference's
//! bits: a 65 m/s impact with the paper's contacts, a frictionless one and one with LAMMPS's
//! conventions (contact-point lever arm, pulling contacts with a Coulomb cap), stepped through
//! each path, end with every disc's position, velocity, angle, ω, force and torque, every
//! spring and the ledger equal bit for bit. Also run in debug by tests/run.sh, where every
//! unchecked access asserts its bound. (On a CPU without AVX2 the SIMD case runs the scalar
//! unchecked path, and says so through `kernel_in_use`.)

use plunge::physics::kernel::Kernel;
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
    for (name, v) in [("kinetic", l.kinetic_j), ("elastic", l.elastic_j), ("normal loss", l.dissipated_normal_j), ("friction loss", l.dissipated_friction_j), ("lever-arm work", l.lever_arm_work_j)] {
        out.push((name, 0, v.to_bits()));
    }
    out
}

/// The world after `steps` steps of the impact with `kernel`, and the most bed discs the
/// projectile touched at once.
fn run(scene: &Scene, bed: &plunge::bed::BedState, kernel: Kernel, steps: u64) -> (World, u32) {
    let mut impact = Impact::launch(scene, bed);
    impact.stepper.set_kernel(kernel);
    let mut most_touched = 0;
    for _ in 0..steps {
        impact.stepper.step(&mut impact.world, &mut ()).expect("step");
        most_touched = most_touched.max(impact.world.tally.projectile_contact_count);
        let expected = if kernel == Kernel::Simd && !plunge::physics::kernel::simd_available() { Kernel::Unchecked } else { kernel };
        assert_eq!(impact.stepper.kernel_in_use(&impact.world), expected, "the path asked for is the path taken");
    }
    (impact.world, most_touched)
}

#[test]
fn checked_unchecked_and_simd_kernels_give_the_same_bits() {
    let scene = Scene::from_toml(SCENE, "kernel test").expect("scene");
    let bed = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("bed").state();
    let steps = if cfg!(debug_assertions) { 600 } else { 3000 };
    let cases = [
        ("with friction", SCENE.to_string()),
        ("frictionless", format!("{SCENE}{FRICTIONLESS}")),
        ("LAMMPS conventions", format!("{SCENE}{LAMMPS_CONVENTIONS}")),
        ("elastic Coulomb cap", format!("{SCENE}{ELASTIC_CAP}")),
    ];
    for (what, text) in cases {
        let scene = Scene::from_toml(&text, what).expect("scene");
        let (checked, touched) = run(&scene, &bed, Kernel::Checked, steps);
        assert!(touched >= 3, "{what}: the projectile went into the bed ({touched} discs at most)");
        let a = state_bits(&checked);
        for kernel in [Kernel::Unchecked, Kernel::Simd] {
            let b = state_bits(&run(&scene, &bed, kernel, steps).0);
            assert_eq!(a.len(), b.len(), "{what}: as many springs with {kernel:?}");
            let differing: Vec<_> = a.iter().zip(&b).filter(|(x, y)| x != y).take(5).collect();
            assert!(differing.is_empty(), "{what}: after {steps} steps {kernel:?} differs from the checked kernel: {differing:?}");
        }
    }
}
