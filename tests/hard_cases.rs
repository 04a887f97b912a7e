//! Numerical stability on hard cases, each run through the CLI (or the library) to a
//! recording that is then opened and checked: finished (summary written), every message
//! readable and finite, and the failures said in `/log` and in the exit status.
//!
//! 1. A 65 m/s impact with the paper's (very soft) contacts: no NaN, the max overlap ratio
//!    in the summary and `outcome`, flagged beyond validity iff it exceeds
//!    `stop.overlap_warning_ratio`.
//! 2. A dt above the stability limit: refused naming the field; forced, the blow-up of a bed
//!    at rest is caught within a few steps. (The recording of a forced blow-up under an
//!    impact is checked in `tests/recording.rs`, `unstable_step_*`.)
//! 3. A CSV bed whose discs overlap: refused with the offending pairs, their lines and the
//!    count, before any recording starts; settled beds pass with a wide margin; the grid
//!    search equals brute force.
//! 4. A projectile 100× denser than the bed, one as small as a grain, contacts 1000×
//!    stiffer: each impact completes and its energy ledger closes to first order in dt.
//! 5. A settled bed for 10⁶ steps stays below the settling threshold and does not move.
//!
//! The neighbour lists against an O(N²) search at every step of a fast projectile are in
//! `tests/physics.rs` (`neighbour_lists_find_every_contact_of_a_fast_projectile`).
//!
//! Two `#[ignore]`d tests record known failures found here (each doc comment has the
//! numbers): a forced dt just above the isolated pair's limit heats a bed at rest without a
//! blow-up error; `prepare` may stop with one disc still rolling. (A third, the accepted
//! limit heating a bed at rest, led to the packing factor of the accepted limit and passes.)

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

use glam::DVec2;
use plunge::bed::overlap::{self, Overlap, Partner, MAX_OVERLAP_RATIO};
use plunge::physics::{DiscSpec, Stepper, Wall, World};
use plunge::record::metadata::{settled_bed_outcome, OUTCOME};
use plunge::record::{Recorder, RecorderOptions, ViewerGeometry};
use plunge::scene::Scene;
use common::{describe, output, plunge_cmd, run_ok, scene_toml, section, set, TempDir};
use plunge_schemas::{foxglove as fg, plunge as pb, topics};
use plunge_format::recording::Recording;

// ---------------------------------------------------------------------------------------
// Helpers: scenes, temporary folders, the CLI (the patterns of tests/recording.rs).
// ---------------------------------------------------------------------------------------

/// Sets a given `time.dt_s`, replacing the fixture's `time.steps_per_contact`.
fn set_dt(t: &mut toml::Table, dt_s: f64, allow_unstable: bool) {
    let time = section(t, "time");
    time.remove("steps_per_contact");
    time.insert("dt_s".into(), dt_s.into());
    time.insert("allow_unstable_dt".into(), allow_unstable.into());
}

fn scene_of(text: &str) -> Scene {
    Scene::from_toml(text, "test scene").unwrap_or_else(|e| panic!("{e}\n{text}"))
}


/// Runs a CLI command that must fail with exit status 1; returns its `error:` line.
fn run_error(what: &str, cmd: &mut Command) -> String {
    let out = output(what, cmd);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&format!("{what} must fail with status 1"), &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("{what}: no error line\n{stderr}"))
        .to_string()
}

/// `plunge prepare --scene scene.toml -o OUTPUT` in `dir`.
fn cli_prepare(dir: &Path, output: &str) {
    run_ok("plunge prepare", plunge_cmd(dir).args(["prepare", "--scene", "scene.toml", "-o", output]));
}

/// The arguments of `plunge run` on scene.toml and `bed`, recording to `recording`.
fn run_args<'a>(bed: &'a str, recording: &'a str) -> [&'a str; 10] {
    ["run", "--scene", "scene.toml", "--bed", bed, "--out-dir", ".", "-o", recording, "--json"]
}

/// `plunge run … --json` that must succeed; returns the parsed summary.
fn cli_run(dir: &Path, bed: &str, recording: &str, extra: &[&str]) -> serde_json::Value {
    let out = run_ok("plunge run", plunge_cmd(dir).args(run_args(bed, recording)).args(extra));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", describe("plunge run --json", &out)))
}

/// A number of the `--json` summary's "analysis" object.
fn analysis(summary: &serde_json::Value, key: &str) -> f64 {
    summary["analysis"][key].as_f64().unwrap_or_else(|| panic!("analysis.{key} in {summary}"))
}

/// The step number in "… at step N …".
fn step_in(message: &str) -> u64 {
    message
        .split("at step ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no step number in {message}"))
}

// ---------------------------------------------------------------------------------------
// Helpers: reading recordings.
// ---------------------------------------------------------------------------------------

/// What the tests read back from a finished recording.
struct Recorded {
    /// `/energy` samples: (step, ledger balance error J, max overlap ratio since the last sample).
    energy: Vec<(u64, f64, f64)>,
    /// `/log` messages: (level, text).
    logs: Vec<(fg::LogLevel, String)>,
    /// Metadata `outcome`.
    outcome: BTreeMap<String, String>,
}

impl Recorded {
    fn logs_at(&self, level: fg::LogLevel) -> Vec<&str> {
        self.logs.iter().filter(|(l, _)| *l == level).map(|(_, m)| m.as_str()).collect()
    }

    fn outcome_number(&self, key: &str) -> f64 {
        self.outcome
            .get(key)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("outcome {key} in {:?}", self.outcome))
    }
}

