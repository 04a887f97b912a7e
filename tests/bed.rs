//! Bed preparation (pour + settle) and bed CSV files.

mod common;

use common::index_pairs;
use std::path::PathBuf;
use std::sync::OnceLock;

use glam::DVec2;
use plunge::bed::csv::{self, BedCsvError, HEADER};
use plunge::bed::lattice::{jitter_radius_m, lattice_drop, sites, spacing_m, DENSEST_PACKING_FRACTION};
use plunge::bed::order::row_major;
use plunge::bed::pour::pour;
use plunge::bed::sizes::radii;
use plunge::bed::{prepare, BedState, Protocol, SettledBed};
use plunge::physics::DiscSpec;
use plunge::run::Impact;
use plunge::scene::Scene;

fn small_scene_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/small.toml")
}

fn small_scene() -> Scene {
    let path = small_scene_path();
    Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A prepared bed: its discs and its final kinetic energy per disc.
struct Bed {
    discs: Vec<DiscSpec>,
    kinetic_energy_per_disc_j: f64,
    time_s: f64,
    steps: u64,
}

fn prepare_scene(scene: &Scene) -> Bed {
    let settled: SettledBed =
        prepare(scene, &Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("preparing the bed (seed {}): {e}", scene.seed));
    Bed {
        discs: settled.state().discs,
        kinetic_energy_per_disc_j: settled.kinetic_energy_per_disc_j,
        time_s: settled.time_s,
        steps: settled.world.step,
    }
}

/// The small scene's bed with its own seed, prepared once for all tests of this file.
fn small_bed() -> &'static Bed {
    static BED: OnceLock<Bed> = OnceLock::new();
    BED.get_or_init(|| prepare_scene(&small_scene()))
}

fn csv_bytes(discs: &[DiscSpec]) -> Vec<u8> {
    let mut out = Vec::new();
    csv::write(&mut out, discs).expect("writing to memory");
    out
}

// ---------------------------------------------------------------------------------------
// 1. Determinism.
// ---------------------------------------------------------------------------------------

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let scene = small_scene();
    let first = csv_bytes(&small_bed().discs);
    let again = csv_bytes(&prepare_scene(&scene).discs);
    assert!(first == again, "two preparations with seed {} differ", scene.seed);

    let mut other = scene.clone();
    other.seed = scene.seed + 1;
    let different = csv_bytes(&prepare_scene(&other).discs);
    assert!(first != different, "seeds {} and {} gave the same bed", scene.seed, other.seed);

    // The pour alone is deterministic too.
    assert_eq!(pour(&scene, &radii(&scene)).expect("pour"), pour(&scene, &radii(&scene)).expect("pour"));
}

// ---------------------------------------------------------------------------------------
// 2. The prepared bed is physical.
// ---------------------------------------------------------------------------------------

#[test]
fn prepared_small_bed_is_inside_settled_and_not_overlapping() {
    let scene = small_scene();
    let bed = small_bed();
    let r = scene.bed.radius_m;
    let w = scene.container.width_m;
    let tol = 0.01 * r;
    assert_eq!(bed.discs.len(), scene.bed.count);

    for (i, d) in bed.discs.iter().enumerate() {
        let p = d.position_m;
        assert!(p.is_finite(), "disc {i} at {p}");
        assert_eq!(d.radius_m, r);
        assert_eq!(d.mass_kg, scene.bed.mass_kg);
        assert!(p.x >= r - tol && p.x <= w - r + tol, "disc {i} x = {} outside [r, W−r] = [{r}, {}]", p.x, w - r);
        assert!(p.y >= 0.99 * r, "disc {i} y = {} below the floor (r = {r})", p.y);
    }

    let mut worst = 0.0_f64;
    for (i, j) in index_pairs(bed.discs.len()) {
        let (a, b) = (&bed.discs[i], &bed.discs[j]);
        let overlap = a.radius_m + b.radius_m - (a.position_m - b.position_m).length();
        worst = worst.max(overlap);
        assert!(overlap <= tol, "discs {i} and {j} overlap by {overlap:e} m > 1% of r = {tol:e} m");
    }
    // A settled bed has contacts: its discs touch within rounding of the gravity overlap.
    assert!(worst > 0.0, "no disc touches another: the bed did not settle");

    let threshold = scene.settle.kinetic_energy_per_disc_j;
    assert!(
        bed.kinetic_energy_per_disc_j < threshold,
        "reported kinetic energy per disc {:e} J ≥ threshold {threshold:e} J",
        bed.kinetic_energy_per_disc_j
    );
    // Recompute it from the discs' own velocities.
    let energy: f64 = bed
        .discs
        .iter()
        .map(|d| 0.5 * d.mass_kg * d.velocity_m_per_s.length_squared() + 0.5 * d.inertia_kg_m2() * d.omega_rad_per_s.powi(2))
        .sum();
    let per_disc = energy / bed.discs.len() as f64;
    assert!(per_disc < threshold, "kinetic energy per disc from the discs {per_disc:e} J ≥ {threshold:e} J");
    assert!(bed.time_s > 0.0 && bed.time_s <= scene.settle.max_time_s);
    assert_eq!(bed.steps as f64 * scene.settle.step.dt_s, bed.time_s);
}

