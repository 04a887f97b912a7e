//! Issue 35 item 9: files that contradict themselves, every CRC, index and summary written
//! afresh by the mcap crate's writer (so that no integrity check can catch them), are refused
//! by every tool, naming the record: plunge-stats, plunge-replay (stream and --at-s) and
//! plunge-slice without --recover. The corpus is the golden run rewritten with one edit each:
//! - a duplicated run of messages (as a chunk copied twice), at the start, middle and end;
//! - a message's log time moved away from its payload's time (three topics);
//! - a second `outcome` or `scene` record;
//! - a stop reason outside its set;
//! - a channel whose schema or payloads are another topic's;
//! - the scene contradicted by the data (the impact speed against the first sample, the bed
//!   count against the frames).
//!
//! The same rewrite without an edit, and with its message indexes left out (the chunks whole),
//! reads as the golden run does: the rewriter is faithful, and missing indexes fall back to
//! reading the chunks. With `PLUNGE_CONTRADICTIONS_OUT=DIR` the corpus is also written to DIR
//! for the Python reader's check (tests/python/contradictions.py, from tests/run.sh).

use std::borrow::Cow;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

const STATS: &str = env!("CARGO_BIN_EXE_plunge-stats");
const REPLAY: &str = env!("CARGO_BIN_EXE_plunge-replay");
const SLICE: &str = env!("CARGO_BIN_EXE_plunge-slice");

fn golden() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/golden/run.mcap")).expect("golden run")
}

/// A recording's content, as the writer needs it again.
struct Content {
    messages: Vec<mcap::Message<'static>>,
    metadata: Vec<mcap::records::Metadata>,
    attachments: Vec<mcap::Attachment<'static>>,
}

fn content(bytes: &[u8]) -> Content {
    let messages = mcap::MessageStream::new(bytes).expect("stream").map(|m| m.expect("message")).collect();
    let summary = mcap::Summary::read(bytes).expect("summary").expect("a summary");
    let metadata = summary.metadata_indexes.iter().map(|i| mcap::read::metadata(bytes, i).expect("metadata")).collect();
    let attachments = summary
        .attachment_indexes
        .iter()
        .map(|i| {
            let a = mcap::read::attachment(bytes, i).expect("attachment");
            mcap::Attachment { log_time: a.log_time, create_time: a.create_time, name: a.name, media_type: a.media_type, data: Cow::Owned(a.data.into_owned()) }
        })
        .collect();
    Content { messages, metadata, attachments }
}

/// `content` written as a new MCAP by plunge's rules of the header (so every check applies),
/// zstd chunks of 64 KiB, with or without message indexes.
fn write(content: &Content, message_indexes: bool) -> Vec<u8> {
    let options = mcap::WriteOptions::new()
        .library("plunge contradiction corpus")
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(64 * 1024))
        .emit_message_indexes(message_indexes);
    let mut writer = options.create(Cursor::new(Vec::new())).expect("writer");
    for a in &content.attachments {
        writer.attach(a).expect("attach");
    }
    for m in &content.metadata {
        writer.write_metadata(m).expect("metadata");
    }
    for m in &content.messages {
        writer.write(m).expect("write");
    }
    writer.finish().expect("finish");
    writer.into_inner().into_inner()
}

fn edited(edit: impl FnOnce(&mut Content)) -> Vec<u8> {
    let mut c = content(&golden());
    edit(&mut c);
    write(&c, true)
}

fn positions(c: &Content, topic: &str) -> Vec<usize> {
    c.messages.iter().enumerate().filter(|(_, m)| m.channel.topic == topic).map(|(i, _)| i).collect()
}

fn set_metadata(c: &mut Content, record: &str, key: &str, value: &str) {
    let m = c.metadata.iter_mut().find(|m| m.name == record).expect("record");
    m.metadata.insert(key.into(), value.into());
}

