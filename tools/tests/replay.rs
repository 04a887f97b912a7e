//! `plunge-replay` on a tiny recording written here with `mcap::Writer` and the
//! `plunge_schemas` builders (the tools crate never runs the simulator).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::PathBuf;
use std::process::Command;

use flatbuffers::FlatBufferBuilder;
use plunge_schemas::{foxglove as fg, plunge as pb, topics, MESSAGE_ENCODING, SCHEMA_ENCODING};
use plunge_tools::replay::{
    bed_state_at, draw_picture, stream, Decoded, DecodeOptions, McapFile, MessageFilter, OutputFormat, Pacer,
    PictureOptions, ReplayError, StreamOptions, BED_STATE_HEADER,
};
use serde_json::Value;

// ---------------------------------------------------------------------------------------
// The fixture: 4 frames of 5 discs (the last one the projectile), projectile samples every
// 5 µs, one Energy, one ContactEvents (a pair beginning, a wall contact ending), one Log.

const FRAMES: usize = 4;
const DISCS: usize = 5;
const BED_RADIUS_M: f64 = 0.0005;
const PROJECTILE_RADIUS_M: f64 = 0.001;
const BOX_WIDTH_M: f64 = 0.01;
const BOX_HEIGHT_M: f64 = 0.02;
const WALL_CODE: u32 = u32::MAX - 2; // wall index 2
const SAMPLES: u64 = 7;
const ENERGY_STEP: u64 = 3;
const CONTACT_STEP: u64 = 4;
const LOG_STEP: u64 = 5;

/// Time of projectile sample `step` (every 5 µs); frames are at the even samples.
fn sample_time(step: u64) -> f64 {
    5e-6 * step as f64
}

/// Time of frame `k`.
fn frame_time(k: usize) -> f64 {
    sample_time(2 * k as u64)
}

fn log_time(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// Column values of disc `i` in frame `k`: x, y, vx, vy, angle, omega, radius (as f64, to be
/// stored as f32). Not representable exactly in f32, so widening is visible.
fn disc(k: usize, i: usize) -> [f64; 7] {
    let (k, fi) = (k as f64, i as f64);
    let radius = if i + 1 == DISCS { PROJECTILE_RADIUS_M } else { BED_RADIUS_M };
    let y = if i + 1 == DISCS { 0.004 - 1e-4 * k } else { 0.0005 + 1.1e-3 * (fi % 2.0) };
    [0.0011 + 0.0021 * fi + 1.3e-6 * k, y, 0.1 * fi - 0.7 * k, -1.3 * k - 0.01 * fi, 0.01 * fi, 3.3 * k, radius]
}

/// Projectile sample at `t`: every field distinct and not round.
fn projectile_values(t: f64) -> [f64; 11] {
    [0.005, 0.004 - 35.0 * t, 0.01, -35.0 + 1e5 * t, 0.1, 0.2, 1e-3 * t, 2.5, 1.25e-6, 0.0012 + 10.0 * t, t]
}

const ENERGY: [f64; 8] = [4.8e-3, 4.7e-12, 1.95e-6, 3.85e-11, 1.0e-4, 2.0e-5, -8.47e-22, 0.031];

struct Channels {
    ids: BTreeMap<&'static str, u16>,
    sequences: BTreeMap<&'static str, u32>,
}

fn write_message<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    ch: &mut Channels,
    topic: &'static str,
    t: f64,
    data: &[u8],
) {
    let sequence = ch.sequences.entry(topic).or_insert(0);
    let header =
        mcap::records::MessageHeader { channel_id: ch.ids[topic], sequence: *sequence, log_time: log_time(t), publish_time: log_time(t) };
    *sequence += 1;
    w.write_to_known_channel(&header, data).expect("write message");
}

