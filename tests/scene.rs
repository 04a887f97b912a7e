//! Scene files, the `paper` preset and validation.
//!
//! Expected values are literals (Table 1 of the paper, hand formulas), never the crate's own
//! constants, so these tests check the code's numbers rather than restate them.

use std::f64::consts::PI;
use std::path::PathBuf;

use plunge::physics::{ContactOptions, CoulombLimit, LeverArm};
use plunge::scene::file::SceneFile;
use plunge::scene::{Scene, SceneError, StepChoice};

/// Table 1 scales: d = 1 mm, ρ = 1000 kg/m³, g = 9.81 m/s².
const D: f64 = 1.0e-3;
const RHO: f64 = 1000.0;
const G: f64 = 9.81;

fn stiffness_scale() -> f64 {
    RHO * G * D * D
}
fn damping_scale() -> f64 {
    RHO * G.sqrt() * D.powf(2.5)
}
fn time_scale() -> f64 {
    (D / G).sqrt()
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes").join(name)
}

fn paper() -> Scene {
    Scene::preset("paper").expect("the paper preset validates")
}

fn scene(toml: &str) -> Result<Scene, SceneError> {
    Scene::from_toml(toml, "test.toml")
}

#[track_caller]
fn assert_rel(actual: f64, expected: f64, tol: f64, what: &str) {
    let rel = ((actual - expected) / expected).abs();
    assert!(rel <= tol, "{what}: got {actual:e}, expected {expected:e} (relative error {rel:e} > {tol:e})");
}

/// The `(field, reason)` of an `Invalid` error; panics on success or any other error.
#[track_caller]
fn invalid(toml: &str) -> (String, String) {
    match scene(toml) {
        Err(SceneError::Invalid { field, reason }) => (field, reason),
        Err(other) => panic!("expected SceneError::Invalid for\n{toml}\ngot {other:?}"),
        Ok(_) => panic!("expected SceneError::Invalid for\n{toml}\nbut the scene validated"),
    }
}

#[track_caller]
fn assert_invalid(toml: &str, field: &str, mentions: &[&str]) {
    let (got_field, reason) = invalid(toml);
    assert_eq!(got_field, field, "wrong field for\n{toml}\nreason: {reason}");
    for m in mentions {
        assert!(reason.contains(m), "reason for `{field}` should mention {m:?}: {reason}");
    }
}

// ---------------------------------------------------------------------------------------
// 1. The paper preset is Table 1.
// ---------------------------------------------------------------------------------------

#[test]
fn paper_preset_is_table_1_dimensionless() {
    let s = paper();
    let tol = 1e-9;
    let k = stiffness_scale();
    let c = damping_scale();
    let pp = &s.contact.laws.bed_bed;
    let pw = &s.contact.laws.wall;

    assert_rel(pp.normal_stiffness_n_per_m / k, 1.266e5, tol, "k_n,pp/(ρ g d²)");
    assert_rel(pp.normal_damping_n_s_per_m / c, 2.127e2, tol, "c_n,pp/(ρ g^½ d^2.5)");
    assert_rel(pp.tangential_stiffness_n_per_m / k, 1.266e5, tol, "k_t,pp/(ρ g d²)");
    assert_rel(pp.friction_coefficient, 0.1, tol, "μ_pp");
    assert_rel(pw.normal_stiffness_n_per_m / k, 1.506e5, tol, "k_n,pw/(ρ g d²)");
    assert_rel(pw.normal_damping_n_s_per_m / c, 2.01e2, tol, "c_n,pw/(ρ g^½ d^2.5)");
    assert_rel(pw.tangential_stiffness_n_per_m / k, 3.006e4, tol, "k_t,pw/(ρ g d²)");
    assert_rel(pw.friction_coefficient, 0.1, tol, "μ_pw");
    // Projectile–bed contacts use the bed–bed law in the paper.
    assert_eq!(s.contact.laws.projectile_bed, s.contact.laws.bed_bed);

    // Gravity: straight down, |g| = g (the table's 0.8 read as a misprint for 1).
    assert_eq!(s.gravity_m_per_s2.x, 0.0, "gravity has no x component");
    assert_rel(s.gravity_m_per_s2.y / G, -1.0, tol, "g_y/g");

    assert_eq!(s.time.choice, StepChoice::Given);
    assert!(!s.time.unstable, "the paper's dt must be stable");
    assert_rel(s.time.dt_s / time_scale(), 5.17e-6, tol, "dt·sqrt(g/d)");

    assert_eq!(s.bed.count, 2050);
    assert_rel(2.0 * s.bed.radius_m, 1.0e-3, tol, "bed diameter (m)");
    assert_rel(2.0 * s.bed.radius_m / D, 1.0, tol, "bed diameter / d");
    assert_rel(s.bed.density_kg_per_m3, 1000.0, tol, "bed density (kg/m³)");
    assert_rel(s.bed.density_kg_per_m3 / RHO, 1.0, tol, "bed density / ρ");
    assert_rel(2.0 * s.projectile.radius_m, 3.0e-3, tol, "projectile diameter (m)");
    assert_rel(2.0 * s.projectile.radius_m / D, 3.0, tol, "projectile diameter / d");
    assert_rel(s.projectile.density_kg_per_m3 / RHO, 2.5, tol, "projectile density / ρ");
    assert_rel(s.container.width_m / D, 50.0, tol, "box width / d");
    assert_eq!(s.preset, "paper");
}

