//! Recordings: what the MCAP files hold, checked against the simulator's own values.
//!
//! 1. Round trip: a short impact recorded through the library, every message compared with
//!    the step it came from (f64 exactly, particle frames as f32, checkpoints bit for bit,
//!    every contact event), sequences, times and schemas.
//! 2. Determinism: the CLI makes byte-identical bed and run files for the same scene + seed.
//! 3. Restart: a run continued from a mid-run checkpoint ends bit for bit where the
//!    uninterrupted run ends.
//! 4. Interruption: Ctrl-C (SIGINT) finishes the file; SIGKILL leaves a readable prefix.
//! 5. Bad state: an unstable step fails with a message naming the step and a disc, and the
//!    recording is complete with an ERROR log and an `outcome` error.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use mcap::{Message, Summary};
use plunge::run::impact::impact_stepper_config;
use plunge::bed::{prepare, BedState};
use plunge::physics::contacts::wall_body;
use plunge::physics::{
    ContactEvent, ContactEventKind, ContactTally, EnergyLedger, Particles, StepSink, StepView, Stepper, World,
};
use plunge::record::metadata::flatten;
use plunge::record::read::read_checkpoint;
use plunge::record::{
    CheckpointData, LogLevel, ProjectileContext, RecordError, Recorder, RecorderOptions, ViewerGeometry,
};
use plunge::run::{Impact, ImpactMonitors, ImpactSink};
use plunge::scene::{Scene, WallName};
use common::{describe, plunge_cmd, run_ok, scene_toml, section, set, TempDir};
use plunge_schemas::{foxglove as fg, plunge as pb, topics, MESSAGE_ENCODING, SCHEMA_ENCODING};

// ---------------------------------------------------------------------------------------
// Helpers: scenes, temporary folders, the CLI.
// ---------------------------------------------------------------------------------------

/// Simulated time of the short runs (s): a few hundred impact steps on the small scene.
const SHORT_TIME_CAP_S: f64 = 5e-4;

/// The small scene with a short time cap.
fn short_scene_toml() -> String {
    scene_toml(|t| set(t, "stop", "time_cap_s", SHORT_TIME_CAP_S))
}


/// `plunge prepare --scene SCENE -o bed.mcap` in `dir` (relative paths, so that the
/// recordings name the same files wherever the folder is).
fn cli_prepare(dir: &Path, scene: &str) {
    run_ok("plunge prepare", plunge_cmd(dir).args(["prepare", "--scene", scene, "-o", "bed.mcap"]));
}

/// `plunge run … --json` in `dir`; returns the parsed summary.
fn cli_run(dir: &Path, scene: &str, extra: &[&str]) -> serde_json::Value {
    let out = run_ok(
        "plunge run",
        plunge_cmd(dir)
            .args(["run", "--scene", scene, "--bed", "bed.mcap", "--out-dir", ".", "-o", "run.mcap", "--json"])
            .args(extra),
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", describe("plunge run --json", &out)))
}

/// The value of `key` in a `--json` summary, at its top level or in a nested object (the
/// summary may group its figures, e.g. under "analysis" and "timing").
fn json_field<'a>(v: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    let object = v.as_object()?;
    object.get(key).or_else(|| object.values().find_map(|child| json_field(child, key)))
}

// ---------------------------------------------------------------------------------------
// Helpers: reading recordings.
// ---------------------------------------------------------------------------------------

fn read_bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every message of a complete file, in file order (any read error fails the test).
fn read_messages(bytes: &[u8], what: &str) -> Vec<Message<'static>> {
    mcap::MessageStream::new(bytes)
        .unwrap_or_else(|e| panic!("{what}: {e}"))
        .enumerate()
        .map(|(k, m)| m.unwrap_or_else(|e| panic!("{what}: message {k}: {e}")))
        .collect()
}

fn on<'a>(messages: &'a [Message<'static>], topic: &str) -> Vec<&'a Message<'static>> {
    messages.iter().filter(|m| m.channel.topic == topic).collect()
}

fn log_time_of(time_s: f64) -> u64 {
    (time_s * 1e9).round() as u64
}

fn foxglove_time_ns(t: &fg::Time) -> u64 {
    u64::from(t.sec()) * 1_000_000_000 + u64::from(t.nsec())
}

/// Decodes a message with the root table of its topic (verifying the buffer) and returns
/// the time it says it is at, in ns, to compare with its log time.
fn decoded_time_ns(m: &Message<'_>) -> Result<u64, String> {
    let d = &m.data[..];
    let err = |e: flatbuffers::InvalidFlatbuffer| e.to_string();
    Ok(match m.channel.topic.as_str() {
        topics::PARTICLES_STATE => log_time_of(pb::root_as_particle_frame(d).map_err(err)?.time_s()),
        topics::CONTACTS => log_time_of(pb::root_as_contact_events(d).map_err(err)?.time_s()),
        topics::PROJECTILE_STATE => log_time_of(pb::root_as_projectile_state(d).map_err(err)?.time_s()),
        topics::ENERGY => log_time_of(pb::root_as_energy(d).map_err(err)?.time_s()),
        topics::CHECKPOINT => log_time_of(pb::root_as_checkpoint(d).map_err(err)?.time_s()),
        topics::PARTICLES_SCENE => {
            let u = fg::root_as_scene_update(d).map_err(err)?;
            let e = u.entities().ok_or("no entities")?;
            let t = e.get(0).timestamp().ok_or("entity without timestamp")?;
            foxglove_time_ns(t)
        }
        topics::TF => foxglove_time_ns(fg::root_as_frame_transform(d).map_err(err)?.timestamp().ok_or("no timestamp")?),
        topics::LOG => foxglove_time_ns(fg::root_as_log(d).map_err(err)?.timestamp().ok_or("no timestamp")?),
        other => return Err(format!("unknown topic {other}")),
    })
}