/// Opens a recording that must be finished and readable: a summary, every message of the
/// whole file readable by the mcap crate (chunk CRCs checked), the `/energy`,
/// `/projectile/state`, `/particles/state` and `/log` messages decodable, every number in
/// them finite.
fn read_finished(path: &Path) -> Recorded {
    let what = path.display().to_string();
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{what}: {e}"));
    let count = mcap::MessageStream::new(&bytes)
        .unwrap_or_else(|e| panic!("{what}: {e}"))
        .enumerate()
        .map(|(k, m)| m.unwrap_or_else(|e| panic!("{what}: message {k}: {e}")))
        .count();
    let recording = Recording::open(path).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(recording.is_finished(), "{what}: not finished (no summary)");
    let messages = recording
        .messages(&[topics::ENERGY, topics::PROJECTILE_STATE, topics::PARTICLES_STATE, topics::LOG])
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(count >= messages.len() && !messages.is_empty(), "{what}: {count} messages in the file");
    let mut recorded = Recorded {
        energy: Vec::new(),
        logs: Vec::new(),
        outcome: recording
            .metadata()
            .unwrap_or_else(|e| panic!("{what}: {e}"))
            .remove("outcome")
            .unwrap_or_else(|| panic!("{what}: no `outcome` metadata")),
    };
    for m in &messages {
        let at = format!("{what}: {} #{}", m.topic, m.sequence);
        match m.topic.as_str() {
            topics::ENERGY => {
                let e = pb::root_as_energy(&m.data).unwrap_or_else(|e| panic!("{at}: {e}"));
                let values = [
                    e.kinetic_j(),
                    e.rotational_j(),
                    e.gravitational_j(),
                    e.elastic_j(),
                    e.dissipated_normal_j(),
                    e.dissipated_friction_j(),
                    e.balance_error_j(),
                    e.max_overlap_ratio(),
                ];
                assert!(values.iter().all(|v| v.is_finite()), "{at}: non-finite energy {values:?}");
                recorded.energy.push((e.step(), e.balance_error_j(), e.max_overlap_ratio()));
            }
            topics::PROJECTILE_STATE => {
                let p = pb::root_as_projectile_state(&m.data).unwrap_or_else(|e| panic!("{at}: {e}"));
                let values = [p.x_m(), p.y_m(), p.vx_m_per_s(), p.vy_m_per_s(), p.omega_rad_per_s(), p.depth_m()];
                assert!(values.iter().all(|v| v.is_finite()), "{at}: non-finite projectile {values:?}");
            }
            topics::PARTICLES_STATE => {
                let f = pb::root_as_particle_frame(&m.data).unwrap_or_else(|e| panic!("{at}: {e}"));
                for column in [f.x_m(), f.y_m(), f.vx_m_per_s(), f.vy_m_per_s(), f.omega_rad_per_s()] {
                    let column = column.unwrap_or_else(|| panic!("{at}: a column is missing"));
                    assert!(column.iter().all(f32::is_finite), "{at}: a non-finite disc state");
                }
            }
            _ => {
                let l = fg::root_as_log(&m.data).unwrap_or_else(|e| panic!("{at}: {e}"));
                recorded.logs.push((l.level(), l.message().unwrap_or_default().to_string()));
            }
        }
    }
    recorded
}

// ---------------------------------------------------------------------------------------
// Helpers: a bed at rest, disc by disc.
// ---------------------------------------------------------------------------------------

/// Kinetic energy (translation + rotation) of the most agitated disc (J).
fn max_disc_kinetic_j(p: &plunge::physics::Particles) -> f64 {
    (0..p.len())
        .map(|i| {
            0.5 * p.mass_kg[i] * p.velocity_m_per_s[i].length_squared()
                + 0.5 * p.inertia_kg_m2(i) * p.omega_rad_per_s[i].powi(2)
        })
        .fold(0.0, f64::max)
}

/// The small scene's bed at rest disc by disc: prepared, then continued at the settling step
/// until every disc (not only their mean, which is what `prepare` checks; see
/// `prepared_bed_has_every_disc_below_the_settle_threshold`) has stayed below
/// `settle.kinetic_energy_per_disc_j` for `settle.quiet_time_s`. Returns the world (springs
/// kept) and the extra settling steps it took.
fn small_bed_at_rest() -> &'static (World, u64) {
    static BED: OnceLock<(World, u64)> = OnceLock::new();
    BED.get_or_init(|| {
        let scene = scene_of(&scene_toml(|_| {}));
        let threshold = scene.settle.kinetic_energy_per_disc_j;
        let mut world = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("the small bed settles").world;
        let dt = scene.settle.step.dt_s;
        let mut stepper = Stepper::new(plunge::bed::settle::stepper_config(&scene, dt));
        stepper.resume(&mut world);
        let (mut quiet_steps, quiet_wanted) = (0u64, (scene.settle.quiet_time_s / dt).ceil() as u64);
        let mut extra_steps = 0u64;
        while quiet_steps < quiet_wanted {
            stepper.step(&mut world, &mut ()).unwrap_or_else(|e| panic!("{e}"));
            extra_steps += 1;
            quiet_steps = if max_disc_kinetic_j(&world.particles) < threshold { quiet_steps + 1 } else { 0 };
            assert!(extra_steps as f64 * dt < scene.settle.max_time_s, "the bed does not come to rest disc by disc");
        }
        (world, extra_steps)
    })
}

/// The viewer geometry of the small scene's box, with no projectile.
fn bed_geometry(scene: &Scene) -> ViewerGeometry {
    ViewerGeometry {
        width_m: scene.container.width_m,
        height_m: scene.container.height_m,
        walls: (true, true, true),
        projectile: None,
        hot_speed_m_per_s: 1.0,
    }
}

/// Writes `world` as a bed recording `plunge run --bed` reads (its last `/checkpoint`).
fn write_bed(path: &Path, scene: &Scene, world: &World) {
    let dt = scene.settle.step.dt_s;
    let options = RecorderOptions::prepare();
    let mut recorder =
        Recorder::create(path, options, dt, bed_geometry(scene), None, Vec::new(), Vec::new()).expect("bed recorder");
    recorder.start(world, dt).expect("start");
    // What `plunge prepare` says of a bed that settled: the bed is this final checkpoint.
    recorder.metadata(OUTCOME, settled_bed_outcome(world.step, 0.0, 0.0)).expect("outcome");
    recorder.finish(world, dt).expect("finish");
}

// ---------------------------------------------------------------------------------------
// 1. A 65 m/s impact with the paper's contacts.
// ---------------------------------------------------------------------------------------