// ---------------------------------------------------------------------------------------
// 2. Derived quantities against hand formulas.
// ---------------------------------------------------------------------------------------

#[test]
fn paper_derived_quantities_match_hand_formulas() {
    let s = paper();
    let tol = 1e-9;

    // Masses: m = ρ π r² t with t = 1 mm.
    let r = 0.5e-3;
    let t = 1.0e-3;
    let m = 1000.0 * PI * r * r * t;
    assert_rel(s.thickness_m, t, tol, "thickness defaults to the bed diameter");
    assert_rel(s.bed.mass_kg, m, tol, "bed disc mass");
    let m_p = 2500.0 * PI * 1.5e-3 * 1.5e-3 * t;
    assert_rel(s.projectile.mass_kg, m_p, tol, "projectile mass");

    // Bed–bed: the damped oscillator of two equal discs.
    let k = 1.266e5 * 1000.0 * 9.81 * 1e-6;
    let c = 2.127e2 * 1000.0 * 9.81_f64.sqrt() * 1e-3_f64.powf(2.5);
    let m_eff = m / 2.0;
    let omega0 = (k / m_eff).sqrt();
    let zeta = c / (2.0 * (k * m_eff).sqrt());
    let t_c = PI / (omega0 * (1.0 - zeta * zeta).sqrt());
    let dt = 5.17e-6 * (1e-3 / 9.81_f64).sqrt();
    let n = t_c / dt;

    let bb = &s.derived.bed_bed;
    assert_rel(bb.effective_mass_kg, m_eff, tol, "m_eff bed–bed = m/2");
    assert_rel(bb.natural_frequency_rad_per_s, omega0, tol, "ω0");
    assert_rel(bb.damping_ratio, zeta, tol, "ζ");
    assert!(zeta > 0.0 && zeta < 1.0, "ζ = {zeta} must be underdamped");
    assert_rel(bb.contact_time_s, t_c, tol, "t_c = π/(ω0 √(1−ζ²))");

    // N = t_c/dt ≈ 1217.7 by hand, and the scene's steps per contact agrees.
    assert!((n - 1217.7).abs() < 0.1, "hand N = t_c/dt = {n}, expected ≈ 1217.7");
    assert!(
        (s.time.steps_per_contact - 1217.7).abs() < 0.1,
        "scene N = {} expected ≈ 1217.7",
        s.time.steps_per_contact
    );
    assert_rel(s.time.steps_per_contact, n, 1e-9, "scene N vs hand N");
    // The bed–bed contact is the shortest one.
    assert_rel(s.derived.shortest_contact_time_s(), t_c, tol, "t_c,min is the bed–bed contact");
    // The paper quotes about 1200 steps per contact.
    assert!((n / 1200.0 - 1.0).abs() < 0.02, "N = {n} should be near the paper's ≈1200");

    // Bed–wall: effective mass is the disc's own.
    let k_w = 1.506e5 * 1000.0 * 9.81 * 1e-6;
    let c_w = 2.01e2 * 1000.0 * 9.81_f64.sqrt() * 1e-3_f64.powf(2.5);
    let bw = &s.derived.bed_wall;
    assert_rel(bw.effective_mass_kg, m, tol, "m_eff bed–wall = m");
    assert_rel(bw.natural_frequency_rad_per_s, (k_w / m).sqrt(), tol, "ω0 bed–wall");
    assert_rel(bw.damping_ratio, c_w / (2.0 * (k_w * m).sqrt()), tol, "ζ bed–wall");

    // Projectile–bed: m_eff = m_p m / (m_p + m).
    let pb = &s.derived.projectile_bed;
    assert_rel(pb.effective_mass_kg, m_p * m / (m_p + m), tol, "m_eff projectile–bed");

    // The given step is below the stability limit, which is below the contact time.
    assert!(s.time.dt_s < s.time.stability_limit_s);
    assert!(s.time.stability_limit_s < t_c);
}