/// What every recording (complete or not) must satisfy: known topics, each with its schema
/// exactly as `plunge-schemas` defines it; per-channel sequences 0, 1, 2, … in file order;
/// log_time == publish_time == the payload's time (round(time_s·1e9)); every message decodes.
fn check_messages(messages: &[Message<'static>], what: &str) {
    let mut next_sequence: BTreeMap<String, u32> = BTreeMap::new();
    for m in messages {
        let topic = m.channel.topic.as_str();
        let info = plunge_schemas::schema::for_topic(topic).unwrap_or_else(|| panic!("{what}: unknown topic {topic}"));
        let schema = m.channel.schema.as_ref().unwrap_or_else(|| panic!("{what}: {topic} has no schema"));
        assert_eq!(schema.name, info.name, "{what}: schema name of {topic}");
        assert_eq!(schema.encoding, SCHEMA_ENCODING, "{what}: schema encoding of {topic}");
        assert!(schema.data[..] == *info.bfbs, "{what}: schema data of {topic} is not plunge-schemas' .bfbs");
        assert_eq!(m.channel.message_encoding, MESSAGE_ENCODING, "{what}: message encoding of {topic}");
        let expected = next_sequence.entry(topic.to_string()).or_insert(0);
        assert_eq!(m.sequence, *expected, "{what}: sequence on {topic} (0-based, no gaps)");
        *expected += 1;
        assert_eq!(m.publish_time, m.log_time, "{what}: publish_time of {topic} #{}", m.sequence);
        let t = decoded_time_ns(m).unwrap_or_else(|e| panic!("{what}: {topic} #{} does not decode: {e}", m.sequence));
        assert_eq!(m.log_time, t, "{what}: log_time of {topic} #{} vs its payload time", m.sequence);
    }
}

/// The summary of a complete file: statistics agreeing with `messages`, the eight channels
/// with plunge-schemas' schemas.
fn check_summary(bytes: &[u8], messages: &[Message<'static>], what: &str) -> Summary {
    let summary = Summary::read(bytes)
        .unwrap_or_else(|e| panic!("{what}: summary: {e}"))
        .unwrap_or_else(|| panic!("{what}: the file has no summary"));
    let stats = summary.stats.as_ref().unwrap_or_else(|| panic!("{what}: the summary has no statistics"));
    assert_eq!(stats.message_count, messages.len() as u64, "{what}: statistics message_count");
    let topics_in_summary: BTreeMap<&str, u16> = summary.channels.values().map(|c| (c.topic.as_str(), c.id)).collect();
    for (topic, info) in topics::ALL {
        let id = *topics_in_summary.get(topic).unwrap_or_else(|| panic!("{what}: no channel {topic} in the summary"));
        let channel = &summary.channels[&id];
        let schema = channel.schema.as_ref().unwrap_or_else(|| panic!("{what}: {topic} has no schema"));
        assert_eq!((schema.name.as_str(), schema.encoding.as_str()), (info.name, SCHEMA_ENCODING), "{what}: {topic}");
        assert!(schema.data[..] == *info.bfbs, "{what}: summary schema data of {topic}");
        let count = messages.iter().filter(|m| m.channel.topic == topic).count() as u64;
        assert_eq!(
            stats.channel_message_counts.get(&id).copied().unwrap_or(0),
            count,
            "{what}: message count of {topic}"
        );
    }
    assert_eq!(summary.channels.len(), topics::ALL.len(), "{what}: channels");
    // Particle frames, viewer scenes, checkpoints and contact batches each have chunks of their
    // own, so that a reader of the small topics decompresses none of them.
    let alone = [topics::PARTICLES_STATE, topics::PARTICLES_SCENE, topics::CHECKPOINT, topics::CONTACTS].map(|t| topics_in_summary[t]);
    for chunk in &summary.chunk_indexes {
        let held: Vec<u16> = chunk.message_index_offsets.keys().copied().collect();
        if held.iter().any(|id| alone.contains(id)) {
            assert_eq!(held.len(), 1, "{what}: the chunk at byte {} mixes channels {held:?}", chunk.chunk_start_offset);
        }
    }
    summary
}

fn metadata_records(bytes: &[u8], summary: &Summary) -> BTreeMap<String, BTreeMap<String, String>> {
    summary
        .metadata_indexes
        .iter()
        .map(|index| {
            let m = mcap::read::metadata(bytes, index).expect("metadata record at its index");
            (m.name, m.metadata)
        })
        .collect()
}

fn attachments(bytes: &[u8], summary: &Summary) -> BTreeMap<String, (String, Vec<u8>)> {
    summary
        .attachment_indexes
        .iter()
        .map(|index| {
            let a = mcap::read::attachment(bytes, index).expect("attachment at its index");
            (a.name, (a.media_type, a.data.into_owned()))
        })
        .collect()
}

fn checkpoint_steps(messages: &[Message<'static>]) -> Vec<u64> {
    on(messages, topics::CHECKPOINT)
        .iter()
        .map(|m| pb::root_as_checkpoint(&m.data).expect("checkpoint").step())
        .collect()
}

// ---------------------------------------------------------------------------------------
// Helpers: bit-for-bit comparisons.
// ---------------------------------------------------------------------------------------

fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// The first difference between two f64 columns, bit for bit.
fn column_diff(name: &str, a: &[f64], b: &[f64]) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("{name}: {} values vs {}", a.len(), b.len()));
    }
    (0..a.len()).find(|&i| !same_bits(a[i], b[i])).map(|i| format!("{name}[{i}]: {:e} vs {:e}", a[i], b[i]))
}

fn columns(p: &Particles) -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("x_m", p.position_m.iter().map(|v| v.x).collect()),
        ("y_m", p.position_m.iter().map(|v| v.y).collect()),
        ("vx_m_per_s", p.velocity_m_per_s.iter().map(|v| v.x).collect()),
        ("vy_m_per_s", p.velocity_m_per_s.iter().map(|v| v.y).collect()),
        ("angle_rad", p.angle_rad.clone()),
        ("omega_rad_per_s", p.omega_rad_per_s.clone()),
        ("radius_m", p.radius_m.clone()),
        ("mass_kg", p.mass_kg.clone()),
        ("force_x_n", p.contact_force_n.iter().map(|v| v.x).collect()),
        ("force_y_n", p.contact_force_n.iter().map(|v| v.y).collect()),
        ("torque_n_m", p.contact_torque_n_m.clone()),
        ("inv_mass_per_kg", p.inv_mass_per_kg.clone()),
        ("inv_inertia", p.inv_inertia.clone()),
        ("inv_radius_per_m", p.inv_radius_per_m.clone()),
    ]
}