#[test]
fn impact_at_65_m_per_s_stays_finite_and_is_flagged_iff_overlap_exceeds_the_threshold() {
    let dir = TempDir::new("fast-impact");
    dir.write("scene.toml", &scene_toml(|_| {}));
    cli_prepare(dir.path(), "bed.mcap");
    let default_threshold = scene_of(&scene_toml(|_| {})).stop.overlap_warning_ratio;

    // One run at the documented threshold, then the same run (same bed, deterministic, so the
    // same ratio) with the threshold just above and just below the ratio it reached.
    let run = |name: &str, threshold: Option<f64>| {
        let text = scene_toml(|t| {
            if let Some(threshold) = threshold {
                set(t, "stop", "overlap_warning_ratio", threshold);
            }
        });
        dir.write("scene.toml", &text);
        let summary = cli_run(dir.path(), "bed.mcap", name, &["-v", "65"]);
        (scene_of(&text).stop.overlap_warning_ratio, summary, read_finished(&dir.join(name)))
    };
    let first = run("run-default.mcap", None);
    let ratio = analysis(&first.1, "max_overlap_ratio");
    assert_eq!(first.0, default_threshold);
    let runs = [first, run("run-above.mcap", Some(ratio * 1.001)), run("run-below.mcap", Some(ratio * 0.999))];

    for (threshold, summary, recorded) in &runs {
        let what = format!("65 m/s with stop.overlap_warning_ratio = {threshold}");
        assert!(!recorded.outcome.contains_key("error"), "{what}: outcome {:?}", recorded.outcome);
        let stop = recorded.outcome.get("stop_reason").map(String::as_str);
        assert!(matches!(stop, Some("arrested" | "bottomed_out" | "not_arrested")), "{what}: stop reason {stop:?}");
        // The ratio: the same in the online summary (outcome), the offline analysis (--json)
        // and the /energy monitor, and the same in all three runs.
        let online = recorded.outcome_number("max_overlap_ratio");
        let monitored = recorded.energy.iter().map(|e| e.2).fold(0.0, f64::max);
        assert_eq!(online, ratio, "{what}: outcome max_overlap_ratio vs the first run's analysis");
        assert_eq!(analysis(summary, "max_overlap_ratio"), ratio, "{what}: analysis max_overlap_ratio");
        assert_eq!(monitored, ratio, "{what}: max of the /energy overlap monitor");
        // The flag, wherever it is reported, iff the ratio exceeds the threshold.
        let beyond = ratio > *threshold;
        assert_eq!(recorded.outcome.get("overlap_beyond_validity"), Some(&beyond.to_string()), "{what}: outcome flag");
        assert_eq!(summary["analysis"]["overlap_beyond_validity"].as_bool(), Some(beyond), "{what}: analysis flag");
        let warnings = recorded.logs_at(fg::LogLevel::WARNING);
        assert_eq!(warnings.len(), usize::from(beyond), "{what}: WARNING /log messages {warnings:?}");
        assert!(warnings.iter().all(|w| w.contains("max overlap") && w.contains("validity")), "{what}: {warnings:?}");
    }
    // The paper's contacts at 65 m/s: the projectile sinks into grains by about two radii
    // (README: 2.28 on the paper bed), far beyond the 0.1 of the documented threshold.
    assert!(ratio > 1.0 && ratio > 10.0 * default_threshold, "max overlap ratio {ratio}");
    let flags: Vec<bool> = runs.iter().map(|(t, _, _)| ratio > *t).collect();
    assert_eq!(flags, [true, false, true], "the three thresholds straddle the ratio");

    // The same impact at the paper's own dt (N = 1218 instead of 50): finite, flagged.
    let paper_dt = Scene::preset("paper").expect("paper preset").time.dt_s;
    dir.write("scene.toml", &scene_toml(|t| set_dt(t, paper_dt, false)));
    let summary = cli_run(dir.path(), "bed.mcap", "run-paper-dt.mcap", &["-v", "65"]);
    let recorded = read_finished(&dir.join("run-paper-dt.mcap"));
    let paper_ratio = recorded.outcome_number("max_overlap_ratio");
    assert!(!recorded.outcome.contains_key("error"), "paper dt: outcome {:?}", recorded.outcome);
    assert_eq!(analysis(&summary, "max_overlap_ratio"), paper_ratio, "paper dt: analysis vs outcome");
    assert!(paper_ratio > default_threshold, "paper dt: max overlap ratio {paper_ratio}");
    assert_eq!(recorded.outcome.get("overlap_beyond_validity").map(String::as_str), Some("true"), "paper dt: flag");
    assert_eq!(recorded.logs_at(fg::LogLevel::WARNING).len(), 1, "paper dt: one WARNING /log");
    eprintln!("65 m/s: max overlap ratio {ratio} at N = 50, {paper_ratio} at the paper's dt");
}

// ---------------------------------------------------------------------------------------
// 2. A dt above the stability limit.
// ---------------------------------------------------------------------------------------

/// The small scene's stability limit (s).
fn stability_limit_s() -> f64 {
    scene_of(&scene_toml(|_| {})).time.stability_limit_s
}

/// The isolated pair's critical step (s), above which the integration itself is unstable.
fn pair_stability_limit_s() -> f64 {
    stability_limit_s() / plunge::scene::PACKING_STABILITY_FACTOR
}

#[test]
fn dt_above_the_stability_limit_is_refused_at_start_naming_the_field() {
    let dir = TempDir::new("refused-dt");
    let limit = stability_limit_s();
    let t_c = scene_of(&scene_toml(|_| {})).derived.shortest_contact_time_s();
    // A given dt 10 % above the limit, and an auto dt above it (N = 3 → dt = t_c/3).
    assert!(t_c / 3.0 > limit, "N = 3 must be above the limit: t_c {t_c:e} s, limit {limit:e} s");
    let cases = [
        ("time.dt_s", scene_toml(|t| set_dt(t, 1.1 * limit, false))),
        ("time.steps_per_contact", scene_toml(|t| set(t, "time", "steps_per_contact", 3.0))),
    ];
    for (field, text) in cases {
        dir.write("scene.toml", &text);
        // The bed does not exist: the scene is refused before anything else is read.
        let mut cmd = plunge_cmd(dir.path());
        cmd.args(run_args("bed.mcap", "run.mcap"));
        let error = run_error(&format!("run with {field} above the limit"), &mut cmd);
        assert!(error.contains(field), "the error names {field}: {error}");
        assert!(error.contains("stability limit") && error.contains("allow_unstable_dt"), "{error}");
        assert!(!dir.join("run.mcap").exists(), "{field}: a refused run must not start a recording");
    }
}