// ---------------------------------------------------------------------------------------
// 3. Invalid input: one test per rule.
// ---------------------------------------------------------------------------------------

#[test]
fn negative_bed_stiffness_is_invalid() {
    assert_invalid(
        "[contact.bed_bed]\nnormal_stiffness_n_per_m = -5.0\n",
        "contact.bed_bed.normal_stiffness_n_per_m",
        &["-5", "> 0"],
    );
}

#[test]
fn zero_bed_stiffness_is_invalid() {
    assert_invalid(
        "[contact.bed_bed]\nnormal_stiffness_n_per_m = 0.0\n",
        "contact.bed_bed.normal_stiffness_n_per_m",
        &["got 0", "> 0"],
    );
}

#[test]
fn negative_wall_friction_is_invalid() {
    assert_invalid(
        "[contact.wall]\nfriction_coefficient = -0.5\n",
        "contact.wall.friction_coefficient",
        &["-0.5", "≥ 0"],
    );
}

#[test]
fn zero_dt_is_invalid() {
    assert_invalid("[time]\ndt_s = 0.0\n", "time.dt_s", &["got 0", "> 0"]);
}

#[test]
fn negative_dt_is_invalid() {
    let dt = -1e-8_f64;
    assert_invalid("[time]\ndt_s = -1e-8\n", "time.dt_s", &[&format!("{dt}"), "> 0"]);
}

#[test]
fn projectile_wider_than_box_is_invalid() {
    assert_invalid("[projectile]\ndiameter_m = 0.06\n", "projectile.diameter_m", &["0.06", "narrower"]);
}

#[test]
fn too_many_discs_is_invalid() {
    assert_invalid("[bed]\ncount = 100000\n", "bed.count", &["100000"]);
}

#[test]
fn dt_above_stability_limit_is_invalid() {
    assert_invalid("[time]\ndt_s = 1e-3\n", "time.dt_s", &["stability"]);
}

#[test]
fn dt_above_stability_limit_is_accepted_when_allowed() {
    // At 1 m/s the projectile moves 1 mm a step, less than its radius (faster is refused).
    let s = scene("[time]\ndt_s = 1e-3\nallow_unstable_dt = true\n[projectile]\nimpact_speed_m_per_s = 1.0\n")
        .expect("allow_unstable_dt accepts it");
    assert!(s.time.unstable, "time.unstable must flag the step");
    assert_eq!(s.time.dt_s, 1e-3);
    assert_eq!(s.time.choice, StepChoice::Given);
    assert!(s.time.dt_s > s.time.stability_limit_s);
    // The settling step is still the (stable) automatic one.
    assert!(!s.settle.step.unstable);
}

#[test]
fn nan_bed_density_is_invalid() {
    assert_invalid("[bed]\ndensity_kg_per_m3 = nan\n", "bed.density_kg_per_m3", &["NaN"]);
}

#[test]
fn impact_point_outside_box_is_invalid() {
    assert_invalid("[projectile]\nimpact_x_m = 0.06\n", "projectile.impact_x_m", &["0.06", "outside"]);
    // The projectile's radius counts: its centre 1 mm from the wall leaves it half outside.
    assert_invalid("[projectile]\nimpact_x_m = 0.001\n", "projectile.impact_x_m", &["0.001", "outside"]);
    assert_invalid("[projectile]\nimpact_x_m = -0.01\n", "projectile.impact_x_m", &["-0.01", "outside"]);
}