fn ledger_fields(l: &EnergyLedger) -> [(&'static str, f64); 6] {
    [
        ("kinetic_j", l.kinetic_j),
        ("rotational_j", l.rotational_j),
        ("gravitational_j", l.gravitational_j),
        ("elastic_j", l.elastic_j),
        ("dissipated_normal_j", l.dissipated_normal_j),
        ("dissipated_friction_j", l.dissipated_friction_j),
    ]
}

/// Every difference between a state (particles, springs, ledger, step) and a checkpoint.
fn state_diffs(world: &World, c: &CheckpointData) -> Vec<String> {
    let mut out = Vec::new();
    if world.step != c.header.step {
        out.push(format!("step {} vs {}", world.step, c.header.step));
    }
    if world.particles.projectile() != c.particles.projectile() {
        out.push(format!("projectile {:?} vs {:?}", world.particles.projectile(), c.particles.projectile()));
    }
    for ((name, a), (_, b)) in columns(&world.particles).iter().zip(columns(&c.particles).iter()) {
        out.extend(column_diff(name, a, b));
    }
    let springs = world.contacts.springs(world.particles.projectile());
    if springs.len() != c.springs.len() {
        out.push(format!("{} springs vs {}", springs.len(), c.springs.len()));
    } else if let Some(k) = (0..springs.len()).find(|&k| {
        (springs[k].0, springs[k].1, springs[k].2.to_bits())
            != (c.springs[k].0, c.springs[k].1, c.springs[k].2.to_bits())
    }) {
        out.push(format!("spring {k}: {:?} vs {:?}", springs[k], c.springs[k]));
    }
    for ((name, a), (_, b)) in ledger_fields(&world.ledger).iter().zip(ledger_fields(&c.ledger).iter()) {
        if !same_bits(*a, *b) {
            out.push(format!("ledger {name}: {a:e} vs {b:e}"));
        }
    }
    out
}

/// A raw `/checkpoint` message against a world, field by field, bit for bit.
fn assert_checkpoint_message(c: &pb::Checkpoint<'_>, world: &World, dt_s: f64, what: &str) {
    assert_eq!(c.step(), world.step, "{what}: step");
    assert!(same_bits(c.time_s(), world.step as f64 * dt_s), "{what}: time_s");
    assert!(same_bits(c.dt_s(), dt_s), "{what}: dt_s");
    let projectile = world.particles.projectile().map_or(-1, |i| i as i32);
    assert_eq!(c.projectile_index(), projectile, "{what}: projectile_index");
    let stored: Vec<(&str, Option<flatbuffers::Vector<'_, f64>>)> = vec![
        ("x_m", c.x_m()),
        ("y_m", c.y_m()),
        ("vx_m_per_s", c.vx_m_per_s()),
        ("vy_m_per_s", c.vy_m_per_s()),
        ("angle_rad", c.angle_rad()),
        ("omega_rad_per_s", c.omega_rad_per_s()),
        ("radius_m", c.radius_m()),
        ("mass_kg", c.mass_kg()),
        ("force_x_n", c.force_x_n()),
        ("force_y_n", c.force_y_n()),
        ("torque_n_m", c.torque_n_m()),
    ];
    let expected = columns(&world.particles);
    for (name, column) in stored {
        let got: Vec<f64> = column.unwrap_or_else(|| panic!("{what}: {name} missing")).iter().collect();
        let want = &expected.iter().find(|(n, _)| *n == name).expect("column").1;
        if let Some(diff) = column_diff(name, &got, want) {
            panic!("{what}: {diff}");
        }
    }
    let springs: Vec<(u32, u32, u64)> = c
        .springs()
        .map(|v| v.iter().map(|s| (s.first(), s.second(), s.spring_m().to_bits())).collect())
        .unwrap_or_default();
    let want: Vec<(u32, u32, u64)> =
        world.contacts.springs(world.particles.projectile()).iter().map(|s| (s.0, s.1, s.2.to_bits())).collect();
    assert!(!want.is_empty(), "{what}: a settled bed has springs; the comparison would be empty");
    assert_eq!(springs, want, "{what}: springs");
    let l = &world.ledger;
    let got = [
        c.kinetic_j(),
        c.rotational_j(),
        c.gravitational_j(),
        c.elastic_j(),
        c.dissipated_normal_j(),
        c.dissipated_friction_j(),
    ];
    for ((name, want), got) in ledger_fields(l).iter().zip(got) {
        assert!(same_bits(got, *want), "{what}: ledger {name}: {got:e} vs {want:e}");
    }
}

// ---------------------------------------------------------------------------------------
// 1. Round trip through the library API.
// ---------------------------------------------------------------------------------------

/// One step as the simulator had it.
struct StepRef {
    step: u64,
    time_s: f64,
    particles: Particles,
    ledger: EnergyLedger,
    tally: ContactTally,
    events: Vec<ContactEvent>,
}

impl StepRef {
    fn of_world(world: &World, dt_s: f64) -> Self {
        Self {
            step: world.step,
            time_s: world.step as f64 * dt_s,
            particles: world.particles.clone(),
            ledger: world.ledger,
            tally: world.tally.clone(),
            events: Vec::new(),
        }
    }
}

/// The recorder as the sink, with a copy of every step kept on the side.
struct Tee {
    recorder: Recorder,
    steps: Vec<StepRef>,
}

impl StepSink for Tee {
    type Error = RecordError;

    fn wants_contact_events(&self) -> bool {
        self.recorder.wants_contact_events()
    }

    fn wants_contact_forces(&self, step: u64) -> bool {
        self.recorder.wants_contact_forces(step)
    }

    fn end_step(&mut self, view: &StepView<'_>) -> Result<(), RecordError> {
        self.steps.push(StepRef {
            step: view.step,
            time_s: view.time_s,
            particles: view.particles.clone(),
            ledger: *view.ledger,
            tally: view.tally.clone(),
            events: view.contact_events.to_vec(),
        });
        self.recorder.end_step(view)
    }
}

impl ImpactSink for Tee {
    fn observed(&mut self, step: u64, monitors: impl FnOnce() -> ImpactMonitors) -> Result<(), RecordError> {
        self.recorder.observed(step, monitors)
    }
}

/// What the recorder of an impact on `scene` draws, and where it finds the projectile.
fn impact_geometry(scene: &Scene, impact: &Impact) -> (ViewerGeometry, ProjectileContext) {
    let walls = &scene.container.walls;
    let geometry = ViewerGeometry {
        width_m: scene.container.width_m,
        height_m: scene.container.height_m,
        walls: (walls.contains(&WallName::Bottom), walls.contains(&WallName::Left), walls.contains(&WallName::Right)),
        projectile: Some(impact.projectile),
        hot_speed_m_per_s: scene.projectile.impact_speed_m_per_s,
    };
    (geometry, ProjectileContext { index: impact.projectile, surface_m: impact.surface_m })
}

fn small_bed(scene: &Scene) -> BedState {
    prepare(scene, &Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("preparing the small bed: {e}")).state()
}

/// Steps at which an interval of `every` steps records, with the start and the end.
fn schedule(every: u64, last: u64) -> Vec<u64> {
    let mut s: BTreeSet<u64> = (0..=last).filter(|k| k % every == 0).collect();
    s.insert(last);
    s.into_iter().collect()
}

#[test]
fn round_trip_every_message_equals_the_simulated_step() {
    let dir = TempDir::new("round-trip");
    let scene = Scene::from_toml(&short_scene_toml(), "short small scene").expect("valid scene");
    let bed = small_bed(&scene);
    let mut impact = Impact::launch(&scene, &bed);
    let dt = scene.time.dt_s;
    let (frame_every, viewer_every) = (5, 10);
    let options = RecorderOptions {
        frame_interval_s: frame_every as f64 * dt,
        viewer_interval_s: viewer_every as f64 * dt,
        sample_interval_s: 0.0,
        checkpoint_interval_s: None,
        ..RecorderOptions::impact()
    };
    let (geometry, context) = impact_geometry(&scene, &impact);
    let scene_toml_bytes = toml::to_string(&scene.effective_file).expect("scene TOML").into_bytes();
    let test_metadata: BTreeMap<String, String> = [("purpose".to_string(), "round trip".to_string())].into();
    let path = dir.join("run.mcap");
    let mut recorder = Recorder::create(
        &path,
        options,
        dt,
        geometry,
        Some(context),
        vec![("test".into(), test_metadata.clone())],
        vec![("scene.toml".into(), "application/toml".into(), scene_toml_bytes.clone())],
    )
    .expect("recorder");

    let world0 = impact.world.clone();
    let start = StepRef::of_world(&world0, dt);
    recorder.start(&impact.world, dt).expect("start");
    let mut tee = Tee { recorder, steps: vec![start] };
    let summary = impact.run(&mut tee, &AtomicBool::new(false)).expect("the short impact runs");
    let Tee { mut recorder, steps } = tee;
    let last = impact.world.step;
    let last_time_s = last as f64 * dt;
    recorder.log(last, last_time_s, LogLevel::Info, "round trip done").expect("log");
    recorder.metadata("outcome", flatten(&summary)).expect("metadata");
    let written = recorder.finish(&impact.world, dt).expect("finish");

    assert!(last > 100, "the short run should take some hundred steps, took {last}");
    assert_eq!(
        steps.iter().map(|s| s.step).collect::<Vec<_>>(),
        (0..=last).collect::<Vec<_>>(),
        "the sink saw every step"
    );

    let bytes = read_bytes(&path);
    let messages = read_messages(&bytes, "round trip");
    check_messages(&messages, "round trip");
    let summary_record = check_summary(&bytes, &messages, "round trip");
    assert_eq!(written.messages, messages.len() as u64 - 1, "messages reported by finish (all but the static /tf)");
    assert_eq!(written.file_bytes, bytes.len() as u64, "file size reported by finish");

    // /projectile/state: every step, the simulator's f64 values.
    let i = impact.projectile;
    let projectile = on(&messages, topics::PROJECTILE_STATE);
    assert_eq!(projectile.len() as u64, last + 1, "/projectile/state at every step");
    for (m, s) in projectile.iter().zip(&steps) {
        let p = pb::root_as_projectile_state(&m.data).expect("decodes");
        let q = &s.particles;
        let what = format!("/projectile/state at step {}", s.step);
        assert_eq!(p.step(), s.step, "{what}: step");
        let want = [
            ("time_s", s.time_s, p.time_s()),
            ("x_m", q.position_m[i].x, p.x_m()),
            ("y_m", q.position_m[i].y, p.y_m()),
            ("vx_m_per_s", q.velocity_m_per_s[i].x, p.vx_m_per_s()),
            ("vy_m_per_s", q.velocity_m_per_s[i].y, p.vy_m_per_s()),
            ("angle_rad", q.angle_rad[i], p.angle_rad()),
            ("omega_rad_per_s", q.omega_rad_per_s[i], p.omega_rad_per_s()),
            ("force_x_n", q.contact_force_n[i].x, p.force_x_n()),
            ("force_y_n", q.contact_force_n[i].y, p.force_y_n()),
            ("torque_n_m", q.contact_torque_n_m[i], p.torque_n_m()),
            ("depth_m", impact.surface_m - (q.position_m[i].y - q.radius_m[i]), p.depth_m()),
        ];
        for (name, want, got) in want {
            assert!(same_bits(got, want), "{what}: {name} = {got:e}, simulator {want:e}");
        }
        assert_eq!(p.contact_count(), s.tally.projectile_contact_count, "{what}: contact_count");
    }
    assert!(steps.iter().any(|s| s.tally.projectile_contact_count > 0), "the projectile never touched the bed");

    // /energy: every step, the ledger of that step.
    let start_total_j = steps[0].ledger.total_j();
    let energy = on(&messages, topics::ENERGY);
    assert_eq!(energy.len() as u64, last + 1, "/energy at every step");
    for (m, s) in energy.iter().zip(&steps) {
        let e = pb::root_as_energy(&m.data).expect("decodes");
        let what = format!("/energy at step {}", s.step);
        assert_eq!(e.step(), s.step, "{what}: step");
        let got = [
            e.kinetic_j(),
            e.rotational_j(),
            e.gravitational_j(),
            e.elastic_j(),
            e.dissipated_normal_j(),
            e.dissipated_friction_j(),
        ];
        for ((name, want), got) in ledger_fields(&s.ledger).iter().zip(got) {
            assert!(same_bits(got, *want), "{what}: {name} = {got:e}, ledger {want:e}");
        }
        assert!(same_bits(e.time_s(), s.time_s), "{what}: time_s");
        assert!(same_bits(e.balance_error_j(), s.ledger.total_j() - start_total_j), "{what}: balance_error_j");
        assert!(same_bits(e.max_overlap_ratio(), s.tally.max_overlap_ratio), "{what}: max_overlap_ratio");
        assert_eq!(e.contact_count(), s.tally.contact_count, "{what}: contact_count");
    }

    // /particles/state: on its schedule, the f32-rounded state.
    let frames = on(&messages, topics::PARTICLES_STATE);
    let frame_steps: Vec<u64> =
        frames.iter().map(|m| pb::root_as_particle_frame(&m.data).expect("decodes").step()).collect();
    assert_eq!(frame_steps, schedule(frame_every, last), "/particles/state steps");
    for m in &frames {
        let f = pb::root_as_particle_frame(&m.data).expect("decodes");
        let s = &steps[f.step() as usize];
        let q = &s.particles;
        let what = format!("/particles/state at step {}", s.step);
        assert!(same_bits(f.time_s(), s.time_s), "{what}: time_s");
        let ids: Vec<u32> = f.id().expect("id").iter().collect();
        assert_eq!(ids, (0..q.len() as u32).collect::<Vec<_>>(), "{what}: ids");
        let stored = [
            ("x_m", f.x_m(), q.position_m.iter().map(|v| v.x).collect::<Vec<_>>()),
            ("y_m", f.y_m(), q.position_m.iter().map(|v| v.y).collect()),
            ("vx_m_per_s", f.vx_m_per_s(), q.velocity_m_per_s.iter().map(|v| v.x).collect()),
            ("vy_m_per_s", f.vy_m_per_s(), q.velocity_m_per_s.iter().map(|v| v.y).collect()),
            ("angle_rad", f.angle_rad(), q.angle_rad.clone()),
            ("omega_rad_per_s", f.omega_rad_per_s(), q.omega_rad_per_s.clone()),
            ("radius_m", f.radius_m(), q.radius_m.clone()),
        ];
        for (name, column, want) in stored {
            let got: Vec<u32> =
                column.unwrap_or_else(|| panic!("{what}: {name} missing")).iter().map(f32::to_bits).collect();
            let want: Vec<u32> = want.iter().map(|x| (*x as f32).to_bits()).collect();
            assert_eq!(got, want, "{what}: {name} is not the f32 rounding of the state");
        }
    }

    // /particles/scene: on its schedule, one sphere per disc where the disc is.
    let scenes = on(&messages, topics::PARTICLES_SCENE);
    let mut scene_steps = Vec::new();
    for m in &scenes {
        let step = (0..=last).find(|k| log_time_of(*k as f64 * dt) == m.log_time).expect("a scene at a step's time");
        scene_steps.push(step);
        let q = &steps[step as usize].particles;
        let what = format!("/particles/scene at step {step}");
        let u = fg::root_as_scene_update(&m.data).expect("decodes");
        let entities = u.entities().expect("entities");
        assert_eq!(entities.len(), 1, "{what}: entities");
        let e = entities.get(0);
        assert_eq!(e.frame_id(), Some("world"), "{what}: frame_id");
        let spheres = e.spheres().expect("spheres");
        assert_eq!(spheres.len(), q.len(), "{what}: one sphere per disc");
        for (k, sphere) in spheres.iter().enumerate() {
            let position = sphere.pose().and_then(|p| p.position()).expect("sphere position");
            let size = sphere.size().expect("sphere size");
            assert_eq!(
                (position.x(), position.y(), position.z()),
                (q.position_m[k].x as f32 as f64, q.position_m[k].y as f32 as f64, 0.0),
                "{what}: sphere {k} position"
            );
            let d = 2.0 * q.radius_m[k];
            assert_eq!((size.x(), size.y(), size.z()), (d, d, d), "{what}: sphere {k} size");
        }
        assert_eq!(e.cubes().map_or(0, |c| c.len()), scene.container.walls.len(), "{what}: one cube per wall");
    }
    assert_eq!(scene_steps, schedule(viewer_every, last), "/particles/scene steps");

    // /checkpoint: at the start and the end, exactly the world.
    let checkpoints = on(&messages, topics::CHECKPOINT);
    assert_eq!(checkpoint_steps(&messages), vec![0, last], "/checkpoint steps");
    assert_checkpoint_message(
        &pb::root_as_checkpoint(&checkpoints[0].data).expect("decodes"),
        &world0,
        dt,
        "start /checkpoint",
    );
    assert_checkpoint_message(
        &pb::root_as_checkpoint(&checkpoints[1].data).expect("decodes"),
        &impact.world,
        dt,
        "final /checkpoint",
    );
    let first = read_checkpoint(&path, Some(0)).expect("read_checkpoint(0)");
    let final_ = read_checkpoint(&path, None).expect("read_checkpoint(last)");
    assert_eq!(state_diffs(&world0, &first), Vec::<String>::new(), "read_checkpoint(Some(0)) vs the launched world");
    assert_eq!(state_diffs(&impact.world, &final_), Vec::<String>::new(), "read_checkpoint(None) vs the final world");
    assert!(same_bits(final_.dt_s, dt), "checkpoint dt");

    // /contacts: every event the kernel reported, in order, none dropped.
    let mut recorded = Vec::new();
    let mut previous_batch_step = 0;
    for m in on(&messages, topics::CONTACTS) {
        let batch = pb::root_as_contact_events(&m.data).expect("decodes");
        let events = batch.events().expect("events");
        assert!(!events.is_empty(), "/contacts #{}: an empty batch", m.sequence);
        assert!(batch.step() > previous_batch_step, "/contacts #{}: batch steps increase", m.sequence);
        assert!(same_bits(batch.time_s(), batch.step() as f64 * dt), "/contacts #{}: time_s", m.sequence);
        for e in events.iter() {
            assert!(e.time_s() <= batch.time_s(), "/contacts #{}: an event after its batch", m.sequence);
            assert!(
                e.time_s() > previous_batch_step as f64 * dt,
                "/contacts #{}: an event of an earlier batch",
                m.sequence
            );
            recorded.push(*e);
        }
        previous_batch_step = batch.step();
    }
    let expected: Vec<(f64, &ContactEvent)> =
        steps.iter().flat_map(|s| s.events.iter().map(move |e| (s.time_s, e))).collect();
    assert_eq!(recorded.len(), expected.len(), "contact events recorded vs reported by the kernel");
    for (k, (got, (time_s, want))) in recorded.iter().zip(&expected).enumerate() {
        let kind = match want.kind {
            ContactEventKind::Begin => 0,
            ContactEventKind::End => 1,
        };
        let same = same_bits(got.time_s(), *time_s)
            && same_bits(got.point_x_m(), want.point_m.x)
            && same_bits(got.point_y_m(), want.point_m.y)
            && same_bits(got.normal_x(), want.normal.x)
            && same_bits(got.normal_y(), want.normal.y)
            && same_bits(got.overlap_m(), want.overlap_m)
            && same_bits(got.peak_normal_force_n(), want.peak_normal_force_n)
            && (got.first(), got.second(), got.kind()) == (want.first, want.second, kind);
        assert!(same, "contact event {k}: recorded {got:?}, kernel {want:?} at t = {time_s:e}");
    }
    // Every begin has its end, or the contact is still open at the end.
    let mut open = BTreeSet::new();
    let (mut begins, mut ends) = (0usize, 0usize);
    for (time_s, e) in &expected {
        let pair = (e.first, e.second);
        match e.kind {
            ContactEventKind::Begin => {
                begins += 1;
                assert!(open.insert(pair), "contact {pair:?} began twice (t = {time_s:e})");
            }
            ContactEventKind::End => {
                ends += 1;
                assert!(open.remove(&pair), "contact {pair:?} ended without a begin (t = {time_s:e})");
            }
        }
    }
    assert!(begins > 0 && ends > 0, "an impact opens and closes contacts ({begins} begins, {ends} ends)");
    assert_eq!(begins - ends, impact.world.tally.contact_count as usize, "begins − ends vs the final contact count");
    let c = &impact.world.contacts;
    let mut touching = BTreeSet::new();
    for r in 0..c.bed.first.len() - 1 {
        for k in c.bed.first[r] as usize..c.bed.first[r + 1] as usize {
            if c.bed.memory[k].peak_normal_n != 0.0 {
                touching.insert((r as u32, c.bed.second[k]));
            }
        }
    }
    let p = impact.projectile as u32;
    for (j, m) in c.projectile.index.iter().zip(&c.projectile.memory) {
        if m.peak_normal_n != 0.0 {
            touching.insert(((*j).min(p), (*j).max(p)));
        }
    }
    for (w, list) in c.walls.iter().enumerate() {
        for (j, m) in list.index.iter().zip(&list.memory) {
            if m.peak_normal_n != 0.0 {
                touching.insert((*j, wall_body(w)));
            }
        }
    }
    assert_eq!(open, touching, "contacts open by the events vs open in the final contact lists");

    // /tf, /log, metadata, attachments.
    let tf = on(&messages, topics::TF);
    assert_eq!(tf.len(), 1, "/tf");
    let t = fg::root_as_frame_transform(&tf[0].data).expect("decodes");
    assert_eq!((t.parent_frame_id(), t.child_frame_id(), tf[0].log_time), (Some("world"), Some("bed"), 0), "/tf");
    let logs = on(&messages, topics::LOG);
    assert_eq!(logs.len(), 1, "/log");
    let l = fg::root_as_log(&logs[0].data).expect("decodes");
    assert_eq!(
        (l.level(), l.message(), l.name()),
        (fg::LogLevel::INFO, Some("round trip done"), Some("plunge")),
        "/log"
    );
    assert_eq!(logs[0].log_time, log_time_of(last_time_s), "/log time");
    let metadata = metadata_records(&bytes, &summary_record);
    assert_eq!(metadata.get("test"), Some(&test_metadata), "metadata 'test'");
    assert_eq!(metadata.get("outcome"), Some(&flatten(&summary)), "metadata 'outcome'");
    let attached = attachments(&bytes, &summary_record);
    assert_eq!(attached.get("scene.toml"), Some(&("application/toml".to_string(), scene_toml_bytes)), "attachment");
}

// ---------------------------------------------------------------------------------------
// 2. Determinism through the CLI.
// ---------------------------------------------------------------------------------------

/// For a failure message: what differs between two recordings, record by record.
fn recording_differences(a: &[u8], b: &[u8]) -> String {
    let (ma, mb) = (read_messages(a, "first"), read_messages(b, "second"));
    let mut out = Vec::new();
    if ma.len() != mb.len() {
        out.push(format!("{} messages vs {}", ma.len(), mb.len()));
    }
    if let Some((x, y)) = ma.iter().zip(&mb).find(|(x, y)| {
        (&x.channel.topic, x.sequence, x.log_time, &x.data) != (&y.channel.topic, y.sequence, y.log_time, &y.data)
    }) {
        out.push(format!(
            "first differing message: {} #{} vs {} #{}",
            x.channel.topic, x.sequence, y.channel.topic, y.sequence
        ));
    }
    match (Summary::read(a), Summary::read(b)) {
        (Ok(Some(sa)), Ok(Some(sb))) => {
            let (da, db) = (metadata_records(a, &sa), metadata_records(b, &sb));
            for (name, ra) in &da {
                let rb = db.get(name).cloned().unwrap_or_default();
                let keys: BTreeSet<&String> = ra.keys().chain(rb.keys()).filter(|k| ra.get(*k) != rb.get(*k)).collect();
                if !keys.is_empty() {
                    out.push(format!("metadata {name:?} differs in {keys:?}"));
                }
            }
            if attachments(a, &sa) != attachments(b, &sb) {
                out.push("attachments differ".into());
            }
        }
        _ => out.push("a summary is missing".into()),
    }
    out.join("; ")
}

#[test]
fn cli_same_scene_and_seed_give_identical_files() {
    let dirs = [TempDir::new("determinism-a"), TempDir::new("determinism-b")];
    for dir in &dirs {
        dir.write("scene.toml", &short_scene_toml());
        cli_prepare(dir.path(), "scene.toml");
        cli_run(dir.path(), "scene.toml", &[]);
    }
    for name in ["bed.mcap", "run.mcap"] {
        let (a, b) = (read_bytes(&dirs[0].join(name)), read_bytes(&dirs[1].join(name)));
        let what = format!("{name} of two identical runs");
        check_messages(&read_messages(&a, &what), &what);
        assert!(a == b, "{what} differ ({} vs {} bytes): {}", a.len(), b.len(), recording_differences(&a, &b));
    }
}

// ---------------------------------------------------------------------------------------
// 3. Restart from a mid-run checkpoint.
// ---------------------------------------------------------------------------------------

#[test]
fn restart_from_a_mid_run_checkpoint_is_bit_for_bit() {
    restart_is_bit_for_bit("restart", &short_scene_toml());
}

#[test]
fn restart_with_sleeping_discs_is_bit_for_bit() {
    let text = scene_toml(|t| {
        set(t, "stop", "time_cap_s", SHORT_TIME_CAP_S);
        set(t, "sleep", "enabled", true);
        set(t, "sleep", "calm_time_s", 2e-5);
        // The bed falls asleep while the projectile flies 2 mm at 5 m/s, then is hit.
        set(t, "projectile", "impact_speed_m_per_s", 5.0);
        set(t, "projectile", "start_gap_m", 2e-3);
    });
    let asleep = restart_is_bit_for_bit("restart-sleep", &text);
    assert!(asleep > 0, "no disc asleep at any checkpoint");
}

/// Records `text`'s impact with a checkpoint every 100 steps and restarts from each; returns
/// the most discs asleep at a checkpoint.
fn restart_is_bit_for_bit(name: &str, text: &str) -> usize {
    let dir = TempDir::new(name);
    dir.write("scene.toml", text);
    let scene = Scene::from_toml(text, "scene.toml").expect("valid scene");
    let dt = scene.time.dt_s;
    let every = 100u64;
    cli_prepare(dir.path(), "scene.toml");
    let interval = format!("{}", every as f64 * dt);
    let summary = cli_run(dir.path(), "scene.toml", &["--checkpoint-interval-s", &interval]);
    let last = json_field(&summary, "steps").and_then(|v| v.as_u64()).expect("steps in the summary");
    assert!(last > 2 * every, "the run must outlast two checkpoint intervals ({last} steps)");

    let path = dir.join("run.mcap");
    let bytes = read_bytes(&path);
    let messages = read_messages(&bytes, "run.mcap");
    check_messages(&messages, "run.mcap");
    let summary_record = check_summary(&bytes, &messages, "run.mcap");
    assert_eq!(checkpoint_steps(&messages), schedule(every, last), "/checkpoint steps with --checkpoint-interval-s");

    // The attached scene rebuilds the run's physics.
    let attached = attachments(&bytes, &summary_record);
    let (_, toml_bytes) = attached.get("scene.toml").expect("scene.toml attachment");
    let attached_scene = Scene::from_toml(std::str::from_utf8(toml_bytes).expect("UTF-8"), "attached scene.toml")
        .expect("valid attached scene");
    assert_eq!(impact_stepper_config(&attached_scene), impact_stepper_config(&scene), "attached scene's physics");

    let final_checkpoint = read_checkpoint(&path, None).expect("final checkpoint");
    assert_eq!(final_checkpoint.header.step, last, "final checkpoint step");
    let wall_count = scene.walls().len();
    let mut most_asleep = 0;
    for k in (every..last).step_by(every as usize) {
        let checkpoint = read_checkpoint(&path, Some(k)).unwrap_or_else(|e| panic!("checkpoint {k}: {e}"));
        assert_eq!(checkpoint.header.step, k);
        assert!(same_bits(checkpoint.dt_s, dt), "checkpoint {k}: dt");
        most_asleep = most_asleep.max(checkpoint.particles.asleep.iter().filter(|a| **a).count());
        let mut world = checkpoint.into_world(wall_count);
        let mut stepper = Stepper::new(impact_stepper_config(&scene));
        stepper.resume(&mut world);
        while world.step < last {
            stepper.step(&mut world, &mut ()).unwrap_or_else(|e| panic!("restart from {k}: {e}"));
        }
        let diffs = state_diffs(&world, &final_checkpoint);
        assert!(diffs.is_empty(), "restart from step {k} ends at step {last} with differences: {diffs:#?}");
        assert!(world.particles.asleep == final_checkpoint.particles.asleep, "restart from step {k}: other discs asleep at the end");
    }
    most_asleep
}

// ---------------------------------------------------------------------------------------
// 4. Interruption: SIGINT finishes the file, SIGKILL leaves a readable prefix.
// ---------------------------------------------------------------------------------------

/// A run that would go on for many seconds: long time cap, no arrest, sparse recording.
fn long_run(dir: &TempDir) -> std::process::Child {
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            set(t, "stop", "time_cap_s", 1.0);
            set(t, "stop", "arrest_window_s", 100.0);
        }),
    );
    cli_prepare(dir.path(), "scene.toml");
    let child = plunge_cmd(dir.path())
        .args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "--out-dir", ".", "-o", "run.mcap", "--json"])
        .args(["--frame-interval-s", "1e-4", "--sample-interval-s", "1e-5"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start plunge run");
    // Let it record for a while (under its temporary name until it is finished).
    let clock = Instant::now();
    while partial_recording(dir).is_none() && clock.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    child
}

/// The temporary file `run.mcap.<pid>-<k>.partial` of a recording being written, if any.
fn partial_recording(dir: &TempDir) -> Option<PathBuf> {
    plunge_format::output::PartialFile::leftovers(&dir.join("run.mcap")).into_iter().next()
}

fn signal(child: &mut std::process::Child, name: &str) {
    if let Some(status) = child.try_wait().expect("try_wait") {
        panic!("plunge run ended ({status}) before {name}: make the run longer");
    }
    let status = Command::new("kill").args([name, &child.id().to_string()]).status().expect("run kill");
    assert!(status.success(), "kill {name} failed");
}

fn wait_for(child: std::process::Child, what: &str) -> Output {
    let pid = child.id();
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = sender.send(child.wait_with_output());
    });
    match receiver.recv_timeout(Duration::from_secs(60)) {
        Ok(out) => out.expect("wait for plunge run"),
        Err(_) => {
            let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
            panic!("{what}: plunge run did not end within 60 s");
        }
    }
}