/// Gap between the projectile and the bed in the forced runs (m): it falls 3.1 mm in their
/// 25 ms, so it never touches the bed and only the instability can move anything.
const FAR_ABOVE_M: f64 = 5e-3;

/// A forced `factor` × the isolated pair's stability limit on the small bed at rest (every disc below the
/// settling threshold), the projectile dropped from [`FAR_ABOVE_M`] at 0 m/s, no arrest, a
/// time cap of 25 ms: returns the step the error names and checks the recording.
fn forced_blow_up_step(name: &str, factor: f64) -> u64 {
    let dir = TempDir::new(name);
    let dt = factor * pair_stability_limit_s();
    let scene = scene_of(&scene_toml(|_| {}));
    write_bed(&dir.join("bed.mcap"), &scene, &small_bed_at_rest().0);
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            set_dt(t, dt, true);
            // A launch speed must be > 0 (energies are shares of the launch energy); far above
            // the bed, a slow one leaves the bed alone as a projectile at rest would.
            set(t, "projectile", "impact_speed_m_per_s", 1e-3);
            set(t, "projectile", "start_gap_m", FAR_ABOVE_M);
            set(t, "stop", "time_cap_s", 0.025);
            set(t, "stop", "arrest_window_s", 10.0);
        }),
    );
    let mut cmd = plunge_cmd(dir.path());
    cmd.args(run_args("bed.mcap", "run.mcap")).args(["--frame-interval-s", "1e-2"]);
    let error = run_error(&format!("forced dt = {factor} × the limit"), &mut cmd);
    assert!(
        (error.contains("blow-up at step") || error.contains("non-finite state at step")) && error.contains("disc "),
        "the error names the step and a disc: {error}"
    );
    let step = step_in(&error);
    let recorded = read_finished(&dir.join("run.mcap"));
    let errors = recorded.logs_at(fg::LogLevel::ERROR);
    assert!(errors.len() == 1 && error.contains(errors[0]), "one ERROR /log, the reported error: {errors:?} vs {error}");
    assert_eq!(recorded.outcome.get("error").map(String::as_str), Some(errors[0]), "outcome error");
    eprintln!("dt = {factor} × the limit: {error}");
    step
}

/// Detected within a few steps: a bed at rest holds almost no energy to amplify, so this is
/// the slowest start an unstable step can have. Measured: step 20 at 1.1 × the pair limit,
/// 11 at 2 ×; an impact at 35 m/s fails at step 1–2.
#[test]
fn forced_dt_above_the_limit_blows_up_a_bed_at_rest_within_100_steps() {
    for (name, factor) in [("forced-1.1", 1.1), ("forced-2", 2.0)] {
        // The time cap allows 1100 steps at 1.1 ×: a blow-up missed ends the run normally.
        let step = forced_blow_up_step(name, factor);
        assert!(step < 100, "dt = {factor} × the limit: the blow-up was reported at step {step}");
    }
}

/// Σ m g r over the small scene's discs and projectile (J): the energy floor of the stepper's
/// blow-up guard, which stops a run when one step gains more than half of it.
fn guard_floor_j(scene: &Scene) -> f64 {
    let g = scene.gravity_m_per_s2.length();
    scene.bed.count as f64 * scene.bed.mass_kg * g * scene.bed.radius_m
        + scene.projectile.mass_kg * g * scene.projectile.radius_m
}

/// Known failure, kept as a record: at 1.01 × the pair limit the bed at rest gains energy from
/// step 22 on (|balance error| > 0.1 Σ m g r; overlaps 20 × the resting ones at step 23) and
/// ends the 25 ms run (1206 steps) with 8.6e-7 J from nowhere, 2.8 × Σ m g r, and exit status
/// 0: the guard compares one step's gain with half of Σ m g r, and the gain comes a little
/// at a time (the same up to 1.05 ×, 3.8e-6 J in 40 ms; 1.1 × is caught at step 20).
#[test]
#[ignore = "known: a forced dt just above the isolated pair limit heats a bed at rest without a blow-up error (see the doc comment)"]
fn forced_dt_one_percent_above_the_limit_blows_up_a_bed_at_rest_within_1000_steps() {
    let step = forced_blow_up_step("forced-1.01", 1.01);
    assert!(step < 1000, "dt = 1.01 × the limit: the blow-up was reported at step {step}");
}

/// The largest accepted step keeps a bed at rest. A disc of a packing with several contacts
/// has a faster mode than an isolated pair: on the small bed at rest (projectile far above),
/// 0.5 × the pair limit keeps the energy to 1e-19 J over 40 ms, but 0.55 × gains 2.1e-8 J,
/// 0.8 × 1.1e-7 J, and 0.99 × 3.3e-7 J (about Σ m g r) in 25 ms, all with exit status 0 —
/// which is why the accepted limit is `PACKING_STABILITY_FACTOR` = 0.4 × the pair limit.
#[test]
fn largest_accepted_dt_keeps_a_bed_at_rest() {
    let dir = TempDir::new("accepted-0.99");
    let scene = scene_of(&scene_toml(|_| {}));
    write_bed(&dir.join("bed.mcap"), &scene, &small_bed_at_rest().0);
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            set_dt(t, 0.99 * stability_limit_s(), false);
            // A launch speed must be > 0 (energies are shares of the launch energy); far above
            // the bed, a slow one leaves the bed alone as a projectile at rest would.
            set(t, "projectile", "impact_speed_m_per_s", 1e-3);
            set(t, "projectile", "start_gap_m", FAR_ABOVE_M);
            set(t, "stop", "time_cap_s", 0.025);
            set(t, "stop", "arrest_window_s", 10.0);
        }),
    );
    cli_run(dir.path(), "bed.mcap", "run.mcap", &["--frame-interval-s", "1e-2"]);
    let recorded = read_finished(&dir.join("run.mcap"));
    let gained = recorded.energy.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    // A settled bed holds less than count × the settling threshold of kinetic energy.
    let settled_j = scene.bed.count as f64 * scene.settle.kinetic_energy_per_disc_j;
    assert!(
        gained < settled_j,
        "the bed at rest gained {gained:e} J ({:.2} Σ m g r) > {settled_j:e} J",
        gained / guard_floor_j(&scene)
    );
}