/// The cases: name, bytes, a phrase the refusal must contain.
fn corpus() -> Vec<(String, Vec<u8>, &'static str)> {
    let mut cases = Vec::new();
    let n = content(&golden()).messages.len();
    for (name, from) in [("start", 0), ("middle", n / 2), ("end", n - 40)] {
        cases.push((
            format!("duplicated-run-{name}"),
            edited(|c| {
                let copy: Vec<_> = c.messages[from..from + 30].to_vec();
                c.messages.splice(from + 30..from + 30, copy);
            }),
            "duplicated or overlapping",
        ));
    }
    for (topic, k) in [("/projectile/state", 3), ("/energy", 5), ("/particles/state", 1)] {
        cases.push((
            format!("log-time-moved-{}", topic.replace('/', "_")),
            edited(|c| {
                let at = positions(c, topic)[k];
                c.messages[at].log_time += 1000;
            }),
            "not its log time",
        ));
    }
    for record in ["outcome", "scene"] {
        cases.push((
            format!("second-{record}-record"),
            edited(|c| {
                let mut second = c.metadata.iter().find(|m| m.name == record).expect("record").clone();
                second.metadata.insert("seed".into(), "99".into());
                c.metadata.push(second);
            }),
            "is the second of that name",
        ));
    }
    cases.push(("stop-reason-outside-its-set".into(), edited(|c| set_metadata(c, "outcome", "stop_reason", "vanished")), "no stop reason"));
    cases.push((
        "energy-payloads-of-the-scene".into(),
        edited(|c| {
            let scene: Vec<Cow<'static, [u8]>> = positions(c, "/particles/scene").iter().map(|&i| c.messages[i].data.clone()).collect();
            for (k, i) in positions(c, "/energy").into_iter().enumerate() {
                c.messages[i].data = scene[k % scene.len()].clone();
            }
        }),
        // The verifier may take another table's bytes for an Energy; its time then gives it away.
        "on /energy",
    ));
    cases.push((
        "energy-channel-with-the-scenes-schema".into(),
        edited(|c| {
            let scene_channel = c.messages[positions(c, "/particles/scene")[0]].channel.clone();
            let energy = positions(c, "/energy");
            let channel = Arc::new(mcap::Channel { topic: "/energy".into(), id: c.messages[energy[0]].channel.id, ..(*scene_channel).clone() });
            for i in energy {
                c.messages[i].channel = channel.clone();
            }
        }),
        "not its topic's plunge.Energy",
    ));
    cases.push(("scene-speed-against-the-first-sample".into(), edited(|c| set_metadata(c, "scene", "projectile.impact_speed_m_per_s", "36")), "first /projectile/state sample"));
    cases.push(("bed-count-against-the-frames".into(), edited(|c| set_metadata(c, "scene", "bed.count", "59")), "first /particles/state frame"));
    cases
}

struct Outcome {
    code: Option<i32>,
    stdout: Vec<u8>,
    stderr: String,
}

fn run(bin: &str, args: &[&std::ffi::OsStr]) -> Outcome {
    let out = Command::new(bin).args(args).output().expect("spawn");
    Outcome { code: out.status.code(), stdout: out.stdout, stderr: String::from_utf8_lossy(&out.stderr).into_owned() }
}

/// Every tool on `path`: (tool, outcome).
fn every_tool(path: &Path, at_s: &str) -> Vec<(&'static str, Outcome)> {
    let out = path.with_extension("sliced.mcap");
    let p = path.as_os_str();
    let o = out.as_os_str();
    let at = std::ffi::OsStr::new(at_s);
    let result = vec![
        ("plunge-stats", run(STATS, &[p, "--json".as_ref()])),
        ("plunge-replay", run(REPLAY, &[p])),
        ("plunge-replay --at-s", run(REPLAY, &[p, "--at-s".as_ref(), at])),
        ("plunge-slice", run(SLICE, &[p, "-o".as_ref(), o])),
    ];
    let _ = std::fs::remove_file(&out);
    result
}

fn folder() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("contradictions");
    std::fs::create_dir_all(&dir).expect("folder");
    dir
}