#[test]
fn sigint_finishes_the_recording() {
    stop_signal_finishes_the_recording("-INT", 130);
}

/// Slurm's time limit and `scancel` send SIGTERM: handled as SIGINT, exit status 128 + 15.
#[test]
fn sigterm_finishes_the_recording() {
    stop_signal_finishes_the_recording("-TERM", 143);
}

fn stop_signal_finishes_the_recording(name: &str, status: i32) {
    let dir = TempDir::new(&format!("signal{name}"));
    let mut child = long_run(&dir);
    signal(&mut child, name);
    let out = wait_for(child, &format!("after {name}"));
    assert_eq!(out.status.code(), Some(status), "{}", describe(&format!("exit status after {name}"), &out));
    assert_eq!(partial_recording(&dir), None, "the finished recording has its final name");
    let json: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", describe("summary", &out)));
    let stop_reason = json_field(&json, "stop_reason").and_then(|v| v.as_str());
    assert_eq!(stop_reason, Some("interrupted"), "summary stop_reason");
    let steps = json_field(&json, "steps").and_then(|v| v.as_u64()).expect("steps in the summary");

    let bytes = read_bytes(&dir.join("run.mcap"));
    let messages = read_messages(&bytes, "interrupted run");
    check_messages(&messages, "interrupted run");
    let summary = check_summary(&bytes, &messages, "interrupted run");
    let outcome = metadata_records(&bytes, &summary).remove("outcome").expect("an 'outcome' metadata record");
    assert_eq!(outcome.get("stop_reason").map(String::as_str), Some("interrupted"), "outcome: {outcome:?}");
    assert_eq!(outcome.get("steps"), Some(&steps.to_string()), "outcome steps");
    assert_eq!(checkpoint_steps(&messages).last(), Some(&steps), "the last /checkpoint is the final state");
    let last_frame = on(&messages, topics::PARTICLES_STATE)
        .last()
        .map(|m| pb::root_as_particle_frame(&m.data).expect("frame").step());
    assert_eq!(last_frame, Some(steps), "the last /particles/state is the final state");
    assert!(steps > 1000, "the run was interrupted mid-run ({steps} steps)");
}