// ---------------------------------------------------------------------------------------
// 3. CSV round trip.
// ---------------------------------------------------------------------------------------

fn disc(x: f64, y: f64, r: f64, vx: f64, vy: f64, omega: f64) -> DiscSpec {
    DiscSpec {
        position_m: DVec2::new(x, y),
        velocity_m_per_s: DVec2::new(vx, vy),
        angle_rad: 0.0,
        omega_rad_per_s: omega,
        radius_m: r,
        mass_kg: 0.0,
    }
}

#[test]
fn csv_round_trip_is_bit_exact() {
    let awkward = [0.1 + 0.2, 1e-300, -0.0, 5e-324, -5e-324, f64::MAX, f64::MIN_POSITIVE, 1.0 / 3.0, -2.5e17, std::f64::consts::PI];
    let mut discs = Vec::new();
    for (i, &a) in awkward.iter().enumerate() {
        let b = awkward[(i + 3) % awkward.len()];
        let radius = if a > 0.0 { a } else { 0.1 + 0.2 };
        discs.push(disc(a, b, radius, -a, b, a * 0.5));
    }
    discs.push(disc(-0.0, -0.0, 5e-324, -0.0, 0.0, -0.0));
    discs.push(disc(0.1 + 0.2, 1e-300, 1e-300, 5e-324, -1e-300, 0.1 + 0.2));
    discs.extend_from_slice(&small_bed().discs);

    let bytes = csv_bytes(&discs);
    let text = String::from_utf8(bytes.clone()).expect("utf-8");
    assert_eq!(text.lines().next(), Some(HEADER), "first line is the header");
    assert_eq!(text.lines().count(), discs.len() + 1);

    let (density, thickness) = (1000.0, 1e-3);
    let back = csv::read(bytes.as_slice(), density, thickness).expect("reads back");
    assert_eq!(back.len(), discs.len());
    let bits = |d: &DiscSpec| {
        [d.position_m.x, d.position_m.y, d.radius_m, d.velocity_m_per_s.x, d.velocity_m_per_s.y, d.omega_rad_per_s]
            .map(f64::to_bits)
    };
    for (i, (a, b)) in discs.iter().zip(&back).enumerate() {
        assert_eq!(bits(a), bits(b), "disc {i}: wrote {a:?}, read {b:?}");
        let mass = density * std::f64::consts::PI * b.radius_m * b.radius_m * thickness;
        assert_eq!(b.mass_kg.to_bits(), mass.to_bits(), "disc {i}: mass from density and thickness");
    }
    // -0.0 keeps its sign.
    let neg_zero = &back[awkward.len()];
    assert!(neg_zero.position_m.x.is_sign_negative() && neg_zero.position_m.x == 0.0);
    // Writing what was read gives the same bytes.
    assert!(csv_bytes(&back) == bytes, "write → read → write changed the file");
}

// ---------------------------------------------------------------------------------------
// 4. CSV import errors.
// ---------------------------------------------------------------------------------------

