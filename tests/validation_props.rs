//! Property tests: scene validation and bed-CSV reading never panic, whatever the input.
//!
//! - `Scene::from_toml` on arbitrary strings, on TOML-looking lines, on byte-level edits of
//!   `fixtures/scenes/small.toml`, and on that fixture with random fields set to random values
//!   (special floats: NaN, ±inf, ±0, 1e-300, 1e300, subnormals, f64::MAX; integers; booleans;
//!   strings; arrays of random lengths; tables; removed fields; unknown keys);
//! - the bed-CSV chain of `plunge run --bed FILE.csv` (`bed::csv::read_numbered`, then
//!   `bed::bounds::check`, then `bed::overlap::check`, as `cli::run::load_bed` chains them,
//!   every error also formatted) on random rows of random number texts (huge, tiny, nan, inf,
//!   not numbers, missing and extra fields, repeated rows, comments, blank lines, CRLF,
//!   invalid UTF-8), with the `small.toml` scene and with random finite boxes and steps.
//!
//! Each case must return `Ok` or `Err`; a panic fails the test (proptest shrinks it and
//! prints the smallest input). At most 256 cases a property; failures are not persisted
//! (no `proptest-regressions` files in the tree).

use std::io::Cursor;

use plunge::bed::{bounds, csv, overlap};
use plunge::physics::Wall;
use plunge::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::Config;

const SMALL: &str = include_str!("../fixtures/scenes/small.toml");

fn config(cases: u32) -> Config {
    Config { cases, failure_persistence: None, ..Config::default() }
}

fn small_scene() -> &'static Scene {
    static SCENE: std::sync::OnceLock<Scene> = std::sync::OnceLock::new();
    SCENE.get_or_init(|| Scene::from_toml(SMALL, "small.toml").expect("fixtures/scenes/small.toml validates"))
}