#[test]
fn sigkill_leaves_a_readable_prefix() {
    let dir = TempDir::new("sigkill");
    let mut child = long_run(&dir);
    signal(&mut child, "-KILL");
    let out = wait_for(child, "after SIGKILL");
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(9), "{}", describe("status after SIGKILL", &out));

    assert!(!dir.join("run.mcap").exists(), "no half-written file under the final name");
    let partial = partial_recording(&dir).expect("the killed run leaves its temporary file");
    let bytes = read_bytes(&partial);
    assert!(!matches!(Summary::read(&bytes), Ok(Some(_))), "a killed recording has no summary");
    let mut messages = Vec::new();
    let mut stream_error = None;
    for m in mcap::MessageStream::new(&bytes).expect("the file starts like an MCAP file") {
        match m {
            Ok(m) => messages.push(m),
            Err(e) => {
                stream_error = Some(e);
                break;
            }
        }
    }
    assert!(stream_error.is_some(), "a killed recording ends mid-file");
    check_messages(&messages, "killed run");
    let frames: Vec<u64> = on(&messages, topics::PARTICLES_STATE)
        .iter()
        .map(|m| pb::root_as_particle_frame(&m.data).expect("frame").step())
        .collect();
    assert!(frames.first() == Some(&0), "the start frame survives ({frames:?})");
    assert!(
        frames.iter().any(|s| *s > 0),
        "a /particles/state frame after the start survives ({} frames)",
        frames.len()
    );
    let checkpoints = checkpoint_steps(&messages);
    assert_eq!(checkpoints.first(), Some(&0), "the start /checkpoint survives");
    // By default a checkpoint every 1 ms of simulated time: the killed run resumes from there
    // (`plunge resume --allow-unfinished`), not from step 0.
    assert!(checkpoints.iter().any(|s| *s > 0), "a periodic /checkpoint survives the kill ({checkpoints:?})");
}