#[test]
fn overdamped_bed_contact_is_invalid() {
    assert_invalid(
        "[contact.bed_bed]\nnormal_damping_n_s_per_m = 1.0\n",
        "contact.bed_bed.normal_damping_n_s_per_m",
        &["overdamped", "≥ 1"],
    );
}

#[test]
fn unknown_field_is_a_parse_error_naming_it() {
    match scene("[bed]\ncolour = 1\n") {
        Err(SceneError::Parse { path, message }) => {
            assert_eq!(path, "test.toml");
            assert!(message.contains("colour"), "message should name the field: {message}");
        }
        other => panic!("expected SceneError::Parse, got {other:?}"),
    }
    match scene("colour = 1\n") {
        Err(SceneError::Parse { message, .. }) => assert!(message.contains("colour"), "{message}"),
        other => panic!("expected SceneError::Parse, got {other:?}"),
    }
}

#[test]
fn unknown_preset_is_reported() {
    match scene("preset = \"nope\"\n") {
        Err(SceneError::UnknownPreset { name, known }) => {
            assert_eq!(name, "nope");
            assert!(known.contains("paper"), "known presets should list paper: {known}");
        }
        other => panic!("expected SceneError::UnknownPreset, got {other:?}"),
    }
    assert!(matches!(Scene::preset("nope"), Err(SceneError::UnknownPreset { name, .. }) if name == "nope"));
}

#[test]
fn steps_per_contact_switches_to_auto_dt() {
    let s = scene("[time]\nsteps_per_contact = 50\n").expect("validates");
    assert_eq!(s.time.choice, StepChoice::Auto);
    let t_c_min = s.derived.shortest_contact_time_s();
    assert_rel(s.time.dt_s, t_c_min / 50.0, 1e-12, "dt = t_c,min / 50");
    assert_rel(s.time.steps_per_contact, 50.0, 1e-12, "N");
    assert!(!s.time.unstable);
    // Not the paper's given step any more.
    assert!((s.time.dt_s / paper().time.dt_s - 1.0).abs() > 0.5);
}

#[test]
fn given_dt_overrides_the_auto_step_too() {
    // A given dt_s is taken as is.
    let s = scene("[time]\ndt_s = 2e-8\n").expect("validates");
    assert_eq!(s.time.choice, StepChoice::Given);
    assert_eq!(s.time.dt_s, 2e-8);
}

#[test]
fn overriding_one_field_keeps_the_rest_of_the_preset() {
    let mut expected = paper();
    expected.bed.count = 1000;
    // The effective file (attached to recordings) carries the override too.
    expected.effective_file.bed.as_mut().expect("bed").count = Some(1000);
    assert_eq!(scene("[bed]\ncount = 1000\n").expect("validates"), expected);

    // Inside a nested table, the sibling fields survive too.
    let mut expected = paper();
    expected.contact.laws.wall.friction_coefficient = 0.3;
    // The preparation's wall friction follows the contact's when the scene does not set it.
    expected.settle.wall_friction_coefficient = 0.3;
    let wall = expected.effective_file.contact.as_mut().and_then(|c| c.wall.as_mut()).expect("wall law");
    wall.friction_coefficient = Some(0.3);
    assert_eq!(scene("[contact.wall]\nfriction_coefficient = 0.3\n").expect("validates"), expected);

    // An empty file is the preset.
    assert_eq!(scene("").expect("validates"), paper());
}

// ---------------------------------------------------------------------------------------
// 4. Fixture scene files.
// ---------------------------------------------------------------------------------------

#[test]
fn paper_fixture_is_exactly_the_paper_preset() {
    let path = fixture("paper.toml");
    let from_file = Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(from_file, paper());
}

#[test]
fn paper_fixture_writes_out_every_field() {
    let text = std::fs::read_to_string(fixture("paper.toml")).expect("fixture exists");
    let file: SceneFile = toml::from_str(&text).expect("fixture parses");
    // The preset with its two implied defaults written out.
    let mut expected = plunge::scene::preset::paper();
    expected.projectile.as_mut().expect("projectile").impact_x_m = Some(0.025);
    expected.model.as_mut().expect("model").thickness_m = Some(0.001);
    assert_eq!(file, expected, "fixtures/scenes/paper.toml must list every preset field with its value");
    assert_eq!(file.preset.as_deref(), Some("paper"));

    // Every value line carries a comment (the unit).
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with('[') {
            continue;
        }
        assert!(line.contains('#'), "paper.toml line {}: no comment with the unit: {line}", i + 1);
    }
}