/// Validates `text`; the error (if any) is formatted too, as the command line does.
fn validate(text: &str) {
    match Scene::from_toml(text, "prop") {
        Ok(scene) => {
            // What a valid scene hands on must at least be usable by the CSV chain.
            let _ = scene.walls();
            let _ = scene.pour_height_m();
            let _ = scene.sleep_config();
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

// ---------------------------------------------------------------------------------------
// Scene TOML.

/// Every field of a scene file (see `src/scene/file.rs`), as a path of keys, and a few keys
/// no scene has.
const FIELDS: &[&[&str]] = &[
    &["preset"],
    &["seed"],
    &["bed", "count"],
    &["bed", "diameter_m"],
    &["bed", "density_kg_per_m3"],
    &["projectile", "diameter_m"],
    &["projectile", "density_kg_per_m3"],
    &["projectile", "impact_speed_m_per_s"],
    &["projectile", "impact_x_m"],
    &["projectile", "impact_angle_rad"],
    &["projectile", "start_gap_m"],
    &["projectile", "contact", "normal_stiffness_n_per_m"],
    &["projectile", "contact", "normal_damping_n_s_per_m"],
    &["projectile", "contact", "tangential_stiffness_n_per_m"],
    &["projectile", "contact", "friction_coefficient"],
    &["box", "width_m"],
    &["box", "height_m"],
    &["box", "walls"],
    &["gravity", "acceleration_m_per_s2"],
    &["model", "thickness_m"],
    &["model", "attractive_normal"],
    &["model", "coulomb_limit"],
    &["contact", "bed_bed", "normal_stiffness_n_per_m"],
    &["contact", "bed_bed", "normal_damping_n_s_per_m"],
    &["contact", "bed_bed", "tangential_stiffness_n_per_m"],
    &["contact", "bed_bed", "friction_coefficient"],
    &["contact", "wall", "normal_stiffness_n_per_m"],
    &["contact", "wall", "normal_damping_n_s_per_m"],
    &["contact", "wall", "tangential_stiffness_n_per_m"],
    &["contact", "wall", "friction_coefficient"],
    &["time", "dt_s"],
    &["time", "steps_per_contact"],
    &["time", "allow_unstable_dt"],
    &["time", "skin_m"],
    &["settle", "steps_per_contact"],
    &["settle", "kinetic_energy_per_disc_j"],
    &["settle", "quiet_time_s"],
    &["settle", "max_time_s"],
    &["settle", "protocol"],
    &["settle", "pour_packing_fraction"],
    &["settle", "lattice_jitter"],
    &["stop", "time_cap_s"],
    &["stop", "arrest_velocity_fraction"],
    &["stop", "arrest_window_s"],
    &["stop", "overlap_warning_ratio"],
    &["sleep", "enabled"],
    &["sleep", "speed_m_per_s"],
    &["sleep", "force_ratio"],
    &["sleep", "calm_time_s"],
    // Whole sections, replaced by a value.
    &["bed"],
    &["box"],
    &["contact"],
    &["contact", "wall"],
    &["time"],
    // Unknown keys.
    &["colour"],
    &["bed", "radius_m"],
    &["contact", "projectile_wall"],
];

/// Floats that break careless arithmetic.
const SPECIAL_F64: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    1.0,
    0.5,
    2.0,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    5e-324,
    f64::MIN_POSITIVE,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1e9,
    1e10,
    1e-9,
    1e-12,
    4294967296.0,
    18446744073709551616.0,
];

fn special_f64() -> impl Strategy<Value = f64> {
    prop::sample::select(SPECIAL_F64)
}

/// A float of any magnitude: mantissa × 10^exponent (may round to 0 or overflow to ±inf).
fn scaled_f64() -> impl Strategy<Value = f64> {
    (-10.0..10.0f64, -330i32..320).prop_map(|(m, e)| m * 10f64.powi(e))
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![4 => special_f64(), 3 => scaled_f64(), 1 => any::<f64>()]
}

/// Strings some field expects, and near misses.
const NAMES: [&str; 11] =
    ["paper", "paper-auto", "", "total", "elastic", "bottom", "left", "right", "top", "nan", "1e3"];

fn leaf() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        6 => any_f64().prop_map(toml::Value::Float),
        1 => any::<i64>().prop_map(toml::Value::Integer),
        2 => (-3i64..5000).prop_map(toml::Value::Integer),
        1 => prop::sample::select(&[i64::MIN, i64::MAX, -1, 0, 1, 1 << 32, 1 << 53, 1_000_000_000_000][..])
            .prop_map(toml::Value::Integer),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
        1 => prop::sample::select(&NAMES[..]).prop_map(|s| toml::Value::String(s.to_string())),
        1 => "\\PC{0,12}".prop_map(toml::Value::String),
    ]
}

/// A TOML value: a leaf, or arrays (of random lengths, mixed types) and tables of them.
fn toml_value() -> impl Strategy<Value = toml::Value> {
    leaf().prop_recursive(2, 12, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(toml::Value::Array),
            prop::collection::vec(any_f64(), 0..6)
                .prop_map(|v| toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())),
            prop::collection::vec(prop::sample::select(&["bottom", "left", "right", "top", "Bottom", ""][..]), 0..6)
                .prop_map(|v| toml::Value::Array(v.into_iter().map(|s| toml::Value::String(s.into())).collect())),
            prop::collection::btree_map("[a-z_]{1,8}", inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

#[derive(Clone, Debug)]
enum Edit {
    Set(&'static [&'static str], toml::Value),
    Remove(&'static [&'static str]),
}

fn edit() -> impl Strategy<Value = Edit> {
    let field = prop::sample::select(FIELDS);
    prop_oneof![
        8 => (field.clone(), toml_value()).prop_map(|(path, v)| Edit::Set(path, v)),
        1 => field.prop_map(Edit::Remove),
    ]
}