/// `plunge run` prints a progress row (step, simulated time, depth, velocity, steps/s) on
/// stderr every `--progress-interval-s` of wall-clock time; a negative interval is refused.
#[test]
fn a_run_reports_its_progress_on_stderr() {
    let dir = TempDir::new("progress");
    // To its time cap (no arrest), a few thousand steps.
    dir.write("scene.toml", &scene_toml(|t| set(t, "stop", "arrest_window_s", 100.0)));
    cli_prepare(dir.path(), "scene.toml");
    let out = run_ok(
        "plunge run --progress-interval-s 1e-9",
        plunge_cmd(dir.path()).args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "--no-record", "--progress-interval-s", "1e-9"]),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let rows: Vec<Vec<&str>> = stderr.lines().filter(|l| l.starts_with("progress")).map(|l| l.split_whitespace().collect()).collect();
    assert_eq!(rows.first().map(|r| r[1..].to_vec()), Some(vec!["step", "t_ms", "cap_ms", "depth_mm", "vy_m/s", "steps/s"]), "{stderr}");
    let steps: Vec<u64> = rows[1..].iter().map(|r| r[1].parse().expect("a step")).collect();
    assert!(steps.len() >= 2 && steps.windows(2).all(|w| w[0] < w[1]), "rows at increasing steps: {steps:?}");
    let refused = plunge_cmd(dir.path()).args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "--progress-interval-s=-1"]).output().expect("run");
    // Preparing a bed takes no impact flags.
    let prepare_help = run_ok("plunge prepare --help", plunge_cmd(dir.path()).args(["prepare", "--help"]));
    let prepare_help = String::from_utf8_lossy(&prepare_help.stdout);
    assert!(!prepare_help.contains("--impact-speed-m-per-s") && !prepare_help.contains("--time-cap-s") && !prepare_help.contains("--progress"), "{prepare_help}");
    assert_eq!(refused.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--progress-interval-s"), "{}", describe("refusal", &refused));
}