fn particle_frame(fbb: &mut FlatBufferBuilder<'_>, k: usize) -> Vec<u8> {
    fbb.reset();
    let ids: Vec<u32> = (0..DISCS as u32).collect();
    let id = fbb.create_vector(&ids);
    let mut col = |c: usize| {
        let v: Vec<f32> = (0..DISCS).map(|i| disc(k, i)[c] as f32).collect();
        fbb.create_vector(&v)
    };
    let cols: Vec<_> = (0..7).map(&mut col).collect();
    let root = pb::ParticleFrame::create(
        fbb,
        &pb::ParticleFrameArgs {
            step: 10 * k as u64,
            time_s: frame_time(k),
            id: Some(id),
            x_m: Some(cols[0]),
            y_m: Some(cols[1]),
            vx_m_per_s: Some(cols[2]),
            vy_m_per_s: Some(cols[3]),
            angle_rad: Some(cols[4]),
            omega_rad_per_s: Some(cols[5]),
            radius_m: Some(cols[6]),
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn projectile_state(fbb: &mut FlatBufferBuilder<'_>, step: u64, t: f64) -> Vec<u8> {
    fbb.reset();
    let v = projectile_values(t);
    let root = pb::ProjectileState::create(
        fbb,
        &pb::ProjectileStateArgs {
            step,
            time_s: t,
            x_m: v[0],
            y_m: v[1],
            vx_m_per_s: v[2],
            vy_m_per_s: v[3],
            angle_rad: v[4],
            omega_rad_per_s: v[5],
            force_x_n: v[6],
            force_y_n: v[7],
            torque_n_m: v[8],
            contact_count: 3,
            depth_m: v[9],
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn energy(fbb: &mut FlatBufferBuilder<'_>) -> Vec<u8> {
    fbb.reset();
    let e = ENERGY;
    let root = pb::Energy::create(
        fbb,
        &pb::EnergyArgs {
            step: 15,
            time_s: sample_time(ENERGY_STEP),
            kinetic_j: e[0],
            rotational_j: e[1],
            gravitational_j: e[2],
            elastic_j: e[3],
            dissipated_normal_j: e[4],
            dissipated_friction_j: e[5],
            balance_error_j: e[6],
            max_overlap_ratio: e[7],
            contact_count: 7,
            slept_j: 0.0,
            lever_arm_work_j: 0.0,
            // A recording of before the booked works.
            contact_work_j: None,
            gravity_work_j: None,
            half_kick_j: None,
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn contacts(fbb: &mut FlatBufferBuilder<'_>) -> Vec<u8> {
    fbb.reset();
    let events = [
        pb::ContactEvent::new(19e-6, 0.002, 0.001, 0.6, 0.8, 1.5e-8, 2.5e-5, 0, 1, 0),
        pb::ContactEvent::new(20e-6, 0.0095, 0.0005, 1.0, 0.0, -1e-9, 7.5e-5, 3, WALL_CODE, 1),
    ];
    let events = fbb.create_vector(&events);
    let root = pb::ContactEvents::create(fbb, &pb::ContactEventsArgs { step: 20, time_s: sample_time(CONTACT_STEP), events: Some(events) });
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn log(fbb: &mut FlatBufferBuilder<'_>) -> Vec<u8> {
    fbb.reset();
    let ns = log_time(sample_time(LOG_STEP));
    let time = fg::Time::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32);
    let message = fbb.create_string("overlap, beyond \"validity\"");
    let name = fbb.create_string("plunge");
    let root = fg::Log::create(
        fbb,
        &fg::LogArgs { timestamp: Some(&time), level: fg::LogLevel::WARNING, message: Some(message), name: Some(name), file: None, line: 0 },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// The fixture as MCAP bytes (zstd chunks, flushed around frames as the simulator does).
fn recording(summary: bool) -> Vec<u8> {
    let options = mcap::WriteOptions::new().chunk_size(Some(4096)).emit_summary_records(summary).emit_summary_offsets(summary);
    let mut w = options.create(Cursor::new(Vec::new())).expect("writer");
    let mut ch = Channels { ids: BTreeMap::new(), sequences: BTreeMap::new() };
    for (topic, info) in topics::ALL {
        let schema = w.add_schema(info.name, SCHEMA_ENCODING, info.bfbs).expect("schema");
        ch.ids.insert(topic, w.add_channel(schema, topic, MESSAGE_ENCODING, &BTreeMap::new()).expect("channel"));
    }
    let scene: BTreeMap<String, String> = [
        ("bed.radius_m", BED_RADIUS_M.to_string()),
        ("box.width_m", BOX_WIDTH_M.to_string()),
        ("box.height_m", BOX_HEIGHT_M.to_string()),
        ("projectile.radius_m", PROJECTILE_RADIUS_M.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let run: BTreeMap<String, String> = [("kind".to_string(), "impact".to_string())].into();
    w.write_metadata(&mcap::records::Metadata { name: "scene".into(), metadata: scene }).expect("metadata");
    w.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata: run }).expect("metadata");
    let mut fbb = FlatBufferBuilder::new();
    for step in 0..SAMPLES {
        let t = sample_time(step);
        write_message(&mut w, &mut ch, topics::PROJECTILE_STATE, t, &projectile_state(&mut fbb, step, t));
        if step % 2 == 0 {
            w.flush().expect("flush");
            write_message(&mut w, &mut ch, topics::PARTICLES_STATE, t, &particle_frame(&mut fbb, (step / 2) as usize));
            w.flush().expect("flush");
        }
        match step {
            ENERGY_STEP => write_message(&mut w, &mut ch, topics::ENERGY, t, &energy(&mut fbb)),
            CONTACT_STEP => write_message(&mut w, &mut ch, topics::CONTACTS, t, &contacts(&mut fbb)),
            LOG_STEP => write_message(&mut w, &mut ch, topics::LOG, t, &log(&mut fbb)),
            _ => {}
        }
    }
    w.finish().expect("finish");
    w.into_inner().into_inner()
}

// ---------------------------------------------------------------------------------------
// Helpers.

fn indexed() -> McapFile {
    McapFile::from_bytes("fixture.mcap", recording(true)).expect("open fixture")
}

/// The fixture cut right after its data section (an unfinished recording: no summary, no
/// footer).
fn truncated_bytes() -> Vec<u8> {
    let bytes = recording(true);
    let footer = mcap::read::footer(&bytes).expect("footer");
    assert!(footer.summary_start > 0);
    bytes[..footer.summary_start as usize].to_vec()
}

fn filter(include: &[&str], exclude: &[&str], start: u64, end: Option<u64>) -> MessageFilter {
    let s = |v: &[&str]| v.iter().map(|p| p.to_string()).collect::<Vec<_>>();
    MessageFilter::new(&s(include), &s(exclude), start, end).expect("filter")
}

fn output(file: &McapFile, filter: &MessageFilter, format: OutputFormat) -> String {
    let mut out = Vec::new();
    stream(file, filter, StreamOptions { format, ..Default::default() }, &mut out).expect("stream");
    String::from_utf8(out).expect("utf-8")
}

fn json_lines(file: &McapFile, filter: &MessageFilter) -> Vec<Value> {
    output(file, filter, OutputFormat::JsonLines).lines().map(|l| serde_json::from_str(l).expect("json line")).collect()
}

fn topics_of(lines: &[Value]) -> Vec<String> {
    lines.iter().map(|l| l["topic"].as_str().expect("topic").to_string()).collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plunge-replay-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}


/// The raw text of `"key":` in a JSON line (an array or a scalar), for exact float parsing:
/// serde_json's default parser (without `float_roundtrip`) can be 1 ulp off, Rust's is exact.
fn raw<'a>(line: &'a str, key: &str) -> &'a str {
    let pattern = format!("\"{key}\":");
    let start = line.find(&pattern).unwrap_or_else(|| panic!("no {key} in {line}")) + pattern.len();
    let rest = &line[start..];
    let end = if rest.starts_with('[') { rest.find(']').expect("array end") + 1 } else { rest.find([',', '}']).expect("end") };
    &rest[..end]
}

/// The numbers of `"key":[…]` or `"key":x` in a JSON line, parsed exactly.
fn exact(line: &str, key: &str) -> Vec<f64> {
    raw(line, key).trim_matches(['[', ']']).split(',').map(|x| x.parse().expect("number")).collect()
}

// ---------------------------------------------------------------------------------------
// The stream.

#[test]
fn json_lines_hold_the_written_values() {
    let text = output(&indexed(), &MessageFilter::all(), OutputFormat::JsonLines);
    let texts: Vec<&str> = text.lines().collect();
    let lines: Vec<Value> = texts.iter().map(|l| serde_json::from_str(l).expect("json line")).collect();
    assert_eq!(lines.len(), SAMPLES as usize + FRAMES + 3, "projectile samples, frames, energy, contacts, log");
    let of_topic = |topic: &str| -> Vec<(&str, &Value)> {
        texts.iter().copied().zip(&lines).filter(|(_, l)| l["topic"] == topic).collect()
    };

    let frames = of_topic(topics::PARTICLES_STATE);
    assert_eq!(frames.len(), FRAMES);
    for (k, (line, f)) in frames.iter().enumerate() {
        let m = &f["data"];
        assert_eq!(m["step"], 10 * k as u64);
        assert_eq!(exact(line, "time_s"), [frame_time(k)]);
        assert_eq!(f["sequence"], k as u64);
        let ns = log_time(frame_time(k));
        let envelope = format!(r#"{{"topic":"{}","sequence":{k},"log_time":{}.{:09},"publish_time":{}.{:09},"data":{{"#, topics::PARTICLES_STATE, ns / 1_000_000_000, ns % 1_000_000_000, ns / 1_000_000_000, ns % 1_000_000_000);
        assert!(line.starts_with(&envelope), "the envelope of mcap cat --json, times in exact decimal seconds: {line:.120}");
        assert_eq!(m["id"], serde_json::json!([0, 1, 2, 3, 4]));
        let names = ["x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s", "radius_m"];
        for (c, name) in names.iter().enumerate() {
            let expected: Vec<f64> = (0..DISCS).map(|i| f64::from(disc(k, i)[c] as f32)).collect();
            assert_eq!(exact(line, name), expected, "frame {k} column {name}: f32 widened exactly");
        }
    }

    let samples = of_topic(topics::PROJECTILE_STATE);
    assert_eq!(samples.len(), SAMPLES as usize);
    let names = [
        "x_m",
        "y_m",
        "vx_m_per_s",
        "vy_m_per_s",
        "angle_rad",
        "omega_rad_per_s",
        "force_x_n",
        "force_y_n",
        "torque_n_m",
        "depth_m",
    ];
    for (step, (line, s)) in samples.iter().enumerate() {
        let t = sample_time(step as u64);
        let v = projectile_values(t);
        assert_eq!(exact(line, "time_s"), [t]);
        assert_eq!(s["data"]["contact_count"], 3);
        for (name, expected) in names.iter().zip(v.iter().take(10)) {
            assert_eq!(exact(line, name), [*expected], "sample {step} field {name}: f64 exact");
        }
    }

    let (energy_line, energy) = of_topic(topics::ENERGY)[0];
    let energy = &energy["data"];
    let names = [
        "kinetic_j",
        "rotational_j",
        "gravitational_j",
        "elastic_j",
        "dissipated_normal_j",
        "dissipated_friction_j",
        "balance_error_j",
        "max_overlap_ratio",
    ];
    for (name, expected) in names.iter().zip(ENERGY) {
        assert_eq!(exact(energy_line, name), [expected], "energy {name}");
    }
    assert_eq!(energy["contact_count"], 7);

    let contacts = lines.iter().find(|l| l["topic"] == topics::CONTACTS).expect("contacts")["data"].clone();
    let events = contacts["events"].as_array().expect("events");
    assert_eq!(events.len(), 2);
    assert_eq!((events[0]["kind"].as_str(), events[0]["first"].as_u64(), events[0]["second"].as_u64()), (Some("begin"), Some(0), Some(1)));
    assert!(events[0]["wall"].is_null());
    assert_eq!(events[0]["normal_y"].as_f64(), Some(0.8));
    assert_eq!(events[1]["kind"], "end");
    assert_eq!(events[1]["second"], u64::from(WALL_CODE));
    assert_eq!(events[1]["wall"], 2, "second = 4294967295 − wall index");
    assert_eq!(events[1]["peak_normal_force_n"].as_f64(), Some(7.5e-5));

    let log = lines.iter().find(|l| l["topic"] == topics::LOG).expect("log")["data"].clone();
    assert_eq!(log["level"], "WARNING");
    assert_eq!(log["message"], "overlap, beyond \"validity\"");
    assert_eq!(log["timestamp"]["nsec"], log_time(sample_time(LOG_STEP)));
}

/// The log time of a JSON line (decimal seconds, as `mcap cat --json`) in ns.
fn log_time_ns(line: &Value) -> u64 {
    (line["log_time"].as_f64().expect("log_time in s") * 1e9).round() as u64
}

#[test]
fn messages_come_in_log_time_order() {
    let lines = json_lines(&indexed(), &MessageFilter::all());
    let times: Vec<u64> = lines.iter().map(|l| log_time_ns(l)).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
    let first_at_contact = lines.iter().position(|l| log_time_ns(l) == log_time(sample_time(CONTACT_STEP))).expect("t = 20 µs");
    // Ties keep the file order: projectile sample, frame, then contacts.
    assert_eq!(
        topics_of(&lines[first_at_contact..first_at_contact + 3]),
        [topics::PROJECTILE_STATE, topics::PARTICLES_STATE, topics::CONTACTS]
    );
}

#[test]
fn topic_regexes_select_and_exclude() {
    let file = indexed();
    // Whole topics, as in plunge-slice and mcap filter: a prefix or a part selects nothing.
    let frames = json_lines(&file, &filter(&["/particles/state"], &[], 0, None));
    assert_eq!(topics_of(&frames), vec![topics::PARTICLES_STATE; FRAMES]);
    assert!(json_lines(&file, &filter(&["/particles"], &[], 0, None)).is_empty());
    assert!(json_lines(&file, &filter(&["energy"], &[], 0, None)).is_empty());
    let two = json_lines(&file, &filter(&["/energy", "/log"], &[], 0, None));
    assert_eq!(topics_of(&two), [topics::ENERGY, topics::LOG]);
    let alternation = json_lines(&file, &filter(&["/energy|/log"], &[], 0, None));
    assert_eq!(topics_of(&alternation), topics_of(&two), "an alternation is anchored as a whole");
    let all_but_projectile = json_lines(&file, &filter(&[], &["/projectile/.*"], 0, None));
    assert_eq!(all_but_projectile.len(), FRAMES + 3);
    assert!(MessageFilter::new(&["(".into()], &[], 0, None).is_err());
    assert!(MessageFilter::new(&["/energy".into()], &["/log".into()], 0, None).is_err(), "-y and -n exclude each other");
}

#[test]
fn time_range_is_half_open() {
    let file = indexed();
    let frames = json_lines(&file, &filter(&["^/particles/state$"], &[], log_time(10e-6), Some(log_time(30e-6))));
    let times: Vec<f64> = frames.iter().map(|f| f["data"]["time_s"].as_f64().expect("t")).collect();
    assert_eq!(times, [frame_time(1), frame_time(2)], "[start, end): 30 µs excluded");
    let from_25us = json_lines(&file, &filter(&[], &[], log_time(25e-6), None));
    assert_eq!(topics_of(&from_25us), [topics::PROJECTILE_STATE, topics::LOG, topics::PROJECTILE_STATE, topics::PARTICLES_STATE]);
    assert!(MessageFilter::new(&[], &[], 10, Some(5)).is_err());
}

#[test]
fn only_the_chunks_of_selected_topics_are_read() {
    let file = indexed();
    let total = file.summary().expect("summary").chunk_indexes.len();
    assert!(total >= 4, "the fixture has several chunks ({total})");
    let log_filter = filter(&["^/log$"], &[], 0, None);
    let mut messages = file.messages(&log_filter);
    assert_eq!(messages.by_ref().count(), 1);
    assert_eq!(messages.chunks_read(), 1, "one of {total} chunks holds /log");
    let late = filter(&["^/projectile/state$"], &[], log_time(30e-6), None);
    let mut messages = file.messages(&late);
    assert_eq!(messages.by_ref().count(), 1);
    assert!(messages.chunks_read() < total);
}

#[test]
fn csv_takes_one_topic() {
    let file = indexed();
    let csv = output(&file, &filter(&["^/particles/state$"], &[], 0, None), OutputFormat::Csv);
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "log_time_ns,sequence,step,time_s,id,x_m,y_m,vx_m_per_s,vy_m_per_s,angle_rad,omega_rad_per_s,radius_m");
    assert_eq!(rows.len(), 1 + FRAMES * DISCS, "one row per disc per frame");
    let last: Vec<&str> = rows[rows.len() - 1].split(',').collect();
    assert_eq!(last[4], "4");
    assert_eq!(last[5].parse::<f32>().expect("x"), disc(3, 4)[0] as f32);

    let log = output(&file, &filter(&["^/log$"], &[], 0, None), OutputFormat::Csv);
    assert!(log.lines().nth(1).expect("row").contains(",WARNING,plunge,\"overlap, beyond \"\"validity\"\"\","), "{log}");

    let mut out = Vec::new();
    let err = stream(&file, &filter(&["^/(energy|log)$"], &[], 0, None), StreamOptions { format: OutputFormat::Csv, ..Default::default() }, &mut out)
        .expect_err("two topics");
    assert!(err.to_string().contains("single topic"), "{err}");
    assert!(out.is_empty(), "nothing written before the check");
}

// ---------------------------------------------------------------------------------------
// The bed at a time.

#[test]
fn at_picks_the_frame_at_or_before_and_prints_every_disc() {
    let file = indexed();
    let f = bed_state_at(&file, 25e-6, false).expect("frame");
    assert_eq!(f.frame.time_s, frame_time(2), "the frame just before 25 µs");
    assert_eq!(bed_state_at(&file, frame_time(3), false).expect("frame").frame.time_s, frame_time(3), "a frame exactly at T");
    assert_eq!(bed_state_at(&file, 29.9999e-6, false).expect("frame").frame.time_s, frame_time(2), "just before a frame");
    // Beyond the recording: refused, naming its last frame, unless the nearest is asked for.
    let err = bed_state_at(&file, 1.0, false).expect_err("after the end");
    assert!(matches!(err, ReplayError::Unavailable { .. }) && err.to_string().contains("beyond the recording"), "{err}");
    assert_eq!(bed_state_at(&file, 1.0, true).expect("frame").frame.time_s, frame_time(3), "--nearest: the last frame");
    assert_eq!(bed_state_at(&file, 29.9999e-6, true).expect("frame").frame.time_s, frame_time(3), "--nearest: the nearer frame");
    let err = bed_state_at(&file, -1e-6, false).expect_err("before the first frame");
    assert!(matches!(err, ReplayError::Unavailable { .. }), "{err}");
    assert_eq!(bed_state_at(&file, -1e-6, true).expect("frame").frame.time_s, frame_time(0), "--nearest: the first frame");

    let mut out = Vec::new();
    plunge_tools::replay::write_bed_state_csv(&mut out, &f.frame).expect("csv");
    let text = String::from_utf8(out).expect("utf-8");
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], BED_STATE_HEADER);
    assert_eq!(rows.len(), 1 + DISCS);
    for (i, row) in rows[1..].iter().enumerate() {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[0], i.to_string());
        let values: Vec<f32> = cells[1..].iter().map(|c| c.parse().expect("number")).collect();
        let expected: Vec<f32> = disc(2, i).iter().map(|v| *v as f32).collect();
        assert_eq!(values, expected, "disc {i}: every column reads back to the stored f32");
    }
}

// ---------------------------------------------------------------------------------------
// Pictures.

#[test]
fn pictures_are_written_as_png_and_svg() {
    let file = indexed();
    let dir = temp_dir("pictures");
    let options = PictureOptions { times_s: Some(vec![0.0, 12e-6, frame_time(3)]), ..Default::default() };

    let png = dir.join("figure1.png");
    let report = draw_picture(&file, &png, &options).expect("png");
    let bytes = std::fs::read(&png).expect("read png");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "PNG signature");
    let frame_times: Vec<f64> = report.panels.iter().map(|p| p.frame_time_s).collect();
    assert_eq!(frame_times, [frame_time(0), frame_time(1), frame_time(3)]);
    assert_eq!(report.projectile.index, Some(DISCS - 1));
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    assert_eq!(report.container.map(|b| b.width_m), Some(BOX_WIDTH_M));
    assert_eq!(report.scale_bar_m, 2e-3);
    // One colour scale for all panels, 0 to the 99th percentile of the bed discs' speeds
    // (projectile excluded): with 12 bed discs drawn, the fastest.
    let fastest = [0, 1, 3]
        .iter()
        .flat_map(|k| (0..DISCS - 1).map(move |i| disc(*k, i)))
        .map(|d| f64::from(d[2] as f32).hypot(f64::from(d[3] as f32)))
        .fold(0.0, f64::max);
    assert_eq!((report.speed_max_m_per_s, report.fastest_m_per_s), (fastest, fastest));

    let svg = dir.join("figure1.svg");
    let report = draw_picture(&file, &svg, &options).expect("svg");
    let text = std::fs::read_to_string(&svg).expect("read svg");
    assert!(text.starts_with("<svg"), "SVG document");
    // One filled circle per disc per panel, plus the projectile's rim in each panel.
    assert_eq!(text.matches("<circle").count(), report.panels.len() * (DISCS + 1));
    assert!(text.contains("t = 0.010 ms") && text.contains("2 mm"), "titles in ms and the scale bar");

    // Default times: five, evenly spaced from the first frame to the last.
    let report = draw_picture(&file, &dir.join("default.svg"), &PictureOptions::default()).expect("default");
    let requested: Vec<f64> = report.panels.iter().map(|p| p.requested_s).collect();
    let last = frame_time(3);
    assert_eq!(requested, [0.0, 0.25 * last, 0.5 * last, 0.75 * last, last]);
    let used: Vec<f64> = report.panels.iter().map(|p| p.frame_time_s).collect();
    assert_eq!(used, [0.0, 0.0, frame_time(1), frame_time(2), frame_time(3)]);

    // A fixed colour scale: the same for any run, given; an impossible one refused.
    let fixed = PictureOptions { speed_range_m_per_s: Some((0.5, 2.0 * fastest)), ..options.clone() };
    let report = draw_picture(&file, &dir.join("fixed.svg"), &fixed).expect("fixed scale");
    assert_eq!((report.speed_min_m_per_s, report.speed_max_m_per_s), (0.5, 2.0 * fastest));
    let text = std::fs::read_to_string(dir.join("fixed.svg")).expect("read svg");
    assert!(text.contains("0.5") && !text.contains(&format!("≥ {}", 2.0 * fastest)), "the scale's bottom is labelled");
    for bad in [(2.0, 1.0), (-1.0, 1.0), (0.0, f64::INFINITY)] {
        let options = PictureOptions { speed_range_m_per_s: Some(bad), ..options.clone() };
        assert!(draw_picture(&file, &dir.join("bad.svg"), &options).is_err(), "{bad:?} refused");
    }
    // The projectile in the viewer's orange.
    assert!(std::fs::read_to_string(&svg).expect("svg").to_ascii_uppercase().contains("#FF8C00"), "projectile orange");

    assert!(draw_picture(&file, &dir.join("figure.jpg"), &options).is_err(), "only .png and .svg");
    // 20,000 times asked for 7.5 GB: the panel count is bounded, refused before any frame is read.
    let many = PictureOptions { times_s: Some(vec![0.0; 20_000]), ..options.clone() };
    let error = draw_picture(&file, &dir.join("many.svg"), &many).expect_err("too many panels").to_string();
    assert!(error.contains("20000 times") && error.contains("at most 24 panels"), "{error}");
    assert!(!dir.join("many.svg").exists());
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------
// Files without a summary.

#[test]
fn files_without_summary_replay_the_same() {
    let reference = output(&indexed(), &MessageFilter::all(), OutputFormat::JsonLines);
    // A cut file is refused unless reading it unfinished is asked for.
    let refused = McapFile::from_bytes("cut.mcap", truncated_bytes()).expect_err("an unfinished file is refused");
    assert!(refused.to_string().contains("cut.mcap: not finished"), "{refused}");
    let truncated = McapFile::from_bytes_with("cut.mcap", truncated_bytes(), true).expect("open truncated");
    let no_summary = McapFile::from_bytes("nosummary.mcap", recording(false)).expect("open without summary");
    for file in [&truncated, &no_summary] {
        assert!(file.summary().is_none(), "{}: read linearly", file.name());
        assert!(!file.notes().is_empty(), "{}: says so", file.name());
        assert_eq!(output(file, &MessageFilter::all(), OutputFormat::JsonLines), reference, "{}", file.name());
        assert_eq!(file.metadata_value("run", "kind"), Some("impact"), "{}: metadata found linearly", file.name());
        let frames = json_lines(file, &filter(&["^/particles/state$"], &[], log_time(10e-6), Some(log_time(30e-6))));
        assert_eq!(frames.len(), 2);
        assert_eq!(bed_state_at(file, 25e-6, false).expect("frame").frame.time_s, frame_time(2));
        let dir = temp_dir(&format!("linear-{}", file.name()));
        let report = draw_picture(file, &dir.join("p.svg"), &PictureOptions::default()).expect("picture");
        assert_eq!(report.panels.len(), 5);
        std::fs::remove_dir_all(&dir).ok();
    }
    // Cut in the middle of the last chunk: everything before it, then the error.
    let bytes = truncated_bytes();
    let damaged = McapFile::from_bytes_with("damaged.mcap", bytes[..bytes.len() - 40].to_vec(), true).expect("open damaged");
    let results: Vec<_> = damaged.messages(&MessageFilter::all()).collect();
    assert!(results.last().expect("something").is_err(), "ends with the error");
    assert!(results.len() > 5 && results[..results.len() - 1].iter().all(Result::is_ok));
}

#[test]
fn files_read_from_disk_replay_as_from_memory() {
    // A finished file on disk is read where its indexes point (not copied whole into memory):
    // every message, frame and metadata record must come out as from the whole file's bytes.
    let dir = temp_dir("on-disk");
    let path = dir.join("fixture.mcap");
    std::fs::write(&path, recording(true)).expect("write fixture");
    let on_disk = McapFile::open(&path).expect("open from disk");
    let in_memory = indexed();
    assert!(on_disk.summary().is_some(), "read through its indexes");
    assert_eq!(on_disk.metadata(), in_memory.metadata());
    let all = filter(&[], &[], 0, None);
    assert_eq!(json_lines(&on_disk, &all), json_lines(&in_memory, &all));
    for k in 0..4 {
        let (a, b) = (bed_state_at(&on_disk, frame_time(k), false).expect("frame"), bed_state_at(&in_memory, frame_time(k), false).expect("frame"));
        assert_eq!(a, b, "frame {k}");
    }
    // One flipped byte in a particle frame's chunk refuses the file at open (data-section CRC),
    // although no reader of the projectile track would decompress that chunk.
    let mut bytes = recording(true);
    let frame_chunk = on_disk.summary().expect("summary").chunk_indexes.iter().max_by_key(|c| c.chunk_length).expect("chunk").clone();
    bytes[(frame_chunk.chunk_start_offset + frame_chunk.chunk_length / 2) as usize] ^= 0x10;
    std::fs::write(&path, &bytes).expect("write damaged");
    let err = McapFile::open(&path).expect_err("a damaged file is refused");
    assert!(err.to_string().contains("data section") && err.to_string().contains("CRC"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn decode_errors_name_file_topic_and_sequence() {
    let mut w = mcap::WriteOptions::new().create(Cursor::new(Vec::new())).expect("writer");
    let schema = w.add_schema("plunge.Energy", SCHEMA_ENCODING, plunge_schemas::schema::ENERGY.bfbs).expect("schema");
    let channel = w.add_channel(schema, topics::ENERGY, MESSAGE_ENCODING, &BTreeMap::new()).expect("channel");
    let header = mcap::records::MessageHeader { channel_id: channel, sequence: 41, log_time: 5, publish_time: 5 };
    w.write_to_known_channel(&header, b"not a flatbuffer").expect("write");
    w.finish().expect("finish");
    let file = McapFile::from_bytes("bad.mcap", w.into_inner().into_inner()).expect("open");
    let mut out = Vec::new();
    let err = stream(&file, &MessageFilter::all(), StreamOptions::default(), &mut out).expect_err("bad payload");
    match &err {
        ReplayError::Decode { path, topic, sequence, .. } => {
            assert_eq!((path.as_str(), topic.as_str(), *sequence), ("bad.mcap", topics::ENERGY, 41));
        }
        other => panic!("wrong error {other}"),
    }
    assert!(err.to_string().contains("bad.mcap: topic /energy, sequence 41"), "{err}");
}

#[test]
fn scene_updates_are_summarised_unless_full() {
    let mut fbb = FlatBufferBuilder::new();
    let sphere = fg::SpherePrimitive::create(&mut fbb, &fg::SpherePrimitiveArgs::default());
    let spheres = fbb.create_vector(&[sphere, sphere]);
    let id = fbb.create_string("bed");
    let entity = fg::SceneEntity::create(&mut fbb, &fg::SceneEntityArgs { id: Some(id), spheres: Some(spheres), ..Default::default() });
    let entities = fbb.create_vector(&[entity]);
    let root = fg::SceneUpdate::create(&mut fbb, &fg::SceneUpdateArgs { deletions: None, entities: Some(entities) });
    fbb.finish(root, None);
    let mut w = mcap::WriteOptions::new().create(Cursor::new(Vec::new())).expect("writer");
    let info = plunge_schemas::schema::SCENE_UPDATE;
    let schema = w.add_schema(info.name, SCHEMA_ENCODING, info.bfbs).expect("schema");
    let channel = w.add_channel(schema, topics::PARTICLES_SCENE, MESSAGE_ENCODING, &BTreeMap::new()).expect("channel");
    let header = mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
    w.write_to_known_channel(&header, fbb.finished_data()).expect("write");
    w.finish().expect("finish");
    let file = McapFile::from_bytes("scene.mcap", w.into_inner().into_inner()).expect("open");
    let message = file.messages(&MessageFilter::all()).next().expect("one").expect("ok");
    for full in [false, true] {
        let decoded = plunge_tools::replay::decode_payload(&message, DecodeOptions { full_scene: full }).expect("decode");
        let Decoded::SceneUpdate(u) = decoded else { panic!("not a scene update") };
        assert_eq!((u.entities[0].id.as_deref(), u.entities[0].sphere_count), (Some("bed"), 2));
        assert_eq!(u.entities[0].spheres.as_ref().map(Vec::len), full.then_some(2));
    }
}

// ---------------------------------------------------------------------------------------
// Pacing.

#[test]
fn pace_schedules_messages_in_simulated_time() {
    let pacer = Pacer::new(1000.0, 1.0);
    assert_eq!(pacer.due_after_first(0, 2_000_000).as_secs_f64(), 2.0, "2 ms simulated at 1000× = 2 s");
    assert_eq!(Pacer::new(1000.0, 1000.0).due_after_first(0, 2_000_000).as_secs_f64(), 0.002, "log time already stretched");
    assert!(!Pacer::new(0.0, 1.0).is_active());

    // 30 µs of recording at 200× takes at least 6 ms.
    let file = indexed();
    let start = std::time::Instant::now();
    let mut out = Vec::new();
    stream(&file, &MessageFilter::all(), StreamOptions { pace: 200.0, ..Default::default() }, &mut out).expect("paced");
    assert!(start.elapsed().as_secs_f64() >= 0.006, "{:?}", start.elapsed());
}

// ---------------------------------------------------------------------------------------
// The binary.

#[test]
fn binary_end_to_end() {
    let dir = temp_dir("binary");
    let path = dir.join("run.mcap");
    std::fs::write(&path, recording(true)).expect("write fixture");
    let exe = env!("CARGO_BIN_EXE_plunge-replay");

    let out = Command::new(exe).arg(&path).args(["-y", "^/projectile/state$", "-s", "0.000005", "-e", "0.00002"]).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<Value> =
        String::from_utf8(out.stdout).expect("utf-8").lines().map(|l| serde_json::from_str(l).expect("json")).collect();
    let times: Vec<f64> = lines.iter().map(|l| l["data"]["time_s"].as_f64().expect("t")).collect();
    assert_eq!(times, [sample_time(1), sample_time(2), sample_time(3)]);

    let out = Command::new(exe).arg(&path).args(["--at-s", "0.000025"]).output().expect("run");
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    assert_eq!(stdout.lines().count(), 1 + DISCS);
    assert!(stdout.starts_with(BED_STATE_HEADER));
    let expected = format!("frame at t = {:e} s", frame_time(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(&expected), "{}", String::from_utf8_lossy(&out.stderr));

    let png = dir.join("fig.png");
    let out = Command::new(exe).arg(&path).arg("--picture").arg(&png).args(["--times-s", "0,0.00001,0.00003"]).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(&png).expect("png").starts_with(b"\x89PNG"));
    assert!(out.stdout.is_empty(), "data only on stdout; the picture goes to its file");

    let out = Command::new(exe).arg(&path).arg("--csv").output().expect("run");
    assert_eq!(out.status.code(), Some(1), "several topics for CSV");
    assert!(String::from_utf8_lossy(&out.stderr).contains("single topic"));
    let out = Command::new(exe).arg(dir.join("missing.mcap")).output().expect("run");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.mcap"));

    let help = Command::new(exe).arg("--help").output().expect("run");
    let help = String::from_utf8(help.stdout).expect("utf-8");
    for flag in ["--include-topic-regex", "--exclude-topic-regex", "--start-secs", "--end-secs", "--pace", "--at-s", "--picture", "--times-s"] {
        assert!(help.contains(flag), "--help lists {flag}");
    }
    assert!(help.contains("(ns)") && help.contains("(s)"), "--help gives units");
    std::fs::remove_dir_all(&dir).ok();
}