/// A LAMMPS recipe validates, has the given conventions, and is the paper scene in
/// everything else: putting the paper's model options back gives exactly the preset.
#[track_caller]
fn assert_lammps_recipe(name: &str, attractive_normal: bool, coulomb_limit: CoulombLimit) {
    let path = fixture(name);
    let recipe = Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let want = ContactOptions { attractive_normal, coulomb_limit, lever_arm: LeverArm::ContactPoint };
    assert_eq!(recipe.options, want, "{name}: conventions");
    let mut file = recipe.effective_file.clone();
    let model = file.model.as_mut().expect("model");
    model.attractive_normal = Some(false);
    model.coulomb_limit = Some(CoulombLimit::Total);
    model.lever_arm = Some(LeverArm::Radius);
    let text = toml::to_string(&file).expect("serialises");
    assert_eq!(scene(&text).expect("validates"), paper(), "{name} differs from the paper scene beyond its [model] options");
}

#[test]
fn lammps_recipes_differ_from_the_paper_scene_only_in_their_conventions() {
    assert_lammps_recipe("lammps-granular.toml", true, CoulombLimit::TotalMagnitude);
    assert_lammps_recipe("lammps-granular-limit-damping.toml", false, CoulombLimit::Total);
}

#[test]
fn small_fixture_validates() {
    let path = fixture("small.toml");
    let s = Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(s.preset, "paper");
    assert_eq!(s.bed.count, 60);
    assert_eq!(s.container.width_m, 0.01);
    assert_eq!(s.container.height_m, 0.02);
    assert_eq!(2.0 * s.projectile.radius_m, 0.002);
    assert_eq!(s.projectile.impact_x_m, 0.005, "impact point defaults to the box centre");
    assert_eq!(s.time.choice, StepChoice::Auto);
    assert_rel(s.time.dt_s, s.derived.shortest_contact_time_s() / 50.0, 1e-12, "small dt");
    assert_eq!(s.stop.time_cap_s, 0.002);
    // The bed's material is still the paper's.
    assert_eq!(s.contact.laws, paper().contact.laws);
}

#[test]
fn a_skin_of_a_diameter_or_more_is_invalid() {
    // A disc crossing its radius in one step is caught at a rebuild, forced by half the skin.
    assert_invalid("[time]\nskin_m = 0.001\n", "time.skin_m", &["0.001", "diameter"]);
}

// ---------------------------------------------------------------------------------------
// Scenes that would fail late (or exhaust memory) are refused up front, by name.
// ---------------------------------------------------------------------------------------

#[test]
fn a_box_without_a_floor_is_invalid() {
    assert_invalid("[box]\nwalls = []\n", "box.walls", &["bottom", "floor"]);
    assert_invalid("[box]\nwalls = [\"left\", \"right\"]\n", "box.walls", &["bottom"]);
}

#[test]
fn gravity_that_does_not_point_down_is_invalid() {
    for g in ["[0.0, 0.0]", "[0.0, 9.81]", "[9.81, 0.0]"] {
        assert_invalid(&format!("[gravity]\nacceleration_m_per_s2 = {g}\n"), "gravity.acceleration_m_per_s2", &["point down"]);
    }
    // A tilted gravity that still points down is a scene (an inclined box).
    scene("[gravity]\nacceleration_m_per_s2 = [1.0, -9.81]\n").expect("tilted gravity");
}

#[test]
fn gravity_too_weak_to_drop_the_bed_within_the_preparation_time_is_invalid() {
    // The paper's column (≈ 0.11 m) falls in ≈ 0.15 s at g; at 1e-300 m/s² in ≈ 1e149 s.
    assert_invalid("[gravity]\nacceleration_m_per_s2 = [0.0, -1e-300]\n", "gravity.acceleration_m_per_s2", &["settle.max_time_s"]);
    assert_invalid("[gravity]\nacceleration_m_per_s2 = [0.0, -1e-4]\n", "gravity.acceleration_m_per_s2", &["could never settle", "1e-4 m/s²"]);
    // A tenth of g still drops it in time.
    scene("[gravity]\nacceleration_m_per_s2 = [0.0, -0.981]\n").expect("a tenth of g");
}