// ---------------------------------------------------------------------------------------
// 5. Bad state: a forced unstable step.
// ---------------------------------------------------------------------------------------

/// `plunge run` with dt = 1e-4 s, five times the stability limit, forced: returns the
/// folder, the step the error names, the error line and the recording's messages.
fn unstable_run(name: &str) -> (TempDir, u64, String, Vec<u8>) {
    let dir = TempDir::new(name);
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            let time = section(t, "time");
            time.remove("steps_per_contact");
            time.insert("dt_s".into(), 1e-4.into());
            time.insert("allow_unstable_dt".into(), true.into());
            set(t, "stop", "time_cap_s", SHORT_TIME_CAP_S);
            // Slow enough that the projectile does not cross its radius in one step (a scene
            // that would is refused before it runs).
            set(t, "projectile", "impact_speed_m_per_s", 5.0);
        }),
    );
    cli_prepare(dir.path(), "scene.toml");
    let out = plunge_cmd(dir.path())
        .args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "--out-dir", ".", "-o", "run.mcap"])
        .output()
        .expect("start plunge run");
    assert!(!out.status.success(), "{}", describe("an unstable run must fail", &out));
    assert_eq!(out.status.code(), Some(1), "{}", describe("exit status", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let error_line = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("no error line: {stderr}"))
        .to_string();
    assert!(
        ["blow-up at step", "non-finite state at step", "too fast at step", "left the box at step"].iter().any(|e| error_line.contains(e))
            && error_line.contains("disc "),
        "the error names the step and a disc: {error_line}"
    );
    let failed_step: u64 = error_line
        .split("at step ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no step number in {error_line}"));
    let bytes = read_bytes(&dir.join("run.mcap"));
    (dir, failed_step, error_line, bytes)
}

#[test]
fn unstable_step_fails_with_a_complete_recording() {
    let (_dir, failed_step, error_line, bytes) = unstable_run("unstable");
    let messages = read_messages(&bytes, "failed run");
    check_messages(&messages, "failed run");
    let summary = check_summary(&bytes, &messages, "failed run");
    let errors: Vec<String> = on(&messages, topics::LOG)
        .iter()
        .map(|m| fg::root_as_log(&m.data).expect("log"))
        .filter(|l| l.level() == fg::LogLevel::ERROR)
        .map(|l| l.message().unwrap_or_default().to_string())
        .collect();
    assert_eq!(errors.len(), 1, "one ERROR /log message: {errors:?}");
    assert!(
        error_line.contains(errors[0].as_str()),
        "the /log error is the reported error: {:?} vs {error_line}",
        errors[0]
    );
    let log_time = on(&messages, topics::LOG)
        .iter()
        .find(|m| fg::root_as_log(&m.data).expect("log").level() == fg::LogLevel::ERROR)
        .map(|m| m.log_time);
    assert_eq!(log_time, Some(log_time_of(failed_step as f64 * 1e-4)), "the ERROR /log is at the failed step's time");
    let outcome = metadata_records(&bytes, &summary).remove("outcome").expect("an 'outcome' metadata record");
    assert_eq!(outcome.get("error"), Some(&errors[0]), "outcome error: {outcome:?}");
    assert_eq!(checkpoint_steps(&messages), vec![0, failed_step], "checkpoints at the start and at the failed step");
}

/// The state the error describes (after the failed step, which no sink saw) is in the
/// recording's last frame and samples, not only in its last checkpoint.
#[test]
fn unstable_step_records_the_failed_state() {
    let (_dir, failed_step, _, bytes) = unstable_run("unstable-state");
    let messages = read_messages(&bytes, "failed run");
    let last_step = |topic: &str| {
        on(&messages, topic).last().map(|m| match topic {
            topics::PARTICLES_STATE => pb::root_as_particle_frame(&m.data).expect("frame").step(),
            topics::PROJECTILE_STATE => pb::root_as_projectile_state(&m.data).expect("projectile").step(),
            _ => pb::root_as_energy(&m.data).expect("energy").step(),
        })
    };
    let got = [topics::PARTICLES_STATE, topics::PROJECTILE_STATE, topics::ENERGY].map(|t| (t, last_step(t)));
    assert_eq!(
        got,
        [topics::PARTICLES_STATE, topics::PROJECTILE_STATE, topics::ENERGY].map(|t| (t, Some(failed_step))),
        "last recorded step of each channel vs the failed step {failed_step}"
    );
}