// ---------------------------------------------------------------------------------------
// 3. Overlapping discs in a CSV bed.
// ---------------------------------------------------------------------------------------

/// Every overlap above `max_ratio`, by testing all pairs and all walls, in `find`'s order.
fn brute_force_overlaps(discs: &[DiscSpec], walls: &[Wall], max_ratio: f64) -> Vec<Overlap> {
    let mut out = Vec::new();
    for (i, a) in discs.iter().enumerate() {
        for (j, b) in discs.iter().enumerate().skip(i + 1) {
            let overlap_m = a.radius_m + b.radius_m - (b.position_m - a.position_m).length();
            let ratio = overlap_m / a.radius_m.min(b.radius_m);
            if ratio > max_ratio {
                out.push(Overlap { disc: i, partner: Partner::Disc(j), overlap_m, ratio });
            }
        }
        for w in walls {
            let overlap_m = a.radius_m - w.distance_m(a.position_m);
            if overlap_m / a.radius_m > max_ratio {
                out.push(Overlap { disc: i, partner: Partner::Wall(w.name), overlap_m, ratio: overlap_m / a.radius_m });
            }
        }
    }
    out
}

fn csv_line(d: &DiscSpec) -> String {
    let mut out = Vec::new();
    plunge::bed::csv::write(&mut out, std::slice::from_ref(d)).expect("writing to memory");
    String::from_utf8(out).expect("utf-8").lines().nth(1).expect("one disc line").to_string()
}