/// `(line, column, name, reason)` of a field error.
#[track_caller]
fn field_error(text: &str) -> (usize, usize, &'static str, String) {
    match csv::read(text.as_bytes(), 1000.0, 1e-3) {
        Err(BedCsvError::Field { line, column, name, reason }) => {
            let message = BedCsvError::Field { line, column, name, reason: reason.clone() }.to_string();
            assert!(
                message.contains(&format!("line {line}")) && message.contains(&format!("column {column}")),
                "message should name line and column: {message}"
            );
            (line, column, name, reason)
        }
        Err(other) => panic!("expected a field error for\n{text}\ngot {other:?}"),
        Ok(d) => panic!("expected a field error for\n{text}\ngot {} discs", d.len()),
    }
}

fn with_header(rows: &[&str]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

#[test]
fn csv_non_number_names_line_and_column() {
    let (line, column, name, reason) = field_error(&with_header(&["0.001,0.002,0.0005,0,0,0", "0.003,0.002,abc,0,0,0"]));
    assert_eq!((line, column, name), (3, 3, "radius_m"));
    assert!(reason.contains("abc"), "{reason}");
}

#[test]
fn csv_wrong_field_count_names_line_and_column() {
    let (line, column, _, reason) = field_error(&with_header(&["0.001,0.002,0.0005,0,0"]));
    assert_eq!((line, column), (2, 6), "the first missing column");
    assert!(reason.contains('6') && reason.contains('5'), "{reason}");

    let (line, column, _, _) = field_error(&with_header(&["0.001,0.002,0.0005,0,0,0", "0.001,0.004,0.0005,0,0,0,7"]));
    assert_eq!((line, column), (3, 7), "the first extra column");
}

#[test]
fn csv_zero_radius_names_line_and_column() {
    let (line, column, name, reason) = field_error(&with_header(&["0.001,0.002,0,0,0,0"]));
    assert_eq!((line, column, name), (2, 3, "radius_m"));
    assert!(reason.contains("positive"), "{reason}");
    let (line, column, _, _) = field_error(&with_header(&["0.001,0.002,-0.0005,0,0,0"]));
    assert_eq!((line, column), (2, 3));
}

#[test]
fn csv_nan_names_line_and_column() {
    let (line, column, name, reason) = field_error(&with_header(&["0.001,0.002,0.0005,0,0,0", "0.001,0.004,0.0005,NaN,0,0"]));
    assert_eq!((line, column, name), (3, 4, "vx_m_per_s"));
    assert!(reason.contains("NaN") && reason.contains("finite"), "{reason}");
    let (line, column, _, _) = field_error(&with_header(&["0.001,inf,0.0005,0,0,0"]));
    assert_eq!((line, column), (2, 2));
}

/// A byte-order mark before the header (spreadsheets write one) is no part of it; one inside
/// the file is still an error naming its line.
#[test]
fn csv_starting_with_a_byte_order_mark_reads_as_without() {
    let discs = &small_bed().discs[..3];
    let plain = csv_bytes(discs);
    let with_bom = [&b"\xEF\xBB\xBF"[..], &plain].concat();
    let read = |bytes: &[u8]| csv::read(bytes, 2500.0, 1e-3).expect("reads");
    assert_eq!(read(&with_bom), read(&plain));
    let text = String::from_utf8(plain).expect("utf-8");
    let (header, rest) = text.split_once('\n').expect("a header line");
    let inside = format!("{header}\n\u{feff}{rest}");
    assert!(matches!(csv::read(inside.as_bytes(), 2500.0, 1e-3), Err(BedCsvError::Field { line: 2, .. })));
}

/// What spreadsheets write too: quoted fields, CRLF line ends; and comment and blank lines.
#[test]
fn csv_quoted_fields_and_crlf_line_ends_read_as_plain() {
    let discs = &small_bed().discs[..3];
    let plain = csv_bytes(discs);
    let text = String::from_utf8(plain.clone()).expect("utf-8");
    let quoted: String = std::iter::once("# exported\r\n".to_string())
        .chain(text.lines().map(|l| l.split(',').map(|f| format!("\"{f}\"")).collect::<Vec<_>>().join(",") + "\r\n"))
        .collect();
    let read = |bytes: &[u8]| csv::read_numbered(bytes, 2500.0, 1e-3).expect("reads");
    let (discs_quoted, lines) = read(quoted.as_bytes());
    assert_eq!(discs_quoted, read(&plain).0);
    assert_eq!(lines, [3, 4, 5], "each disc's line, the comment and header counted");
    let spaced = text.replace('\n', "\n\n  \n");
    assert_eq!(read(spaced.as_bytes()), (discs_quoted, vec![4, 7, 10]), "blank lines skipped and counted");
}

#[test]
fn csv_empty_file_is_empty() {
    assert!(matches!(csv::read(&b""[..], 1000.0, 1e-3), Err(BedCsvError::Empty)));
    let header_only = format!("{HEADER}\n");
    assert!(matches!(csv::read(header_only.as_bytes(), 1000.0, 1e-3), Err(BedCsvError::Empty)));
}

// ---------------------------------------------------------------------------------------
// 5. Pour.
// ---------------------------------------------------------------------------------------

#[test]
fn paper_pour_does_not_overlap_and_stays_in_the_box() {
    let scene = Scene::preset("paper").expect("paper preset");
    let discs = pour(&scene, &radii(&scene)).expect("the paper bed pours");
    assert_eq!(discs.len(), 2050);
    let r = scene.bed.radius_m;
    let w = scene.container.width_m;
    for (i, d) in discs.iter().enumerate() {
        let p = d.position_m;
        assert!(p.x >= r && p.x <= w - r, "disc {i} x = {} outside [{r}, {}]", p.x, w - r);
        assert!(p.y >= r, "disc {i} y = {} below the floor", p.y);
        assert_eq!(d.velocity_m_per_s, DVec2::ZERO);
        assert_eq!(d.omega_rad_per_s, 0.0);
        assert_eq!(d.radius_m, r);
        assert_eq!(d.mass_kg, scene.bed.mass_kg);
    }
    let min_d2 = (2.0 * r) * (2.0 * r);
    for (i, j) in index_pairs(discs.len()) {
        let d2 = (discs[i].position_m - discs[j].position_m).length_squared();
        assert!(d2 >= min_d2, "discs {i} and {j} overlap on insertion: distance {} < 2r = {}", d2.sqrt(), 2.0 * r);
    }
}

// ---------------------------------------------------------------------------------------
// 6. Lattice drop (`settle.protocol = "lattice_drop"`).
// ---------------------------------------------------------------------------------------

/// The paper scene with its discs started on the jittered lattice.
fn lattice_scene(base: &str, jitter: f64) -> Scene {
    let text = format!("{base}\n[settle]\nprotocol = \"lattice_drop\"\nlattice_jitter = {jitter:?}\n");
    Scene::from_toml(&text, "lattice.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The largest move of a disc of `scene` from its site (m).
fn jitter_of(scene: &Scene) -> f64 {
    jitter_radius_m(scene.bed.radius_m, scene.settle.pour_packing_fraction, scene.settle.lattice_jitter)
}

/// The smallest distance between two discs (m).
fn smallest_distance_m(discs: &[DiscSpec]) -> f64 {
    index_pairs(discs.len()).map(|(i, j)| (discs[i].position_m - discs[j].position_m).length()).fold(f64::INFINITY, f64::min)
}

#[test]
fn an_unjittered_lattice_is_triangular_at_the_pour_fraction() {
    let scene = lattice_scene("preset = \"paper\"", 0.0);
    let discs = lattice_drop(&scene, &radii(&scene));
    assert_eq!(discs.len(), scene.bed.count);
    let r = scene.bed.radius_m;
    let a = spacing_m(r, scene.settle.pour_packing_fraction);
    // The spacing's area fraction is the one asked for.
    let phi = std::f64::consts::PI * r * r / (a * a * 3f64.sqrt() / 2.0);
    assert!((phi - scene.settle.pour_packing_fraction).abs() < 1e-12, "φ = {phi}");
    assert!(a > 2.0 * r);
    // Six neighbours at distance a inside the bed, none closer.
    assert!((smallest_distance_m(&discs) - a).abs() < 1e-9 * a, "smallest distance {} ≠ a = {a}", smallest_distance_m(&discs));
    let neighbours = |i: usize| discs.iter().filter(|d| ((d.position_m - discs[i].position_m).length() - a).abs() < 1e-9 * a).count();
    let (middle_x, middle_y) = (scene.container.width_m / 2.0, discs[discs.len() / 2].position_m.y);
    let interior = (0..discs.len())
        .min_by(|&i, &j| {
            let off = |k: usize| (discs[k].position_m - DVec2::new(middle_x, middle_y)).length();
            off(i).total_cmp(&off(j))
        })
        .expect("discs");
    assert_eq!(neighbours(interior), 6, "disc {interior} at {:?}", discs[interior].position_m);
    // Rows start on the floor and stack at a √3/2.
    let bottom = discs.iter().map(|d| d.position_m.y).fold(f64::INFINITY, f64::min);
    assert_eq!(bottom, r);
    for d in &discs {
        let row = (d.position_m.y - r) / (a * 3f64.sqrt() / 2.0);
        assert!((row - row.round()).abs() < 1e-9, "y = {} is not on a row", d.position_m.y);
        assert!(d.position_m.x >= r && d.position_m.x <= scene.container.width_m - r);
    }
}

#[test]
fn a_jittered_lattice_moves_each_disc_within_its_jitter_radius_without_overlap() {
    let scene = lattice_scene("preset = \"paper\"", 1.0);
    let sites = sites(&scene);
    let discs = lattice_drop(&scene, &radii(&scene));
    let r = scene.bed.radius_m;
    let jitter = jitter_of(&scene);
    assert!(jitter > 0.0 && jitter < r);
    let moves: Vec<f64> = discs.iter().zip(&sites).map(|(d, &s)| (d.position_m - s).length()).collect();
    let largest = moves.iter().cloned().fold(0.0, f64::max);
    assert!(largest <= jitter * (1.0 + 1e-12), "a disc moved {largest} m > the jitter radius {jitter} m");
    // Uniform in the circle: the mean move is 2/3 of the radius (±5 % over 2050 discs).
    let mean = moves.iter().sum::<f64>() / moves.len() as f64;
    assert!((mean / jitter - 2.0 / 3.0).abs() < 0.05, "mean move {mean} m over the jitter radius {jitter} m");
    assert!(smallest_distance_m(&discs) >= 2.0 * r, "jittered discs overlap");
    for d in &discs {
        let p = d.position_m;
        assert!(p.x >= r && p.x <= scene.container.width_m - r && p.y >= r, "disc at {p:?} outside the box");
        assert_eq!((d.velocity_m_per_s, d.omega_rad_per_s, d.radius_m, d.mass_kg), (DVec2::ZERO, 0.0, r, scene.bed.mass_kg));
    }
    // Seeded: the same seed gives the same discs, another seed others.
    assert_eq!(lattice_drop(&scene, &radii(&scene)), discs);
    let mut other = scene.clone();
    other.seed += 1;
    assert_ne!(lattice_drop(&other, &radii(&other)), discs);
}

#[test]
fn a_dropped_lattice_settles() {
    let scene = lattice_scene(&std::fs::read_to_string(small_scene_path()).expect("small.toml"), 1.0);
    let bed = prepare_scene(&scene);
    assert_eq!(bed.discs.len(), scene.bed.count);
    assert!(bed.kinetic_energy_per_disc_j < scene.settle.kinetic_energy_per_disc_j);
    let r = scene.bed.radius_m;
    assert!(smallest_distance_m(&bed.discs) > 1.9 * r, "settled discs overlap by more than 5 % of a radius");
    // They fell: the settled bed is lower than the lattice it started as.
    let top = |discs: &[DiscSpec]| discs.iter().map(|d| d.position_m.y).fold(0.0, f64::max);
    assert!(top(&bed.discs) < top(&lattice_drop(&scene, &radii(&scene))), "the bed did not fall");
}

#[test]
fn a_lattice_denser_than_touching_discs_or_jittered_beyond_its_gap_is_refused() {
    let refused = |settle: &str, field: &str| {
        let text = format!("preset = \"paper\"\n[settle]\n{settle}\n");
        let e = Scene::from_toml(&text, "bad.toml").expect_err(settle).to_string();
        assert!(e.contains(field), "{settle}: {e}");
    };
    refused("protocol = \"lattice_drop\"\npour_packing_fraction = 0.95", "settle.pour_packing_fraction");
    refused("protocol = \"lattice_drop\"\nlattice_jitter = 1.5", "settle.lattice_jitter");
    refused("lattice_jitter = -0.1", "settle.lattice_jitter");
    refused("pour_packing_fraction = 0.6", "settle.pour_packing_fraction");
    refused("protocol = \"lattice\"", "protocol");
    // A lattice so sparse that its spacing overflows, or a box too narrow for two sites a row.
    refused("protocol = \"lattice_drop\"\npour_packing_fraction = 1e-320\nlattice_jitter = 0.0", "settle.pour_packing_fraction");
    refused("protocol = \"lattice_drop\"\npour_packing_fraction = 1e-4\nlattice_jitter = 0.0", "settle.pour_packing_fraction");
    let narrow = "preset = \"paper\"\n[bed]\ncount = 10\n[projectile]\ndiameter_m = 0.001\n[box]\nwidth_m = 0.0025\n[settle]\nprotocol = \"lattice_drop\"\n";
    let e = Scene::from_toml(narrow, "narrow.toml").expect_err("two sites do not fit in 2.5 mm").to_string();
    assert!(e.contains("settle.pour_packing_fraction") && e.contains("fewer than two sites"), "{e}");
    // A lattice may be denser than random insertion allows.
    let dense = Scene::from_toml("preset = \"paper\"\n[settle]\nprotocol = \"lattice_drop\"\npour_packing_fraction = 0.8\n", "dense.toml");
    assert_eq!(dense.expect("a lattice at φ = 0.8").settle.protocol, Protocol::LatticeDrop);
}

#[test]
fn a_lattice_column_is_as_high_as_its_top_disc_can_start() {
    // The 50 mm box (30 and 29 sites a row) and a 4 mm one (2 and 1).
    for (width_m, counts) in [(0.05, &[1, 29, 30, 31, 59, 60, 61, 2050][..]), (0.004, &[1, 2, 3, 4, 5, 6, 7][..])] {
        for &count in counts {
            let base = format!("preset = \"paper\"\n[bed]\ncount = {count}\n[projectile]\ndiameter_m = 0.001\n[box]\nwidth_m = {width_m}");
            let scene = lattice_scene(&base, 1.0);
            let sites = sites(&scene);
            assert_eq!(sites.len(), count);
            let top = sites.iter().map(|p| p.y).fold(0.0, f64::max) + jitter_of(&scene) + scene.bed.radius_m;
            assert_eq!(scene.pour_height_m(), top, "{count} discs in a {width_m} m box");
        }
    }
}

#[test]
fn the_seed_draws_the_last_rows_sites() {
    let scene = lattice_scene("preset = \"paper\"", 1.0);
    let mut other = scene.clone();
    other.seed += 1;
    let (a, b) = (sites(&scene), sites(&other));
    let top = a.iter().map(|p| p.y).fold(0.0, f64::max);
    let below = |s: &[DVec2]| s.iter().filter(|p| p.y < top).copied().collect::<Vec<_>>();
    let last = |s: &[DVec2]| s.iter().filter(|p| p.y == top).map(|p| p.x).collect::<Vec<_>>();
    assert_eq!(below(&a), below(&b), "the full rows are the seed's no matter");
    assert!(!last(&a).is_empty() && last(&a).len() < 30, "2050 discs leave the last row partly filled");
    assert_ne!(last(&a), last(&b), "seeds {} and {} chose the same last-row sites", scene.seed, other.seed);
}

#[test]
fn the_densest_lattice_constant_is_that_of_touching_discs() {
    assert_eq!(DENSEST_PACKING_FRACTION, std::f64::consts::PI / (2.0 * 3f64.sqrt()));
    assert!((spacing_m(0.5e-3, DENSEST_PACKING_FRACTION) - 1e-3).abs() < 1e-15);
}

/// The largest index distance between two touching discs of `bed`, and its 99th percentile.
fn touching_index_spans(bed: &BedState) -> (usize, usize) {
    let d = &bed.discs;
    let mut spans: Vec<usize> = index_pairs(d.len())
        .filter(|&(i, j)| (d[i].position_m - d[j].position_m).length() < d[i].radius_m + d[j].radius_m)
        .map(|(i, j)| j - i)
        .collect();
    spans.sort_unstable();
    (spans[spans.len() - 1], spans[spans.len() * 99 / 100])
}

/// An impact numbers its bed row by row of the settled positions (`BedState::numbered_by_rows`):
/// the same discs and springs, touching discs close in index where settling had interleaved
/// the pour's rows, and a bed in that order is left as it is.
#[test]
fn an_impact_numbers_its_settled_bed_row_by_row() {
    // 1500 discs in a 150 mm box: rows of about 150 discs.
    let text = "preset = \"paper\"\n[bed]\ncount = 1500\n[box]\nwidth_m = 0.15\n[settle]\nsteps_per_contact = 10\nkinetic_energy_per_disc_j = 1e-10\nquiet_time_s = 0.005";
    let scene = Scene::from_toml(text, "wide bed").expect("scene");
    let settled = prepare(&scene, &Default::default(), |_, _| {}).expect("bed").state();
    let renumbered = settled.numbered_by_rows();

    let bits = |d: &DiscSpec| [d.position_m.x, d.position_m.y, d.velocity_m_per_s.x, d.velocity_m_per_s.y, d.angle_rad, d.omega_rad_per_s, d.radius_m, d.mass_kg].map(f64::to_bits);
    let sorted = |bed: &BedState| {
        let mut all: Vec<_> = bed.discs.iter().map(bits).collect();
        all.sort_unstable();
        all
    };
    assert_eq!(sorted(&settled), sorted(&renumbered), "the same discs, bit for bit");
    // Each spring between the same two discs (named by their positions' bits), or the same wall.
    let named = |bed: &BedState| {
        let name = |k: u32| bed.discs.get(k as usize).map_or([u64::MAX, k as u64], |d| [d.position_m.x.to_bits(), d.position_m.y.to_bits()]);
        let mut all: Vec<_> = bed.springs.iter().map(|&(a, b, s)| { let (a, b) = (name(a), name(b)); (a.min(b), a.max(b), s.to_bits()) }).collect();
        all.sort_unstable();
        all
    };
    assert!(settled.springs.len() > 1000, "a settled bed has springs ({})", settled.springs.len());
    assert_eq!(named(&settled), named(&renumbered), "every spring follows its discs");
    assert!(renumbered.springs.iter().all(|&(a, b, _)| a < b), "a bed pair's first disc comes first");

    let row_height_m = 2.0 * scene.bed.radius_m;
    assert!(renumbered.discs.windows(2).all(|w| row_major(w[0].position_m, w[1].position_m, row_height_m).is_le()), "row by row, each by x");
    let (before, after) = (touching_index_spans(&settled), touching_index_spans(&renumbered));
    // (Largest and 99th-percentile index distance of touching discs; rows of 150 discs.)
    assert!(after.0 <= 2 * 150, "touching discs at most two rows apart in index ({after:?})");
    assert!(before.0 > after.0 && before.1 > after.1, "settling had interleaved the pour's rows ({before:?} against {after:?})");
    assert!(renumbered.numbered_by_rows() == renumbered, "a bed in row order stays as it is");

    let impact = Impact::launch(&scene, &settled);
    let launched: Vec<_> = (0..renumbered.discs.len()).map(|i| bits(&impact.world.particles.disc(i))).collect();
    assert_eq!(launched, renumbered.discs.iter().map(bits).collect::<Vec<_>>(), "the impact's world is the renumbered bed");
}