/// Applies `edit` to `table`, creating intermediate tables (and replacing non-tables) on the
/// way.
fn apply(table: &mut toml::Table, edit: &Edit) {
    let path = match edit {
        Edit::Set(path, _) | Edit::Remove(path) => *path,
    };
    let (last, parents) = path.split_last().expect("non-empty path");
    let mut at = table;
    for key in parents {
        let entry = at.entry(key.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        at = entry.as_table_mut().expect("a table");
    }
    match edit {
        Edit::Set(_, v) => {
            at.insert(last.to_string(), v.clone());
        }
        Edit::Remove(_) => {
            at.remove(*last);
        }
    }
}

/// TOML-looking lines: section headers, `key = value` with plausible keys and odd values.
fn toml_line() -> impl Strategy<Value = String> {
    let key = prop::sample::select(
        &[
            "count",
            "diameter_m",
            "width_m",
            "height_m",
            "dt_s",
            "steps_per_contact",
            "walls",
            "preset",
            "seed",
            "skin_m",
            "acceleration_m_per_s2",
            "x",
        ][..],
    );
    let section = prop::sample::select(
        &[
            "[bed]",
            "[projectile]",
            "[box]",
            "[time]",
            "[stop]",
            "[settle]",
            "[sleep]",
            "[gravity]",
            "[model]",
            "[contact.bed_bed]",
            "[contact.wall]",
            "[projectile.contact]",
            "[[bed]]",
            "[bed",
        ][..],
    );
    let value = "[-+0-9a-z._\"'\\[\\], ]{0,16}";
    prop_oneof![
        1 => section.prop_map(str::to_string),
        4 => (key, value).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => "\\PC{0,20}",
    ]
}

/// `SMALL` with random byte-level edits (replace, insert, delete), kept as text.
fn mutated_small() -> impl Strategy<Value = String> {
    let op = (0usize..SMALL.len(), 0u8..3, any::<u8>());
    prop::collection::vec(op, 1..8).prop_map(|ops| {
        let mut bytes = SMALL.as_bytes().to_vec();
        for (at, kind, byte) in ops {
            let at = at % bytes.len().max(1);
            match kind {
                0 if !bytes.is_empty() => bytes[at] = byte,
                1 => bytes.insert(at, byte),
                _ if !bytes.is_empty() => {
                    bytes.remove(at);
                }
                _ => {}
            }
        }
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn arbitrary_strings_validate_or_are_refused(text in any::<String>()) {
        validate(&text);
    }

    #[test]
    fn toml_looking_lines_validate_or_are_refused(lines in prop::collection::vec(toml_line(), 0..24)) {
        validate(&lines.join("\n"));
    }

    #[test]
    fn byte_edits_of_the_fixture_validate_or_are_refused(text in mutated_small()) {
        validate(&text);
    }

    #[test]
    fn random_field_values_validate_or_are_refused(edits in prop::collection::vec(edit(), 1..8)) {
        let mut table: toml::Table = toml::from_str(SMALL).expect("small.toml is TOML");
        for e in &edits {
            apply(&mut table, e);
        }
        // A table the serializer refuses has no text to validate; the edits' values are all
        // representable, so this does not happen in practice.
        if let Ok(text) = toml::to_string(&table) {
            validate(&text);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bed CSV.

/// Plausible ranges of the columns for `small.toml`: inside its 10 mm × 20 mm box, radii
/// up to 1 mm, slow.
const PLAUSIBLE: [(f64, f64); 6] = [(0.0, 0.01), (0.0, 0.02), (1e-5, 1e-3), (-1.0, 1.0), (-1.0, 1.0), (-10.0, 10.0)];

/// A number's text for `column` (0 x, 1 y, 2 radius, 3 vx, 4 vy, 5 omega): mostly plausible
/// for `small.toml` (inside its 10 mm × 20 mm box, 0.5 mm radii, slow), else wild.
fn field(column: usize) -> impl Strategy<Value = String> {
    let (lo, hi) = PLAUSIBLE[column];
    let wild = prop::sample::select(
        &[
            "nan",
            "NaN",
            "-nan",
            "inf",
            "-inf",
            "+inf",
            "infinity",
            "Infinity",
            "1e309",
            "-1e309",
            "1e-320",
            "5e-324",
            "0",
            "-0",
            "1e300",
            "-1e300",
            "1.7976931348623157e308",
            "",
            " ",
            "abc",
            "1.0.0",
            "--1",
            "1e",
            ".5",
            "5.",
            "+3",
            "0x10",
            "1_000",
            "١",
            "1e99999999999",
            "0.000000000000000000000000000000000000000000000001",
        ][..],
    );
    prop_oneof![
        8 => (lo..=hi).prop_map(|v: f64| v.to_string()),
        1 => (lo..=hi).prop_map(|v: f64| format!("{v:e}")),
        2 => wild.prop_map(str::to_string),
        1 => any_f64().prop_map(|v| v.to_string()),
    ]
}

/// Six fields; if `clean`, all plausible numbers.
fn six_fields(clean: bool) -> BoxedStrategy<Vec<String>> {
    let f = move |column: usize| -> BoxedStrategy<String> {
        if clean {
            let (lo, hi) = PLAUSIBLE[column];
            (lo..=hi).prop_map(|v: f64| v.to_string()).boxed()
        } else {
            field(column).boxed()
        }
    };
    (f(0), f(1), f(2), f(3), f(4), f(5)).prop_map(|(a, b, c, d, e, f)| vec![a, b, c, d, e, f]).boxed()
}

#[derive(Clone, Debug)]
enum Row {
    Disc(Vec<String>),
    /// The previous disc row again (discs exactly on top of each other).
    Repeat,
    Blank,
    Comment,
    Header,
}

/// A row; `clean` rows are plausible discs, repeats, blanks and comments only.
fn row(clean: bool) -> BoxedStrategy<Row> {
    if clean {
        return prop_oneof![
            40 => six_fields(true).prop_map(Row::Disc),
            1 => Just(Row::Repeat),
            1 => Just(Row::Blank),
            1 => Just(Row::Comment),
        ]
        .boxed();
    }
    prop_oneof![
        20 => six_fields(false).prop_map(Row::Disc),
        // Missing or extra fields.
        2 => (six_fields(false), 0usize..6).prop_map(|(f, n)| Row::Disc(f[..n].to_vec())),
        2 => (six_fields(false), prop::collection::vec(field(0), 1..3)).prop_map(|(mut f, extra)| {
            f.extend(extra);
            Row::Disc(f)
        }),
        2 => Just(Row::Repeat),
        1 => Just(Row::Blank),
        1 => Just(Row::Comment),
        1 => Just(Row::Header),
    ]
    .boxed()
}

/// A bed CSV: an optional header, rows, optional CRLF line ends, optional spaces around
/// fields, and rarely a stray byte (possibly not UTF-8). Two thirds of the beds are clean
/// (plausible discs only, few or many, so that they reach the overlap check) or have a few
/// wild rows among clean ones; the others are all wild rows.
fn bed_csv() -> impl Strategy<Value = Vec<u8>> {
    let rows = prop_oneof![
        prop::collection::vec(row(true), 0..80),
        prop::collection::vec(row(true), 0..6),
        (
            prop::collection::vec(row(true), 0..80),
            prop::collection::vec((any::<prop::sample::Index>(), row(false)), 1..4)
        )
            .prop_map(|(mut rows, wild)| {
                for (at, r) in wild {
                    let at = at.index(rows.len() + 1);
                    rows.insert(at, r);
                }
                rows
            }),
        prop::collection::vec(row(false), 0..40),
    ];
    (any::<bool>(), rows, any::<bool>(), any::<bool>(), prop::option::weighted(0.05, (any::<usize>(), any::<u8>())))
        .prop_map(|(header, rows, crlf, spaced, stray)| {
            let end = if crlf { "\r\n" } else { "\n" };
            let sep = if spaced { " , " } else { "," };
            let mut text = String::new();
            if header {
                text.push_str(csv::HEADER);
                text.push_str(end);
            }
            let mut last: Option<String> = None;
            for r in rows {
                let line = match r {
                    Row::Disc(fields) => {
                        let line = fields.join(sep);
                        last = Some(line.clone());
                        line
                    }
                    Row::Repeat => last.clone().unwrap_or_default(),
                    Row::Blank => String::new(),
                    Row::Comment => "# a comment, 1, 2, 3".to_string(),
                    Row::Header => csv::HEADER.to_string(),
                };
                text.push_str(&line);
                text.push_str(end);
            }
            let mut bytes = text.into_bytes();
            if let Some((at, byte)) = stray {
                let at = at % (bytes.len() + 1);
                bytes.insert(at, byte);
            }
            bytes
        })
}

/// The chain of `cli::run::load_bed` for a CSV bed; every error is formatted.
#[allow(clippy::too_many_arguments)]
fn load_csv_bed(bytes: &[u8], density: f64, thickness: f64, width: f64, height: f64, dt: f64, walls: &[Wall]) {
    let (discs, lines) = match csv::read_numbered(Cursor::new(bytes), density, thickness) {
        Ok(read) => read,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    assert_eq!(discs.len(), lines.len(), "one line number per disc");
    if let Err(e) = bounds::check(&discs, width, height, dt, Some(&lines)) {
        let _ = e.to_string();
        return;
    }
    if let Err(e) = overlap::check(&discs, walls, Some(&lines)) {
        let _ = e.to_string();
    }
}

/// [`load_csv_bed`] with the `small.toml` scene's density, thickness, box, step and walls.
fn load_csv_bed_for_small(bytes: &[u8]) {
    let scene = small_scene();
    let c = &scene.container;
    load_csv_bed(
        bytes,
        scene.bed.density_kg_per_m3,
        scene.thickness_m,
        c.width_m,
        c.height_m,
        scene.time.dt_s,
        &scene.walls(),
    );
}

/// A positive finite value spanning many decades around `typical`, or an extreme.
fn positive(typical: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => (-6.0..6.0f64).prop_map(move |e| typical * 10f64.powf(e)),
        1 => prop::sample::select(&[1e-300, 5e-324, f64::MIN_POSITIVE, 1e300, f64::MAX][..]),
    ]
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn bed_csv_with_the_small_scene_is_read_or_refused(bytes in bed_csv()) {
        load_csv_bed_for_small(&bytes);
    }

    #[test]
    fn bed_csv_in_random_boxes_is_read_or_refused(
        bytes in bed_csv(),
        density in positive(1000.0),
        thickness in positive(1e-3),
        width in positive(1e-2),
        height in positive(2e-2),
        dt in positive(1e-7),
        walls in prop::sample::subsequence(vec![0usize, 1, 2], 0..=3),
    ) {
        let all = Wall::open_box(width);
        let walls: Vec<Wall> = walls.into_iter().map(|i| all[i]).collect();
        load_csv_bed(&bytes, density, thickness, width, height, dt, &walls);
    }

    #[test]
    fn arbitrary_bytes_as_a_bed_csv_are_read_or_refused(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        load_csv_bed_for_small(&bytes);
    }
}

#[test]
fn the_generators_reach_every_stage() {
    // The CSV generator is only useful if some beds pass reading and the bounds check (so the
    // overlap check runs); check that on a fixed seed.
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let scene = small_scene();
    let c = &scene.container;
    let mut runner = TestRunner::new_with_rng(config(256), TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]));
    let strategy = bed_csv();
    let (mut refused, mut read, mut in_bounds, mut overlapping) = (0, 0, 0, 0);
    for _ in 0..256 {
        let bytes = strategy.new_tree(&mut runner).expect("a value").current();
        let Ok((discs, lines)) =
            csv::read_numbered(Cursor::new(&bytes), scene.bed.density_kg_per_m3, scene.thickness_m)
        else {
            refused += 1;
            continue;
        };
        read += 1;
        if bounds::check(&discs, c.width_m, c.height_m, scene.time.dt_s, Some(&lines)).is_ok() {
            in_bounds += 1;
            overlapping += usize::from(overlap::check(&discs, &scene.walls(), Some(&lines)).is_err());
        }
    }
    let counts =
        format!("of 256 beds: {refused} refused, {read} read, {in_bounds} within bounds, {overlapping} overlapping");
    assert!(
        refused >= 10 && read >= 10 && in_bounds >= 10 && overlapping >= 5 && in_bounds - overlapping >= 10,
        "{counts}"
    );

    // The structured scene generator: some edited scenes still validate.
    let strategy = prop::collection::vec(edit(), 1..3);
    let mut valid = 0;
    for _ in 0..256 {
        // (each case: 1 or 2 random edits of small.toml)
        let edits = strategy.new_tree(&mut runner).expect("a value").current();
        let mut table: toml::Table = toml::from_str(SMALL).expect("TOML");
        edits.iter().for_each(|e| apply(&mut table, e));
        if toml::to_string(&table).ok().is_some_and(|t| Scene::from_toml(&t, "prop").is_ok()) {
            valid += 1;
        }
    }
    assert!(valid >= 5 && valid <= 250, "{valid} of 256 edited scenes validate");
    eprintln!("{counts}; {valid} of 256 edited scenes validate");
}
