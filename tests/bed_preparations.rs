//! Bed preparations of controlled structure (issue 25): the offset square-lattice drop, random
//! initial velocities, a preparation friction and polydisperse beds. Each is seeded and
//! bit-deterministic, does what its fields ask (checked against the fields, not against
//! stored output), and refuses bad values by name.

mod common;

use std::sync::atomic::AtomicBool;

use common::{index_pairs, small_scene_path};
use glam::DVec2;
use plunge::bed::agitation::{centre_of_mass_velocity, temperature_m2_per_s2};
use plunge::bed::settle::{prepare, settling_stepper_config, starting_discs};
use plunge::bed::sizes::radii;
use plunge::physics::DiscSpec;
use plunge::run::impact::impact_stepper_config;
use plunge::scene::Scene;

fn parse(text: &str) -> Scene {
    Scene::from_toml(text, "test.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The LAMMPS beds' preparation (fixtures/scenes/lammps-square-drop.toml).
fn square_scene() -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/lammps-square-drop.toml");
    Scene::from_path(&path).expect("the recipe scene")
}

fn smallest_gap_m(discs: &[DiscSpec]) -> f64 {
    index_pairs(discs.len())
        .map(|(i, j)| (discs[i].position_m - discs[j].position_m).length() - discs[i].radius_m - discs[j].radius_m)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_square_lattice_is_the_asked_spacing_with_offsets_uniform_within_the_asked_bound() {
    let mut at_rest = square_scene();
    at_rest.settle.initial_velocity_rms_m_per_s = 0.0;
    let (a, offset, r) = (at_rest.settle.square_lattice_spacing_m, at_rest.settle.square_lattice_offset_m, at_rest.bed.radius_m);
    assert_eq!((a, offset), (1.195e-3, 5e-5), "the recipe's 1.195 d and ±0.05 d");
    let discs = starting_discs(&at_rest).expect("discs");
    assert_eq!(discs.len(), 2050);
    // The sites: rows a apart from one offset above the floor, a apart within a row, centred;
    // 41 to a row in the 50 mm box, so 2050 discs fill 50 rows.
    let width = at_rest.container.width_m;
    let per_row = ((width - 2.0 * (r + offset)) / a).floor() as usize + 1;
    assert_eq!(per_row, 41);
    let x0 = (width - (per_row - 1) as f64 * a) / 2.0;
    let sites: Vec<DVec2> = (0..discs.len()).map(|k| DVec2::new(x0 + (k % per_row) as f64 * a, r + offset + (k / per_row) as f64 * a)).collect();
    // The square lattice's area fraction π r² / a² ≈ 0.55, as the LAMMPS beds started.
    let phi = std::f64::consts::PI * r * r / (a * a);
    assert!((phi - 0.55).abs() < 0.003, "φ = {phi}");
    // Offsets: within ±offset on each axis, uniform (mean |dx| = offset/2, variance offset²/3
    // within 5 σ over 2050 discs), independent of x and y.
    let moves: Vec<DVec2> = discs.iter().zip(&sites).map(|(d, s)| d.position_m - *s).collect();
    let slack = 1e-15;
    assert!(moves.iter().all(|m| m.x.abs() <= offset + slack && m.y.abs() <= offset + slack), "a disc is off its site by more than the offset");
    let n = moves.len() as f64;
    for axis in [|m: &DVec2| m.x, |m: &DVec2| m.y] {
        let mean = moves.iter().map(axis).sum::<f64>() / n;
        let var = moves.iter().map(|m| axis(m).powi(2)).sum::<f64>() / n;
        assert!(mean.abs() < 5.0 * offset / (3.0 * n).sqrt(), "mean offset {mean}");
        assert!((var / (offset * offset / 3.0) - 1.0).abs() < 5.0 * (0.8f64 / n).sqrt(), "offset variance {var}");
    }
    let corr = moves.iter().map(|m| m.x * m.y).sum::<f64>() / n / (offset * offset / 3.0);
    assert!(corr.abs() < 5.0 / n.sqrt(), "x and y offsets correlate: {corr}");
    assert!(smallest_gap_m(&discs) >= 0.0, "offset discs overlap");
    // Seeded: bit for bit the same, another seed another bed.
    assert_eq!(starting_discs(&at_rest).expect("again"), discs);
    let mut other = at_rest.clone();
    other.seed = 2;
    assert_ne!(starting_discs(&other).expect("other"), discs);
}

#[test]
fn initial_velocities_have_the_asked_temperature_and_no_momentum() {
    let scene = square_scene();
    let rms = scene.settle.initial_velocity_rms_m_per_s;
    assert!((rms - (9.81f64 * 1e-3).sqrt()).abs() < 1e-9, "√(g d)");
    let discs = starting_discs(&scene).expect("discs");
    let t = temperature_m2_per_s2(&discs);
    assert!((t / (rms * rms) - 1.0).abs() < 1e-12, "T = {t} against {}", rms * rms);
    let drift = centre_of_mass_velocity(&discs);
    assert!(drift.length() < 1e-13 * rms, "momentum left beyond round-off: {drift:?}");
    // Each component uniform before the scaling: kurtosis of a uniform law, 9/5 (± 5 %).
    let n = discs.len() as f64;
    let (m2, m4) = discs.iter().fold((0.0, 0.0), |(a, b), d| (a + d.velocity_m_per_s.x.powi(2) / n, b + d.velocity_m_per_s.x.powi(4) / n));
    assert!((m4 / (m2 * m2) - 1.8).abs() < 0.09, "kurtosis {}", m4 / (m2 * m2));
    // The velocities do not move the positions' draw: the same positions at rest.
    let mut at_rest = scene.clone();
    at_rest.settle.initial_velocity_rms_m_per_s = 0.0;
    let still = starting_discs(&at_rest).expect("at rest");
    assert!(still.iter().zip(&discs).all(|(a, b)| a.position_m == b.position_m && a.velocity_m_per_s == DVec2::ZERO));
    // On the pour too.
    let poured = parse("preset = \"paper\"\n[settle]\ninitial_velocity_rms_m_per_s = 0.05\n");
    let t = temperature_m2_per_s2(&starting_discs(&poured).expect("pour"));
    assert!((t / 0.0025 - 1.0).abs() < 1e-12, "T = {t}");
}

#[test]
fn polydisperse_sizes_follow_the_asked_uniform_law_with_masses_from_the_density() {
    let s = 0.2;
    let poly = parse(&format!("preset = \"paper\"\n[bed]\ndiameter_spread = {s}\n"));
    let r = poly.bed.radius_m;
    let rs = radii(&poly);
    assert_eq!(rs.len(), 2050);
    assert!(rs.iter().all(|&x| x >= r * (1.0 - s) && x <= r * (1.0 + s)));
    // Uniform in [r(1 − s), r(1 + s)]: mean r, variance (r s)²/3, within 5 σ.
    let n = rs.len() as f64;
    let mean = rs.iter().sum::<f64>() / n;
    let var = rs.iter().map(|x| (x - r).powi(2)).sum::<f64>() / n;
    assert!(((mean - r) / (r * s / (3.0 * n).sqrt())).abs() < 5.0, "mean radius {mean}");
    assert!((var / ((r * s).powi(2) / 3.0) - 1.0).abs() < 5.0 * (0.8f64 / n).sqrt(), "variance {var}");
    // Each fifth of the range holds a fifth of the discs (χ² with 4 degrees of freedom < 18.5,
    // p = 0.001).
    let mut bins = [0.0; 5];
    for x in &rs {
        bins[(((x / r - (1.0 - s)) / (2.0 * s) * 5.0) as usize).min(4)] += 1.0;
    }
    let chi2: f64 = bins.iter().map(|b| (b - n / 5.0).powi(2) / (n / 5.0)).sum();
    assert!(chi2 < 18.5, "bins {bins:?}");
    // Every protocol places discs of these sizes (the pour sorts them with their positions),
    // masses ρ π r² t, and no two overlap.
    for protocol in ["pour", "lattice_drop", "square_lattice_drop"] {
        let text = format!(
            "preset = \"paper\"\n[bed]\ndiameter_spread = {s}\n[settle]\nprotocol = \"{protocol}\"\nsquare_lattice_spacing_m = 0.00131\n"
        );
        let scene = parse(&text);
        let discs = starting_discs(&scene).expect(protocol);
        let mut placed: Vec<f64> = discs.iter().map(|d| d.radius_m).collect();
        let mut drawn = rs.clone();
        placed.sort_by(f64::total_cmp);
        drawn.sort_by(f64::total_cmp);
        assert_eq!(placed, drawn, "{protocol}: the drawn sizes");
        for d in &discs {
            let mass = scene.bed.density_kg_per_m3 * std::f64::consts::PI * d.radius_m * d.radius_m * scene.thickness_m;
            assert!((d.mass_kg / mass - 1.0).abs() < 1e-14, "{protocol}: mass {} against {mass}", d.mass_kg);
        }
        assert!(smallest_gap_m(&discs) >= -1e-15, "{protocol}: discs overlap");
        assert_eq!(starting_discs(&scene).expect("again"), discs, "{protocol}: seeded");
    }
    // Equal discs draw no sizes: exactly the radius and mass of the scene.
    let equal = parse("preset = \"paper\"\n");
    assert!(starting_discs(&equal).expect("pour").iter().all(|d| d.radius_m == equal.bed.radius_m && d.mass_kg == equal.bed.mass_kg));
    // The step is chosen for the smallest discs: shorter than for equal ones.
    assert!(poly.settle.step.dt_s < equal.settle.step.dt_s);
    let smallest_mass = equal.bed.mass_kg * (1.0 - s) * (1.0 - s);
    assert!((poly.derived.bed_bed.effective_mass_kg / (smallest_mass / 2.0) - 1.0).abs() < 1e-12, "two of the smallest discs");
}

#[test]
fn the_preparation_friction_acts_during_settling_only() {
    let small = std::fs::read_to_string(small_scene_path()).expect("small.toml");
    let with = |settle: &str| parse(&format!("{small}\n[settle]\n{settle}\n"));
    let plain = with("");
    let explicit = with("bed_bed_friction_coefficient = 0.1\nwall_friction_coefficient = 0.1");
    let rough = with("bed_bed_friction_coefficient = 0.5\nwall_friction_coefficient = 0.3");
    let config = settling_stepper_config(&rough);
    assert_eq!((config.laws.bed_bed.friction_coefficient, config.laws.wall.friction_coefficient), (0.5, 0.3));
    let impact = impact_stepper_config(&rough);
    assert_eq!(impact.laws, plain.contact.laws, "the impact keeps the scene's contacts");
    let stop = AtomicBool::new(false);
    let settled = |s: &Scene| prepare(s, &stop, |_, _| {}).expect("settles").state();
    let (a, b, c) = (settled(&plain), settled(&explicit), settled(&rough));
    assert_eq!(a, b, "the scene's μ given explicitly is the default, bit for bit");
    assert_ne!(a.discs, c.discs, "another preparation μ, another bed");
}

#[test]
fn bad_preparation_values_are_refused_by_name() {
    for (text, field) in [
        ("[bed]\ndiameter_spread = -0.1", "bed.diameter_spread"),
        ("[bed]\ndiameter_spread = 1.0", "bed.diameter_spread"),
        ("[bed]\ndiameter_spread = nan", "bed.diameter_spread"),
        ("[settle]\nprotocol = \"square_lattice_drop\"\nsquare_lattice_spacing_m = 0.00105", "settle.square_lattice_spacing_m"),
        ("[settle]\nprotocol = \"square_lattice_drop\"\nsquare_lattice_spacing_m = 0.0", "settle.square_lattice_spacing_m"),
        ("[settle]\nprotocol = \"square_lattice_drop\"\nsquare_lattice_spacing_m = 0.05", "settle.square_lattice_spacing_m"),
        ("[settle]\nprotocol = \"square_lattice_drop\"\nsquare_lattice_offset_m = -1e-5", "settle.square_lattice_offset_m"),
        ("[settle]\nprotocol = \"square_lattice_drop\"\nsquare_lattice_offset_m = 0.0002", "settle.square_lattice_spacing_m"),
        ("[bed]\ndiameter_spread = 0.2\n[settle]\nprotocol = \"square_lattice_drop\"", "settle.square_lattice_spacing_m"),
        ("[settle]\ninitial_velocity_rms_m_per_s = -1.0", "settle.initial_velocity_rms_m_per_s"),
        ("[settle]\ninitial_velocity_rms_m_per_s = inf", "settle.initial_velocity_rms_m_per_s"),
        ("[settle]\nbed_bed_friction_coefficient = -0.1", "settle.bed_bed_friction_coefficient"),
        ("[settle]\nwall_friction_coefficient = nan", "settle.wall_friction_coefficient"),
        ("[settle]\nprotocol = \"hexagonal\"", "protocol"),
    ] {
        let full = format!("preset = \"paper\"\n{text}\n");
        let e = Scene::from_toml(&full, "bad.toml").expect_err(text).to_string();
        assert!(e.contains(field), "{text}: {e}");
    }
}