#[test]
fn a_quiet_time_not_shorter_than_the_preparation_time_is_invalid() {
    assert_invalid("[settle]\nquiet_time_s = 5.0\nmax_time_s = 2.0\n", "settle.quiet_time_s", &["settle.max_time_s"]);
    assert_invalid("[settle]\nquiet_time_s = 2.0\nmax_time_s = 2.0\n", "settle.quiet_time_s", &["not shorter"]);
}

#[test]
fn a_box_of_absurd_width_is_invalid_before_any_pour() {
    // 2^53 + 1 m and 1e308 m passed before and panicked in the pour; 1e6 m asked the analysis
    // for 8 GB.
    for width in ["9007199254740993.0", "1e308", "1e6", "1.001e3"] {
        assert_invalid(&format!("[box]\nwidth_m = {width}\n"), "box.width_m", &["1e6", "f32"]);
    }
    // A million diameters is the bound: a metre-wide box of millimetre discs is a scene.
    scene("[box]\nwidth_m = 1.0\n").expect("1 m wide box");
}

/// `contact.stiffness_factor = f`: every stiffness × f and normal damping × √f, so that every
/// pair's contact time is × f^−½ (ω₀ ∝ √(k/m), β ∝ c/m) and its restitution and damping ratio
/// are unchanged; the projectile's own law is scaled too.
#[test]
fn the_stiffness_factor_scales_contact_times_and_keeps_restitution() {
    let soft = scene("[projectile.contact]\nfriction_coefficient = 0.4\nnormal_stiffness_n_per_m = 2000.0\n").unwrap();
    for f in [4.0, 256.0, 0.25] {
        let stiff = scene(&format!(
            "[contact]\nstiffness_factor = {f}\n[projectile.contact]\nfriction_coefficient = 0.4\nnormal_stiffness_n_per_m = 2000.0\n"
        ))
        .unwrap();
        assert_eq!(stiff.contact.stiffness_factor, f);
        let laws = |s: &Scene| [s.contact.laws.bed_bed, s.contact.laws.projectile_bed, s.contact.laws.wall];
        for (a, b) in laws(&soft).iter().zip(laws(&stiff)) {
            assert_eq!(b.normal_stiffness_n_per_m, a.normal_stiffness_n_per_m * f);
            assert_eq!(b.tangential_stiffness_n_per_m, a.tangential_stiffness_n_per_m * f);
            assert_eq!(b.normal_damping_n_s_per_m, a.normal_damping_n_s_per_m * f.sqrt());
            assert_eq!(b.friction_coefficient, a.friction_coefficient);
        }
        for ((name, a), (_, b)) in soft.derived.named().iter().zip(stiff.derived.named()) {
            assert_rel(b.contact_time_s, a.contact_time_s / f.sqrt(), 1e-12, &format!("{name} contact time at f = {f}"));
            assert_rel(b.restitution, a.restitution, 1e-12, &format!("{name} restitution at f = {f}"));
            assert_rel(b.damping_ratio, a.damping_ratio, 1e-12, &format!("{name} damping ratio at f = {f}"));
        }
    }
    assert_invalid("[contact]\nstiffness_factor = 0.0\n", "contact.stiffness_factor", &["> 0"]);
    // Without it the preset's laws are Table 1's, unscaled.
    assert_eq!(paper().contact.stiffness_factor, 1.0);
}

/// A launch speed must be a finite number > 0 m/s (issue 35: `-v 0` ran and recorded infinite
/// energy shares; `-v -10` was a parse error about a flag): the scene key and the flag both
/// refuse, naming themselves; a negative number parses as a number.
#[test]
fn a_launch_speed_must_be_positive_in_the_scene_and_on_the_command_line() {
    for speed in ["0.0", "-10.0", "nan", "inf"] {
        assert_invalid(&format!("[projectile]\nimpact_speed_m_per_s = {speed}\n"), "projectile.impact_speed_m_per_s", &["> 0"]);
    }
    for flag in ["0", "-10", "nan", "inf", "-1e-3"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_plunge")).args(["scene", "-v", flag]).output().expect("plunge scene");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "-v {flag}: {stderr}");
        assert!(stderr.contains("--impact-speed-m-per-s") && stderr.contains("must be a finite number > 0 m/s"), "-v {flag}: {stderr}");
    }
}