/// plunge-stats' JSON without the file names (which differ by case).
fn stats_without_files(stdout: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(stdout).expect("JSON");
    for run in v["runs"].as_array_mut().expect("runs") {
        run.as_object_mut().expect("object").remove("file");
    }
    v
}

/// The time of the golden run's second frame, as plunge-replay prints it.
fn second_frame_time(path: &Path) -> String {
    let out = run(REPLAY, &[path.as_os_str(), "-y".as_ref(), "/particles/state".as_ref(), "--format".as_ref(), "csv".as_ref()]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = header.iter().position(|h| *h == "time_s").expect("time_s column");
    let row = lines.nth(1).expect("a second frame");
    row.split(',').nth(column).expect("time").to_string()
}

/// The golden run copied into the corpus folder as `name`, and the time `--at-s` asks for.
fn golden_copy(dir: &Path, name: &str) -> (PathBuf, String) {
    let path = dir.join(name);
    std::fs::write(&path, golden()).expect("write");
    let at_s = second_frame_time(&path);
    (path, at_s)
}

#[test]
fn a_faithful_rewrite_reads_as_the_original_even_without_message_indexes() {
    let dir = folder();
    let (original, at_s) = golden_copy(&dir, "original.mcap");
    let reference = every_tool(&original, &at_s);
    for (name, indexes) in [("rewritten", true), ("no-message-indexes", false)] {
        let path = dir.join(format!("{name}.mcap"));
        std::fs::write(&path, write(&content(&golden()), indexes)).expect("write");
        for ((tool, got), (_, want)) in every_tool(&path, &at_s).iter().zip(&reference) {
            assert_eq!(got.code, Some(0), "{name} / {tool}: {}", got.stderr);
            if *tool == "plunge-stats" {
                assert_eq!(stats_without_files(&got.stdout), stats_without_files(&want.stdout), "{name}: the same statistics");
            } else if *tool != "plunge-slice" {
                assert_eq!(got.stdout, want.stdout, "{name} / {tool}: the same output");
            }
        }
    }
}

#[test]
fn files_that_contradict_themselves_are_refused_by_every_tool_naming_the_record() {
    let dir = folder();
    let (_, at_s) = golden_copy(&dir, "original-for-at.mcap");
    let mut failures = Vec::new();
    let cases = corpus();
    for (name, bytes, phrase) in &cases {
        let path = dir.join(format!("{name}.mcap"));
        std::fs::write(&path, bytes).expect("write");
        assert!(mcap::MessageStream::new(bytes).expect("stream").all(|m| m.is_ok()), "{name}: a valid MCAP to the mcap crate");
        for (tool, outcome) in every_tool(&path, &at_s) {
            let named = outcome.stderr.contains(path.to_str().expect("UTF-8")) && outcome.stderr.contains(phrase);
            if outcome.code != Some(1) || !named {
                failures.push(format!("{name} / {tool}: exit {:?}, stderr: {}", outcome.code, outcome.stderr.trim()));
            }
        }
    }
    assert!(failures.is_empty(), "{} of {} cases × 4 tools not refused by name:\n{}", failures.len(), cases.len(), failures.join("\n"));
    // The same corpus for the Python reader (tests/run.sh, tests/python/contradictions.py):
    // each case, and the faithful rewrites the Python reader must read as the golden run.
    if let Some(out) = std::env::var_os("PLUNGE_CONTRADICTIONS_OUT") {
        let out = PathBuf::from(out);
        std::fs::create_dir_all(&out).expect("corpus folder");
        for (name, bytes, phrase) in &cases {
            std::fs::write(out.join(format!("{name}.mcap")), bytes).expect("write");
            std::fs::write(out.join(format!("{name}.phrase")), phrase).expect("write");
        }
        std::fs::write(out.join("faithful-rewrite.mcap"), write(&content(&golden()), true)).expect("write");
        std::fs::write(out.join("faithful-no-message-indexes.mcap"), write(&content(&golden()), false)).expect("write");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