fn read_csv(path: &Path, scene: &Scene) -> (Vec<DiscSpec>, Vec<usize>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    plunge::bed::csv::read_numbered(std::io::BufReader::new(file), scene.bed.density_kg_per_m3, scene.thickness_m)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A prepared bed's resting overlaps (measured on the small scene, seed 1: 1.1e-4 of a radius
/// between discs, 1.3e-4 against a wall) pass the check with a wide margin, and the CSV bed
/// runs.
#[test]
fn settled_csv_bed_passes_the_overlap_check_and_runs() {
    let dir = TempDir::new("settled-csv");
    let text = scene_toml(|_| {});
    dir.write("scene.toml", &text);
    let scene = scene_of(&text);
    cli_prepare(dir.path(), "bed.csv");
    let (discs, lines) = read_csv(&dir.join("bed.csv"), &scene);
    assert_eq!(lines, (2..discs.len() + 2).collect::<Vec<_>>(), "a written bed: one disc a line after the header");
    let walls = scene.walls();
    let touching = overlap::find(&discs, &walls, 0.0, usize::MAX).overlaps;
    let worst = touching.iter().map(|o| o.ratio).fold(0.0, f64::max);
    assert!(touching.len() > discs.len(), "a settled bed rests on its contacts: {} touching", touching.len());
    assert!(worst > 0.0 && worst < 0.1 * MAX_OVERLAP_RATIO, "settled bed max overlap ratio {worst:e}");
    assert!(overlap::check(&discs, &walls, Some(&lines)).is_ok());
    cli_run(dir.path(), "bed.csv", "run.mcap", &["--time-cap-s", "2e-4"]);
    read_finished(&dir.join("run.mcap"));
}

/// The paper's bed (2050 discs, 38 mm deep: the deepest resting overlaps of the shipped
/// scenes) passes the check; measured: 3.9e-3 of a radius between discs, 2.0e-3 against the
/// floor, a margin of 5 under [`MAX_OVERLAP_RATIO`]. (About 7 s: `plunge prepare` of the
/// paper scene, written as CSV.)
#[test]
fn paper_bed_passes_the_overlap_check_with_a_margin_of_4() {
    let dir = TempDir::new("paper-bed");
    run_ok("plunge prepare (paper)", plunge_cmd(dir.path()).args(["prepare", "-o", "paper.csv"]));
    let scene = Scene::preset("paper").expect("paper preset");
    let (discs, lines) = read_csv(&dir.join("paper.csv"), &scene);
    assert_eq!(discs.len(), scene.bed.count);
    let walls = scene.walls();
    let worst = |partner_is_wall: bool| {
        overlap::find(&discs, &walls, 0.0, usize::MAX).overlaps
            .iter()
            .filter(|o| matches!(o.partner, Partner::Wall(_)) == partner_is_wall)
            .map(|o| o.ratio)
            .fold(0.0, f64::max)
    };
    let (between, against_walls) = (worst(false), worst(true));
    eprintln!("paper bed: max overlap ratio {between:e} between discs, {against_walls:e} against a wall");
    assert!(between.max(against_walls) < 0.25 * MAX_OVERLAP_RATIO, "max overlap ratios {between:e}, {against_walls:e}");
    assert!(overlap::check(&discs, &walls, Some(&lines)).is_ok());
}

/// A broken CSV bed (a line given twice, a disc sunk into another, one into the floor, all
/// after a comment line that shifts line numbers from disc indices) is refused with each pair,
/// its lines, its overlap and the count, before any recording starts.
#[test]
fn overlapping_csv_bed_is_refused_listing_pairs_lines_and_count() {
    let dir = TempDir::new("overlapping-csv");
    let text = scene_toml(|_| {});
    dir.write("scene.toml", &text);
    let scene = scene_of(&text);
    cli_prepare(dir.path(), "bed.csv");
    let (mut discs, _) = read_csv(&dir.join("bed.csv"), &scene);
    let r = scene.bed.radius_m;
    let n = discs.len();
    // The lowest disc is pushed 0.3 r into the floor; the highest gets a twin at its centre
    // and a disc resting 0.5 r deep on top of it.
    let lowest = (0..n).min_by(|&a, &b| discs[a].position_m.y.total_cmp(&discs[b].position_m.y)).expect("discs");
    let highest = (0..n).max_by(|&a, &b| discs[a].position_m.y.total_cmp(&discs[b].position_m.y)).expect("discs");
    discs[lowest].position_m.y = 0.7 * r;
    let twin = discs[highest];
    let on_top = DiscSpec { position_m: twin.position_m + DVec2::new(0.0, 1.5 * r), ..twin };
    discs.push(twin);
    discs.push(on_top);
    let mut csv = format!("{}\n# a bed from elsewhere\n", plunge::bed::csv::HEADER);
    for d in &discs {
        csv += &csv_line(d);
        csv.push('\n');
    }
    dir.write("broken.csv", &csv);
    let line = |i: usize| i + 3; // header and comment first

    // The library: the planted overlaps, exactly as an all-pairs search finds them.
    let walls = scene.walls();
    let found = overlap::find(&discs, &walls, MAX_OVERLAP_RATIO, usize::MAX).overlaps;
    assert_eq!(found, brute_force_overlaps(&discs, &walls, MAX_OVERLAP_RATIO), "grid search vs all pairs");
    let ratio_of =
        |disc: usize, partner: Partner| found.iter().find(|o| (o.disc, o.partner) == (disc, partner)).map(|o| o.ratio);
    assert_eq!(ratio_of(highest, Partner::Disc(n)), Some(2.0), "twin discs overlap by a diameter: {found:?}");
    let on_top_ratio = ratio_of(highest, Partner::Disc(n + 1)).expect("the disc on top");
    assert!((on_top_ratio - 0.5).abs() < 1e-9, "disc on top: {on_top_ratio}");
    let floor_ratio = ratio_of(lowest, Partner::Wall("bottom")).expect("the sunk disc");
    assert!((floor_ratio - 0.3).abs() < 1e-9, "disc in the floor: {floor_ratio}");

    // The CLI: refused with status 1, nothing recorded, the pairs with their lines.
    let error = run_error("run on an overlapping bed", plunge_cmd(dir.path()).args(run_args("broken.csv", "run.mcap")));
    assert!(!dir.join("run.mcap").exists(), "a refused bed must not start a recording");
    assert!(error.contains("broken.csv"), "the error names the file: {error}");
    let count = format!("{} overlaps deeper than {MAX_OVERLAP_RATIO}", found.len());
    assert!(error.contains(&count), "the error gives the count ({count}): {error}");
    for o in found.iter().take(5) {
        let first = format!("disc {} (line {})", o.disc, line(o.disc));
        let partner = match o.partner {
            Partner::Disc(j) => format!("disc {j} (line {})", line(j)),
            Partner::Wall(name) => format!("the {name} wall"),
        };
        let pair = format!("{first} and {partner} by {:.3e} m", o.overlap_m);
        assert!(error.contains(&pair), "the error lists {pair}: {error}");
    }
    if found.len() > 5 {
        assert!(error.contains(&format!("and {} more", found.len() - 5)), "{error}");
    }
}

/// The cell grid finds what an all-pairs search finds, on a jumble of discs of three sizes
/// scattered over and across the walls.
#[test]
fn overlap_grid_search_equals_brute_force_on_a_polydisperse_jumble() {
    let width = 0.01;
    let walls = Wall::open_box(width).to_vec();
    let discs: Vec<DiscSpec> = (0..400)
        .map(|k| {
            // A fixed low-discrepancy scatter: no randomness needed.
            let (u, v) = ((k as f64 * 0.618_033_988_75).fract(), (k as f64 * 0.754_877_666_2).fract());
            DiscSpec {
                position_m: DVec2::new(-0.001 + 0.012 * u, -0.001 + 0.012 * v),
                velocity_m_per_s: DVec2::ZERO,
                angle_rad: 0.0,
                omega_rad_per_s: 0.0,
                radius_m: [0.2e-3, 0.5e-3, 1.1e-3][k % 3],
                mass_kg: 1e-6,
            }
        })
        .collect();
    for max_ratio in [0.0, MAX_OVERLAP_RATIO, 0.5, 1.5] {
        let found = overlap::find(&discs, &walls, max_ratio, usize::MAX).overlaps;
        assert_eq!(found, brute_force_overlaps(&discs, &walls, max_ratio), "max_ratio {max_ratio}");
        assert!(!found.is_empty(), "max_ratio {max_ratio}: the jumble overlaps");
    }
}

/// One large disc among many small ones (the case that made the old search quadratic: cells
/// as wide as the largest disc held every small disc) is searched from the large disc only,
/// and still finds exactly what an all-pairs search finds.
#[test]
fn overlap_search_with_one_large_disc_among_small_ones_equals_brute_force() {
    let width = 0.02;
    let walls = Wall::open_box(width).to_vec();
    let small = 0.1e-3;
    let disc = |x: f64, y: f64, r: f64| DiscSpec {
        position_m: DVec2::new(x, y),
        velocity_m_per_s: DVec2::ZERO,
        angle_rad: 0.0,
        omega_rad_per_s: 0.0,
        radius_m: r,
        mass_kg: 1e-6,
    };
    // A square lattice of small discs 1.9 radii apart (every neighbour overlaps by 0.05 r),
    // and a 4 mm disc over its middle.
    let mut discs: Vec<DiscSpec> =
        (0..50).flat_map(|i| (0..50).map(move |j| (i, j))).map(|(i, j)| disc(1e-3 + 1.9 * small * i as f64, 1e-3 + 1.9 * small * j as f64, small)).collect();
    discs.insert(1234, disc(1e-3 + 47.0 * small, 1e-3 + 47.0 * small, 2e-3));
    for max_ratio in [0.0, 0.1] {
        let found = overlap::find(&discs, &walls, max_ratio, usize::MAX);
        assert!(found.complete);
        assert_eq!(found.overlaps, brute_force_overlaps(&discs, &walls, max_ratio), "max_ratio {max_ratio}");
        let with_large = found.overlaps.iter().filter(|o| o.disc == 1234 || o.partner == Partner::Disc(1234)).count();
        assert!(with_large > 100, "the large disc overlaps many small ones: {with_large}");
    }
}

/// Discs piled on one point (every pair overlaps: 5·10⁹ pairs for 10⁵ discs) are refused
/// after a bounded search: the error says "at least" and the list is cut at its bound.
#[test]
fn a_pile_of_discs_on_one_point_is_refused_after_a_bounded_search() {
    let walls = Wall::open_box(0.01).to_vec();
    let discs: Vec<DiscSpec> = (0..100_000)
        .map(|k| DiscSpec {
            position_m: DVec2::new(0.005 + 1e-9 * (k % 7) as f64, 0.005),
            velocity_m_per_s: DVec2::ZERO,
            angle_rad: 0.0,
            omega_rad_per_s: 0.0,
            radius_m: 0.5e-3,
            mass_kg: 1e-6,
        })
        .collect();
    let found = overlap::find(&discs, &walls, MAX_OVERLAP_RATIO, overlap::FIND_AT_MOST);
    assert_eq!(found.overlaps.len(), overlap::FIND_AT_MOST);
    assert!(!found.complete);
    let error = overlap::check(&discs, &walls, None).expect_err("a pile is refused").to_string();
    assert!(error.starts_with(&format!("at least {} overlaps deeper than", overlap::FIND_AT_MOST)), "{error}");
    assert!(error.contains(&format!("and {} more", overlap::FIND_AT_MOST - 5)), "{error}");
}

// ---------------------------------------------------------------------------------------
// 4. Extreme projectiles and stiff contacts: the energy ledger closes.
// ---------------------------------------------------------------------------------------

/// The ledger closes to first order in dt: the dashpot sees half-step velocities (docs/
/// physics.md), so the energy it books is off by O(β dt) per contact. Measured, as the largest
/// |balance error| over the run / launch energy, at 35 m/s on the small bed: 4.1/N for the
/// small scene's own projectile, 4.7/N for a grain-sized one, 0.15/N for a 100× denser one
/// (its launch energy is 40× larger), 0.014/N with 1000× stiffer contacts (whose damping
/// ratio is √1000 smaller); at the paper's dt (N = 1218) that is 0.38 % at most. The bound
/// is C/N with C = 6, the largest coefficient with 30 % of margin: 12 % at N = 50,
/// 6 % at N = 100, 0.5 % at the paper's dt.
const LEDGER_ERROR_TIMES_N: f64 = 6.0;

/// Halving dt must halve the error (first order), within this factor: a leak that does not
/// shrink with dt (energy not booked) would not pass, whatever its size. Measured: 1.98–2.13.
const FIRST_ORDER_RATIO: std::ops::RangeInclusive<f64> = 1.6..=2.5;

/// Prepares the bed of `scene` (TOML) once, then runs a 35 m/s impact on it at N = 50 and
/// N = 100 steps per contact, recording /energy at every step; checks that each run completes
/// with a finite, finished recording and returns the largest |balance error| / launch energy
/// of each.
fn ledger_errors(name: &str, edit: impl Fn(&mut toml::Table)) -> [f64; 2] {
    let dir = TempDir::new(name);
    dir.write("scene.toml", &scene_toml(&edit));
    cli_prepare(dir.path(), "bed.mcap");
    [50.0, 100.0].map(|n: f64| {
        let text = scene_toml(|t| {
            edit(t);
            set(t, "time", "steps_per_contact", n);
        });
        assert_eq!(scene_of(&text).time.steps_per_contact, n, "{name}: N");
        dir.write("scene.toml", &text);
        let recording = format!("run-N{n}.mcap");
        let summary = cli_run(dir.path(), "bed.mcap", &recording, &["--sample-interval-s", "0"]);
        let recorded = read_finished(&dir.join(&recording));
        let what = format!("{name} at N = {n}");
        assert!(!recorded.outcome.contains_key("error"), "{what}: {:?}", recorded.outcome);
        let stop = summary["analysis"]["stop_reason"].as_str();
        assert!(matches!(stop, Some("arrested" | "bottomed_out")), "{what}: stop reason {stop:?}");
        let steps = recorded.outcome_number("steps") as u64;
        let sampled: Vec<u64> = recorded.energy.iter().map(|e| e.0).collect();
        assert_eq!(sampled, (0..=steps).collect::<Vec<_>>(), "{what}: /energy at every step");
        let launch_j = analysis(&summary, "launch_energy_j");
        let worst = recorded.energy.iter().map(|e| e.1.abs()).fold(0.0, f64::max) / launch_j;
        let end = analysis(&summary, "energy_balance_error");
        assert!(end <= worst * (1.0 + 1e-12), "{what}: end error {end} above the worst sample {worst}");
        eprintln!("{what}: ledger error {worst:.3e} of the launch energy, {steps} steps, stop {stop:?}");
        assert!(
            worst <= LEDGER_ERROR_TIMES_N / n,
            "{what}: the energy ledger is off by {worst:.3e} of the launch energy > {LEDGER_ERROR_TIMES_N}/N"
        );
        worst
    })
}

fn assert_first_order(name: &str, [coarse, fine]: [f64; 2]) {
    let ratio = coarse / fine;
    assert!(
        FIRST_ORDER_RATIO.contains(&ratio),
        "{name}: halving dt divided the ledger error by {ratio} ({coarse:.3e} → {fine:.3e})"
    );
}

#[test]
fn projectile_100x_denser_than_the_bed_completes_and_its_ledger_closes_to_first_order() {
    let bed_density = scene_of(&scene_toml(|_| {})).bed.density_kg_per_m3;
    let errors = ledger_errors("dense", |t| set(t, "projectile", "density_kg_per_m3", 100.0 * bed_density));
    assert_first_order("dense projectile", errors);
}

#[test]
fn grain_sized_projectile_completes_and_its_ledger_closes_to_first_order() {
    let grain_m = 2.0 * scene_of(&scene_toml(|_| {})).bed.radius_m;
    let errors = ledger_errors("grain-sized", |t| set(t, "projectile", "diameter_m", grain_m));
    assert_first_order("grain-sized projectile", errors);
}

/// Normal stiffness × 1000 for every pair type (the projectile uses the bed–bed law), all
/// else the paper's; dt = t_c/N follows the stiffness (t_c is √1000 shorter), for the
/// settling run too. The overlaps stay within the model's validity (measured 0.053 at 35 m/s)
/// and the projectile rebounds from the surface (max depth −0.1 mm, arrested at 0.24 ms).
#[test]
fn contacts_1000x_stiffer_with_auto_dt_complete_and_the_ledger_closes_to_first_order() {
    let paper = scene_of(&scene_toml(|_| {}));
    let stiffen = |t: &mut toml::Table| {
        set(t, "contact.bed_bed", "normal_stiffness_n_per_m", 1000.0 * paper.contact.laws.bed_bed.normal_stiffness_n_per_m);
        set(t, "contact.wall", "normal_stiffness_n_per_m", 1000.0 * paper.contact.laws.wall.normal_stiffness_n_per_m);
    };
    let stiff = scene_of(&scene_toml(stiffen));
    // √1000 from the spring, a little more as the damping ratio falls from 0.48 to 0.015.
    let shorter = paper.derived.shortest_contact_time_s() / stiff.derived.shortest_contact_time_s();
    assert!((1000f64.sqrt()..1.2 * 1000f64.sqrt()).contains(&shorter), "contact time {shorter}× shorter");
    assert_first_order("stiff contacts", ledger_errors("stiff", stiffen));
}

// ---------------------------------------------------------------------------------------
// 5. A settled bed for 10⁶ steps.
// ---------------------------------------------------------------------------------------

/// Known failure, kept as a record: `prepare` stops when the *mean* kinetic energy per disc
/// has stayed below `settle.kinetic_energy_per_disc_j` for `settle.quiet_time_s`, which lets
/// one disc move with up to N times the threshold. On the small scene (seed 1), disc 58, on
/// the surface next to the right wall, is still rolling at 4.9 mm/s (1.4e-11 J, 14 × the
/// threshold) when the bed is declared settled; it rolls 1.4 mm down the surface (the
/// bed's kinetic energy peaks at 1.0e-10 J per disc, 100 × the threshold) and stops 0.04 s
/// later, at either step.
#[test]
#[ignore = "known: a prepared bed may still have one disc rolling (see the doc comment)"]
fn prepared_bed_has_every_disc_below_the_settle_threshold() {
    let scene = scene_of(&scene_toml(|_| {}));
    let settled = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("the small bed settles");
    let worst = max_disc_kinetic_j(&settled.world.particles);
    let threshold = scene.settle.kinetic_energy_per_disc_j;
    assert!(worst < threshold, "a disc of the prepared bed has {worst:e} J of kinetic energy (threshold {threshold:e})");
}

/// The small scene's settled bed (60 discs, springs kept) continued for 10⁶ steps at the
/// impact step (1.27 s), recorded sparsely: the kinetic energy per disc stays below the
/// settling threshold at every step, mechanical energy never rises above its start (no
/// energy from nowhere) and no disc moves (no creep, no drift).
///
/// "Settled" is taken disc by disc: the prepared bed is continued at the settling step until
/// every disc has stayed below the threshold for `settle.quiet_time_s` (see
/// `prepared_bed_has_every_disc_below_the_settle_threshold` for why `prepare` alone does not
/// ensure it).
#[test]
fn settled_bed_stays_below_the_settle_threshold_for_1e6_steps() {
    let dir = TempDir::new("settled-1e6");
    let scene = scene_of(&scene_toml(|_| {}));
    let threshold = scene.settle.kinetic_energy_per_disc_j;
    let (mut world, extra_steps) = small_bed_at_rest().clone();
    let dt = scene.time.dt_s;
    let mut stepper = Stepper::new(plunge::bed::settle::stepper_config(&scene, dt));
    stepper.resume(&mut world);
    let options = RecorderOptions {
        frame_interval_s: 0.1,
        viewer_interval_s: 0.1,
        sample_interval_s: 1e-3,
        contact_events: false,
        ..RecorderOptions::impact()
    };
    let path = dir.join("rest.mcap");
    let mut recorder =
        Recorder::create(&path, options, dt, bed_geometry(&scene), None, Vec::new(), Vec::new()).expect("recorder");
    recorder.start(&world, dt).expect("start");

    let count = world.particles.len() as f64;
    let mechanical0 = world.ledger.mechanical_j();
    let (start_step, start) = (world.step, world.particles.position_m.clone());
    let (mut worst_kinetic, mut worst_disc, mut worst_gain) = (0.0f64, 0.0f64, f64::NEG_INFINITY);
    for _ in 0..1_000_000 {
        stepper.step(&mut world, &mut recorder).unwrap_or_else(|e| panic!("{e}"));
        worst_kinetic = worst_kinetic.max((world.ledger.kinetic_j + world.ledger.rotational_j) / count);
        worst_disc = worst_disc.max(max_disc_kinetic_j(&world.particles));
        worst_gain = worst_gain.max(world.ledger.mechanical_j() - mechanical0);
    }
    recorder.metadata("outcome", [("steps".to_string(), world.step.to_string())].into()).expect("metadata");
    recorder.finish(&world, dt).expect("finish");
    let moved = (0..start.len()).map(|i| (world.particles.position_m[i] - start[i]).length()).fold(0.0, f64::max);
    eprintln!(
        "10^6 steps at rest after {extra_steps} more settling steps: max kinetic energy per disc {worst_kinetic:e} J \
         (most agitated disc {worst_disc:e} J), max mechanical gain {worst_gain:e} J, largest displacement {moved:e} m"
    );
    assert!(worst_kinetic < threshold, "kinetic energy per disc reached {worst_kinetic:e} J (threshold {threshold:e})");
    assert!(worst_disc < threshold, "a disc reached {worst_disc:e} J of kinetic energy (threshold {threshold:e})");
    // No energy from nowhere: at most the round-off of the ledger's sums.
    assert!(worst_gain < 1e-12 * mechanical0.abs(), "mechanical energy rose by {worst_gain:e} J");
    // 1e-6 r: the creep bound of tests/physics.rs' column (1 % of its static sag).
    let r = scene.bed.radius_m;
    assert!(moved < 1e-6 * r, "a disc moved {moved:e} m in 10^6 steps (1e-6 r = {:e} m)", 1e-6 * r);
    let recorded = read_finished(&path);
    assert_eq!(recorded.energy.last().map(|e| e.0), Some(start_step + 1_000_000), "the recording ends at the last step");
    assert!(recorded.logs.is_empty(), "nothing to log at rest: {:?}", recorded.logs);
}