// ---------------------------------------------------------------------------------------
// 6. Contact forces: `/contacts/forces` on request, each force the one the step applied.
// ---------------------------------------------------------------------------------------

/// Recorded with `contact_forces`, checkpoints and samples at every frame step: at each frame
/// step after the first, the recorded forces, added onto the bodies they act on, give every
/// disc's contact force of that step as its checkpoint holds it (to rounding: the bed's sums
/// run in another order), the projectile's exactly (its contacts are recorded in the order the
/// stepper adds them); their count is the step's contact count; a default recording has no
/// such channel.
#[test]
fn recorded_contact_forces_add_up_to_every_discs_contact_force() {
    let dir = TempDir::new("contact-forces");
    let scene = Scene::from_toml(&short_scene_toml(), "short small scene").expect("valid scene");
    let bed = small_bed(&scene);
    let mut impact = Impact::launch(&scene, &bed);
    let dt = scene.time.dt_s;
    let every = 10u64;
    let interval_s = every as f64 * dt;
    let options = RecorderOptions {
        frame_interval_s: interval_s,
        viewer_interval_s: interval_s,
        sample_interval_s: interval_s,
        checkpoint_interval_s: Some(interval_s),
        contact_forces: true,
        ..RecorderOptions::impact()
    };
    let (geometry, context) = impact_geometry(&scene, &impact);
    let path = dir.join("forces.mcap");
    let mut recorder =
        Recorder::create(&path, options, dt, geometry.clone(), Some(context), Vec::new(), Vec::new()).expect("recorder");
    recorder.start(&impact.world, dt).expect("start");
    impact.run(&mut recorder, &AtomicBool::new(false)).expect("the short impact runs");
    let last = impact.world.step;
    recorder.finish(&impact.world, dt).expect("finish");

    let bytes = read_bytes(&path);
    let messages = read_messages(&bytes, "contact forces");
    let forces = on(&messages, topics::CONTACT_FORCES);
    let steps: Vec<u64> = forces.iter().map(|m| pb::root_as_contact_forces(&m.data).expect("decodes").step()).collect();
    assert_eq!(steps, (1..=last / every).map(|k| k * every).collect::<Vec<_>>(), "/contacts/forces at every frame step after the first");
    let checkpoints: BTreeMap<u64, pb::Checkpoint<'_>> = on(&messages, topics::CHECKPOINT)
        .into_iter()
        .map(|m| pb::root_as_checkpoint(&m.data).expect("decodes"))
        .map(|c| (c.step(), c))
        .collect();
    let samples = |topic| -> BTreeMap<u64, &Message<'static>> {
        on(&messages, topic).into_iter().map(|m| (m.log_time, m)).collect()
    };
    let (projectile_samples, energy_samples) = (samples(topics::PROJECTILE_STATE), samples(topics::ENERGY));
    let p = impact.projectile;
    let (mut touched_projectile, mut walls_seen, mut sliding_or_sticking) = (0, 0, 0);
    for m in &forces {
        let f = pb::root_as_contact_forces(&m.data).expect("decodes");
        let what = format!("/contacts/forces at step {}", f.step());
        let records: Vec<pb::ContactForce> = f.forces().expect("forces").iter().copied().collect();
        let c = checkpoints.get(&f.step()).unwrap_or_else(|| panic!("{what}: no checkpoint at that step"));
        let n = c.x_m().expect("x").len();
        let mut sum = vec![glam::DVec2::ZERO; n];
        let mut scale = 0.0f64;
        let (x, y, radius) = (c.x_m().expect("x"), c.y_m().expect("y"), c.radius_m().expect("radius"));
        let centre = |i: u32| glam::DVec2::new(x.get(i as usize), y.get(i as usize));
        for r in &records {
            let normal = glam::DVec2::new(r.normal_x(), r.normal_y());
            assert!((normal.length() - 1.0).abs() < 1e-12, "{what}: normal {normal} is not a unit vector");
            assert!(r.overlap_m() > 0.0, "{what}: a contact of overlap {} m", r.overlap_m());
            assert!(r.normal_force_n() >= 0.0, "{what}: a pulling contact ({} N) where the normal force is clamped", r.normal_force_n());
            let on_second = normal * r.normal_force_n() + normal.perp() * r.tangential_force_n();
            sum[r.first() as usize] -= on_second;
            match r.second() as usize {
                j if j < n => {
                    assert!(r.first() < r.second(), "{what}: bodies {} and {} out of order", r.first(), r.second());
                    assert!(normal.dot(centre(r.second()) - centre(r.first())) > 0.0, "{what}: normal {normal} does not point from first to second");
                    sum[j] += on_second;
                }
                _ => {
                    // From the disc into the wall: the disc is within its radius of that side of the box.
                    let p = centre(r.first());
                    let gap_m = match (normal.x, normal.y) {
                        (nx, ny) if nx == 0.0 && ny == -1.0 => p.y,
                        (nx, ny) if nx == -1.0 && ny == 0.0 => p.x,
                        (nx, ny) if nx == 1.0 && ny == 0.0 => scene.container.width_m - p.x,
                        _ => panic!("{what}: wall normal {normal} is not one of the box's outward normals"),
                    };
                    assert!(gap_m < radius.get(r.first() as usize), "{what}: disc {} is {gap_m} m from the wall its normal points to", r.first());
                    walls_seen += 1;
                }
            }
            scale = scale.max(r.normal_force_n().abs());
            sliding_or_sticking += usize::from(r.tangential_force_n() != 0.0);
        }
        let (fx, fy) = (c.force_x_n().expect("fx"), c.force_y_n().expect("fy"));
        for (i, got) in sum.iter().enumerate() {
            let want = glam::DVec2::new(fx.get(i), fy.get(i));
            if i == p {
                assert_eq!(*got, want, "{what}: the projectile's contact force, added up in the stepper's order");
            } else {
                assert!((*got - want).length() <= 1e-12 * scale, "{what}: disc {i}: forces add up to {got}, checkpoint {want}");
            }
        }
        let t = log_time_of(f.time_s());
        let energy = pb::root_as_energy(&energy_samples[&t].data).expect("decodes");
        assert_eq!(records.len() as u32, energy.contact_count(), "{what}: one record per touching contact");
        let projectile = pb::root_as_projectile_state(&projectile_samples[&t].data).expect("decodes");
        let projectile_contacts =
            records.iter().filter(|r| (r.first() as usize == p || r.second() as usize == p) && (r.second() as usize) < n).count();
        assert_eq!(projectile_contacts as u32, projectile.contact_count(), "{what}: the projectile's contacts");
        touched_projectile += usize::from(projectile_contacts > 0);
    }
    assert!(touched_projectile > 0 && walls_seen > 0 && sliding_or_sticking > 0, "the test saw projectile contacts ({touched_projectile} frames), wall contacts ({walls_seen}) and friction ({sliding_or_sticking})");

    // Off by default: no channel at all.
    let default_path = dir.join("default.mcap");
    let mut impact = Impact::launch(&scene, &bed);
    let mut recorder = Recorder::create(&default_path, RecorderOptions::impact(), dt, geometry, Some(context), Vec::new(), Vec::new()).expect("recorder");
    recorder.start(&impact.world, dt).expect("start");
    impact.run(&mut recorder, &AtomicBool::new(false)).expect("the short impact runs");
    recorder.finish(&impact.world, dt).expect("finish");
    let summary = Summary::read(&read_bytes(&default_path)).expect("summary").expect("a summary");
    assert!(summary.channels.values().all(|c| c.topic != topics::CONTACT_FORCES), "a default recording has /contacts/forces");
}
