//! A seeded corruption corpus built from the golden recording `fixtures/golden/run.mcap`, run
//! through every read path of the tool binaries: `plunge-stats FILE --json`, `plunge-replay
//! FILE`, `plunge-replay FILE --at T` (T: the time of the 2nd `/particles/state` frame),
//! `plunge-slice FILE -o OUT` and `plunge-slice FILE -o OUT --recover`.
//!
//! The corpus: truncations (at every record boundary, at seeded offsets inside records, a
//! 0-byte and a 5-byte file), single-byte flips (xor 0xFF and xor 0x01) at seeded positions
//! inside every record kind the file holds and in both magics, foreign files (text, a valid
//! MCAP without plunge content, a valid empty MCAP), and huge declared lengths.
//!
//! For every case and tool:
//! - the exit code is 0 or 1: never a panic (101), an abort (134), a signal or a hang;
//! - exit 1 names the file on stderr (its path as given);
//! - never changed data with exit 0: on a damaged file, exit 0 means the same stdout as on the
//!   intact file (plunge-stats: the same JSON apart from `runs[].file`; plunge-slice: also the
//!   same output file, byte for byte), except `plunge-slice --recover`, whose output must then
//!   be a valid MCAP (footer, summary, every message readable) that `plunge-replay` reads with
//!   exit 0.
//!
//! The flips and huge lengths are also run "forged", with the data-section and summary CRCs
//! recomputed so that the damage reaches the record parsers; those are only held to the
//! exit-code rules (a changed metadata value with matching CRCs is undetectable).
//!
//! A failure prints a table of every case's exit codes and the list of broken assertions
//! (`PLUNGE_CORRUPTION_TABLE=1` prints the table on success too, with `--nocapture`).

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fmt::Write as _;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use rand::Rng;
use serde_json::Value;

const STATS: &str = env!("CARGO_BIN_EXE_plunge-stats");
const REPLAY: &str = env!("CARGO_BIN_EXE_plunge-replay");
const SLICE: &str = env!("CARGO_BIN_EXE_plunge-slice");

/// A tool taking longer than this on a 139 KB file is hung.
const TIMEOUT: Duration = Duration::from_secs(20);
const SEED: u64 = 0x00C0_FFEE_2024_0001;
const MAGIC_LEN: usize = 8;
/// Opcode (1 byte) and length (u64 LE) in front of every record body.
const PREFIX_LEN: usize = 9;

// ---------------------------------------------------------------------------------------
// Deterministic noise: ChaCha8 (portable, the same stream everywhere), as the pour uses.

/// A seeded generator of damage positions.
fn noise(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand::SeedableRng::seed_from_u64(seed)
}

// ---------------------------------------------------------------------------------------
// The record layout of an MCAP file.

#[derive(Clone, Copy, Debug)]
struct Record {
    /// Offset of the opcode byte.
    offset: usize,
    opcode: u8,
    /// Body length.
    len: usize,
}

impl Record {
    fn body(&self) -> usize {
        self.offset + PREFIX_LEN
    }

    fn end(&self) -> usize {
        self.body() + self.len
    }
}

/// The top-level records between the two magics of an intact file.
fn records(bytes: &[u8]) -> Vec<Record> {
    assert_eq!(&bytes[..MAGIC_LEN], mcap::MAGIC, "leading magic");
    assert_eq!(&bytes[bytes.len() - MAGIC_LEN..], mcap::MAGIC, "trailing magic");
    let mut out = Vec::new();
    let mut at = MAGIC_LEN;
    while at < bytes.len() - MAGIC_LEN {
        let opcode = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + PREFIX_LEN].try_into().expect("8 bytes")) as usize;
        out.push(Record { offset: at, opcode, len });
        at += PREFIX_LEN + len;
    }
    assert_eq!(at, bytes.len() - MAGIC_LEN, "records end at the trailing magic");
    out
}

/// Record kinds by opcode, in the order of the MCAP specification.
const KINDS: [(u8, &str); 14] = [
    (0x01, "header"),
    (0x02, "footer"),
    (0x03, "schema"),
    (0x04, "channel"),
    (0x06, "chunk"),
    (0x07, "message-index"),
    (0x08, "chunk-index"),
    (0x09, "attachment"),
    (0x0A, "attachment-index"),
    (0x0B, "statistics"),
    (0x0C, "metadata"),
    (0x0D, "metadata-index"),
    (0x0E, "summary-offset"),
    (0x0F, "data-end"),
];

fn kind(opcode: u8) -> &'static str {
    KINDS.iter().find(|(op, _)| *op == opcode).map_or("unknown", |(_, name)| name)
}

// ---------------------------------------------------------------------------------------
// Running the tools.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tool {
    Stats,
    Replay,
    At,
    Slice,
    Recover,
}

const TOOLS: [Tool; 5] = [Tool::Stats, Tool::Replay, Tool::At, Tool::Slice, Tool::Recover];

impl Tool {
    fn name(self) -> &'static str {
        match self {
            Tool::Stats => "stats --json",
            Tool::Replay => "replay",
            Tool::At => "replay --at",
            Tool::Slice => "slice",
            Tool::Recover => "slice --recover",
        }
    }
}

#[derive(Debug)]
struct Outcome {
    /// The exit code; `None` when killed by a signal or hung.
    code: Option<i32>,
    signal: Option<i32>,
    timed_out: bool,
    stdout: Vec<u8>,
    stderr: String,
}

impl Outcome {
    /// Short form for the table: `0`, `1`, `101`, `sig6`, `hung`.
    fn short(&self) -> String {
        match (self.code, self.signal, self.timed_out) {
            (_, _, true) => "hung".into(),
            (Some(c), _, _) => c.to_string(),
            (None, Some(s), _) => format!("sig{s}"),
            (None, None, _) => "?".into(),
        }
    }

    /// The last non-empty stderr lines (a panic message is at the end), for reports.
    fn stderr_tail(&self) -> String {
        let lines: Vec<&str> = self.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        let tail = &lines[lines.len().saturating_sub(2)..];
        let text = tail.join(" | ");
        if text.len() > 300 {
            format!("{}…", &text[..text.char_indices().nth(300).map_or(text.len(), |(i, _)| i)])
        } else {
            text
        }
    }
}

#[cfg(unix)]
fn signal_of(status: &std::process::ExitStatus) -> Option<i32> {
    use std::os::unix::process::ExitStatusExt;
    status.signal()
}

#[cfg(not(unix))]
fn signal_of(_: &std::process::ExitStatus) -> Option<i32> {
    None
}

/// Runs `bin args` with stdout and stderr read through pipes; kills it after [`TIMEOUT`].
fn run(bin: &str, args: &[OsString]) -> Outcome {
    let mut child = Command::new(bin)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawning {bin}: {e}"));
    let mut stdout = child.stdout.take().expect("stdout pipe");
    let mut stderr = child.stderr.take().expect("stderr pipe");
    let out_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = stdout.read_to_end(&mut v);
        v
    });
    let err_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = stderr.read_to_end(&mut v);
        v
    });
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().expect("wait after kill");
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let stdout = out_reader.join().expect("stdout reader");
    let stderr = String::from_utf8_lossy(&err_reader.join().expect("stderr reader")).into_owned();
    Outcome {
        code: if timed_out { None } else { status.code() },
        signal: signal_of(&status),
        timed_out,
        stdout,
        stderr,
    }
}

/// Output file of `plunge-slice` for `input` (next to it).
fn slice_output(input: &Path, tool: Tool) -> PathBuf {
    let suffix = if tool == Tool::Recover { "recovered" } else { "sliced" };
    let mut name = input.file_name().expect("file name").to_os_string();
    name.push(format!(".{suffix}.out.mcap"));
    input.with_file_name(name)
}

/// Runs `tool` on `input`; returns the outcome and, for the slices, the output file's bytes
/// if it exists.
fn invoke(tool: Tool, input: &Path, at_s: &str) -> (Outcome, Option<Vec<u8>>) {
    let input_arg = input.as_os_str().to_os_string();
    match tool {
        Tool::Stats => (run(STATS, &[input_arg, "--json".into()]), None),
        Tool::Replay => (run(REPLAY, &[input_arg]), None),
        Tool::At => (run(REPLAY, &[input_arg, "--at".into(), at_s.into()]), None),
        Tool::Slice | Tool::Recover => {
            let out = slice_output(input, tool);
            let _ = std::fs::remove_file(&out);
            let mut args = vec![input_arg, "-o".into(), out.as_os_str().to_os_string()];
            if tool == Tool::Recover {
                args.push("--recover".into());
            }
            let outcome = run(SLICE, &args);
            let bytes = std::fs::read(&out).ok();
            let _ = std::fs::remove_file(&out);
            (outcome, bytes)
        }
    }
}

/// `plunge-stats --json` output without the `file` of each run (the path differs by case).
fn stats_without_file(stdout: &[u8]) -> Result<Value, String> {
    let mut value: Value = serde_json::from_slice(stdout).map_err(|e| format!("stdout is not JSON: {e}"))?;
    let runs = value.get_mut("runs").and_then(Value::as_array_mut).ok_or("no `runs` array")?;
    for run in runs {
        if let Some(object) = run.as_object_mut() {
            object.remove("file");
        }
    }
    Ok(value)
}

/// Why `bytes` is not a valid, finished MCAP, if it is not.
fn mcap_invalid(bytes: &[u8]) -> Option<String> {
    if let Err(e) = mcap::read::footer(bytes) {
        return Some(format!("no footer: {e}"));
    }
    match mcap::Summary::read(bytes) {
        Err(e) => return Some(format!("summary: {e}")),
        Ok(None) => return Some("no summary".into()),
        Ok(Some(_)) => {}
    }
    match mcap::MessageStream::new(bytes) {
        Err(e) => Some(format!("message stream: {e}")),
        Ok(stream) => stream.into_iter().find_map(|m| m.err()).map(|e| format!("message: {e}")),
    }
}

// ---------------------------------------------------------------------------------------
// The intact file: what each tool prints on it.

struct Baseline {
    bytes: Vec<u8>,
    records: Vec<Record>,
    /// The `time_s` text of the 2nd `/particles/state` frame, as printed.
    at_s: String,
    stats: Value,
    replay: Vec<u8>,
    at: Vec<u8>,
    slice_stdout: Vec<u8>,
    slice: Vec<u8>,
}

/// The corpus folder, emptied when the baseline is made (so it holds the last run's failing
/// cases only); each group removes its own folder when it passes.
fn temp_root() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("corruption");
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn golden_run() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/golden/run.mcap")
}

/// The raw text of `"key":` (a scalar) in a JSON line.
fn raw<'a>(line: &'a str, key: &str) -> &'a str {
    let pattern = format!("\"{key}\":");
    let start = line.find(&pattern).unwrap_or_else(|| panic!("no {key} in {line}")) + pattern.len();
    let rest = &line[start..];
    &rest[..rest.find([',', '}']).expect("end of value")]
}

fn baseline() -> &'static Baseline {
    static BASELINE: OnceLock<Baseline> = OnceLock::new();
    BASELINE.get_or_init(|| {
        let bytes = std::fs::read(golden_run()).expect("fixtures/golden/run.mcap");
        let records = records(&bytes);
        let _ = std::fs::remove_dir_all(temp_root());
        let dir = temp_root().join("intact");
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("run.mcap");
        std::fs::write(&path, &bytes).expect("write intact copy");

        let frames = run(REPLAY, &[path.clone().into(), "-y".into(), "^/particles/state$".into()]);
        assert_eq!(frames.code, Some(0), "plunge-replay -y /particles/state on the intact file: {}", frames.stderr);
        let frames = String::from_utf8(frames.stdout).expect("UTF-8");
        let second = frames.lines().nth(1).expect("two /particles/state frames");
        let at_s = raw(second, "time_s").to_string();
        at_s.parse::<f64>().unwrap_or_else(|e| panic!("time_s {at_s}: {e}"));

        let mut outputs = BTreeMap::new();
        let mut slice = None;
        for tool in TOOLS {
            let (outcome, file) = invoke(tool, &path, &at_s);
            assert_eq!(outcome.code, Some(0), "{} on the intact file: {}", tool.name(), outcome.stderr);
            if tool == Tool::Slice {
                slice = file;
            }
            outputs.insert(tool.name(), outcome.stdout);
        }
        let slice = slice.expect("plunge-slice wrote its output");
        assert!(mcap_invalid(&slice).is_none(), "the slice of the intact file is valid");
        let stats = stats_without_file(&outputs[Tool::Stats.name()]).expect("intact stats");
        assert_eq!(stats["runs"].as_array().map(Vec::len), Some(1));
        Baseline {
            bytes,
            records,
            at_s,
            stats,
            replay: outputs.remove(Tool::Replay.name()).expect("replay"),
            at: outputs.remove(Tool::At.name()).expect("at"),
            slice_stdout: outputs.remove(Tool::Slice.name()).expect("slice"),
            slice,
        }
    })
}

// ---------------------------------------------------------------------------------------
// Checking cases.

struct Case {
    name: String,
    bytes: Vec<u8>,
    /// A damaged plunge recording (or garbage): exit 0 must mean unchanged output. False for
    /// the valid foreign MCAPs, which are only held to the exit-code rules.
    damaged: bool,
}

impl Case {
    fn damaged(name: impl Into<String>, bytes: Vec<u8>) -> Self {
        Self { name: name.into(), bytes, damaged: true }
    }

    /// The same damage with the data-section and summary CRCs recomputed over it (as a buggy
    /// writer would leave it): it reaches the record parsers instead of stopping at a CRC, and
    /// may be undetectable (a changed metadata value), so only the exit-code rules apply.
    fn forged(self) -> Self {
        let bytes = with_crcs_recomputed(self.bytes, &baseline().records);
        Self { name: format!("forged-{}", self.name), bytes, damaged: false }
    }
}

/// `bytes` (the intact file with some bytes changed in place, not moved) with the data end's
/// data-section CRC and the footer's summary CRC recomputed at their places in `layout` (the
/// intact file's records).
fn with_crcs_recomputed(mut bytes: Vec<u8>, layout: &[Record]) -> Vec<u8> {
    let find = |opcode: u8| layout.iter().find(|r| r.opcode == opcode).copied();
    if let Some(data_end) = find(0x0F) {
        if data_end.body() + 4 <= bytes.len() {
            let crc = crc32fast::hash(&bytes[..data_end.offset]);
            bytes[data_end.body()..data_end.body() + 4].copy_from_slice(&crc.to_le_bytes());
        }
    }
    if let Some(footer) = find(0x02) {
        // Footer body: summary_start u64, summary_offset_start u64, summary_crc u32.
        let crc_at = footer.body() + 16;
        if crc_at + 4 <= bytes.len() {
            let summary_start =
                u64::from_le_bytes(bytes[footer.body()..footer.body() + 8].try_into().expect("8 bytes"));
            if summary_start > 0 && summary_start <= footer.offset as u64 {
                let crc = crc32fast::hash(&bytes[summary_start as usize..crc_at]);
                bytes[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
            }
        }
    }
    bytes
}

/// What broke, if anything, when `tool` ran on `case` at `path`.
fn check(tool: Tool, case: &Case, path: &Path, outcome: &Outcome, file: Option<&[u8]>) -> Vec<String> {
    let base = baseline();
    let mut broken = Vec::new();
    match outcome.code {
        Some(0) | Some(1) => {}
        _ => {
            broken.push(format!("exit {} (want 0 or 1): {}", outcome.short(), outcome.stderr_tail()));
            return broken;
        }
    }
    let given = path.to_str().expect("UTF-8 temp path");
    if outcome.code == Some(1) {
        if !outcome.stderr.contains(given) {
            broken.push(format!("exit 1 without naming {given} on stderr: {}", outcome.stderr_tail()));
        }
        return broken;
    }
    // Exit 0.
    if tool == Tool::Recover || (tool == Tool::Slice && !case.damaged) {
        let Some(out) = file else {
            broken.push("exit 0 but no output file".into());
            return broken;
        };
        if let Some(why) = mcap_invalid(out) {
            broken.push(format!("exit 0 with an invalid output MCAP: {why}"));
            return broken;
        }
        let out_path = slice_output(path, tool).with_extension("check.mcap");
        std::fs::write(&out_path, out).expect("write output copy");
        let replayed = run(REPLAY, &[out_path.clone().into()]);
        let _ = std::fs::remove_file(&out_path);
        if replayed.code != Some(0) {
            broken.push(format!(
                "exit 0 but plunge-replay of its output exits {}: {}",
                replayed.short(),
                replayed.stderr_tail()
            ));
        }
        return broken;
    }
    if !case.damaged {
        return broken;
    }
    let changed = match tool {
        Tool::Stats => match stats_without_file(&outcome.stdout) {
            Ok(v) if v == base.stats => None,
            Ok(_) => Some("statistics differ from the intact file's".to_string()),
            Err(e) => Some(e),
        },
        Tool::Replay => (outcome.stdout != base.replay)
            .then(|| format!("{} stdout lines vs {} intact", count_lines(&outcome.stdout), count_lines(&base.replay))),
        Tool::At => (outcome.stdout != base.at)
            .then(|| format!("{} CSV lines vs {} intact", count_lines(&outcome.stdout), count_lines(&base.at))),
        Tool::Slice => {
            if outcome.stdout != base.slice_stdout {
                Some("stdout differs".into())
            } else if file != Some(&base.slice[..]) {
                Some(format!(
                    "output file differs ({} bytes vs {} intact)",
                    file.map_or(0, <[u8]>::len),
                    base.slice.len()
                ))
            } else {
                None
            }
        }
        Tool::Recover => unreachable!("handled above"),
    };
    if let Some(what) = changed {
        broken.push(format!("exit 0 with changed data: {what}; stderr: {}", outcome.stderr_tail()));
    }
    broken
}

fn count_lines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// Runs every tool on every case; panics with a table of exit codes and the broken
/// assertions if any.
fn check_cases(group: &str, cases: &[Case]) {
    let base = baseline();
    let dir = temp_root().join(group);
    std::fs::create_dir_all(&dir).expect("dir");
    let mut table = String::new();
    let width = cases.iter().map(|c| c.name.len()).max().unwrap_or(4).max(4);
    let _ = write!(table, "{:width$}", "case");
    for tool in TOOLS {
        let _ = write!(table, " | {:>15}", tool.name());
    }
    table.push('\n');
    let mut failures = Vec::new();
    let mut failing_cases = 0;
    for (i, case) in cases.iter().enumerate() {
        let path = dir.join(format!("{i:03}-{}.mcap", case.name));
        std::fs::write(&path, &case.bytes).expect("write case");
        let _ = write!(table, "{:width$}", case.name);
        let mut case_failed = false;
        for tool in TOOLS {
            let (outcome, file) = invoke(tool, &path, &base.at_s);
            let broken = check(tool, case, &path, &outcome, file.as_deref());
            let mark = if broken.is_empty() { " " } else { "!" };
            let _ = write!(table, " | {:>14}{mark}", outcome.short());
            case_failed |= !broken.is_empty();
            failures.extend(broken.into_iter().map(|b| format!("{} / {}: {b}", case.name, tool.name())));
        }
        table.push('\n');
        failing_cases += usize::from(case_failed);
        if !case_failed {
            let _ = std::fs::remove_file(&path);
        }
    }
    if std::env::var_os("PLUNGE_CORRUPTION_TABLE").is_some() {
        eprintln!("{group}: exit codes\n{table}");
    }
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    panic!(
        "{group}: {failing_cases} of {} cases broke {} assertions (files kept in {})\n\
         exit codes (! = an assertion failed):\n{table}\nfailures:\n{}",
        cases.len(),
        failures.len(),
        dir.display(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------
// The corpus.

fn truncations() -> Vec<Case> {
    let base = baseline();
    let bytes = &base.bytes;
    let mut cases = vec![Case::damaged("empty", Vec::new()), Case::damaged("5-bytes", bytes[..5].to_vec())];
    // Every record boundary: after the magic (before the first record), before each later
    // record, after the last one (no trailing magic); and one byte short.
    for r in &base.records {
        cases.push(Case::damaged(format!("cut-before-{}-at-{}", kind(r.opcode), r.offset), bytes[..r.offset].to_vec()));
    }
    let data_end = bytes.len() - MAGIC_LEN;
    cases.push(Case::damaged(format!("cut-at-{data_end}-no-trailing-magic"), bytes[..data_end].to_vec()));
    cases.push(Case::damaged("cut-last-byte", bytes[..bytes.len() - 1].to_vec()));
    // Seeded offsets strictly inside records (in the prefix or the body).
    let mut rng = noise(SEED ^ 0x7472_756E);
    for _ in 0..10 {
        let r = base.records[rng.random_range(0..base.records.len())];
        let at = rng.random_range(r.offset + 1..r.end());
        cases.push(Case::damaged(
            format!("cut-inside-{}-{}+{}", kind(r.opcode), r.offset, at - r.offset),
            bytes[..at].to_vec(),
        ));
    }
    cases
}

fn flipped(bytes: &[u8], at: usize, mask: u8) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out[at] ^= mask;
    out
}

fn flips() -> Vec<Case> {
    let base = baseline();
    let bytes = &base.bytes;
    let mut rng = noise(SEED ^ 0x666C_6970);
    let mut positions: Vec<(String, usize)> = Vec::new();
    positions.push(("leading-magic".into(), rng.random_range(0..MAGIC_LEN)));
    positions.push(("trailing-magic".into(), rng.random_range(bytes.len() - MAGIC_LEN..bytes.len())));
    for (opcode, name) in KINDS {
        let of_kind: Vec<&Record> = base.records.iter().filter(|r| r.opcode == opcode).collect();
        assert!(!of_kind.is_empty(), "run.mcap has no {name} record");
        for _ in 0..3 {
            let r = of_kind[rng.random_range(0..of_kind.len())];
            let at = rng.random_range(r.offset..r.end());
            positions.push((format!("{name}-{}+{}", r.offset, at - r.offset), at));
        }
    }
    let mut cases = Vec::new();
    for (what, at) in positions {
        for mask in [0xFF_u8, 0x01] {
            cases.push(Case::damaged(format!("flip{mask:02x}-{what}"), flipped(bytes, at, mask)));
        }
    }
    cases
}

fn foreign() -> Vec<Case> {
    let text = b"time_s,x_m,y_m\n0.0,0.001,0.002\nThis is not an MCAP recording.\n".to_vec();

    let mut w = mcap::Writer::new(Cursor::new(Vec::new())).expect("writer");
    let channel = w.add_channel(0, "/foreign/bytes", "application/octet-stream", &BTreeMap::new()).expect("channel");
    let header =
        mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 1_000, publish_time: 1_000 };
    w.write_to_known_channel(&header, &[0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01, 0x02]).expect("message");
    w.finish().expect("finish");
    let foreign = w.into_inner().into_inner();

    let mut w = mcap::Writer::new(Cursor::new(Vec::new())).expect("writer");
    w.finish().expect("finish");
    let empty = w.into_inner().into_inner();

    vec![
        Case::damaged("text-file", text),
        Case { name: "foreign-mcap".into(), bytes: foreign, damaged: false },
        Case { name: "empty-mcap".into(), bytes: empty, damaged: false },
    ]
}

fn huge_lengths() -> Vec<Case> {
    let base = baseline();
    let bytes = &base.bytes;
    let first = |opcode: u8| *base.records.iter().find(|r| r.opcode == opcode).expect("record");
    let chunk = first(0x06);
    let metadata = first(0x0C);
    // The largest chunk (a particle frame's).
    let big_chunk = *base.records.iter().filter(|r| r.opcode == 0x06).max_by_key(|r| r.len).expect("chunk");
    let put = |at: usize, value: u64| {
        let mut out = bytes.clone();
        out[at..at + 8].copy_from_slice(&value.to_le_bytes());
        out
    };
    // Chunk body: message_start_time u64, message_end_time u64, uncompressed_size u64, …
    let uncompressed_size = |r: Record| r.body() + 16;
    vec![
        Case::damaged(format!("chunk-{}-length-2^63-1", chunk.offset), put(chunk.offset + 1, 0x7FFF_FFFF_FFFF_FFFF)),
        Case::damaged(
            format!("metadata-{}-length-2^63-1", metadata.offset),
            put(metadata.offset + 1, 0x7FFF_FFFF_FFFF_FFFF),
        ),
        Case::damaged(format!("chunk-{}-uncompressed-2^62", chunk.offset), put(uncompressed_size(chunk), 1 << 62)),
        Case::damaged(
            format!("chunk-{}-uncompressed-2^62", big_chunk.offset),
            put(uncompressed_size(big_chunk), 1 << 62),
        ),
    ]
}

/// Damage that keeps every CRC consistent (recomputed after the edit, as a buggy writer or a
/// careless edit would leave it), or that zeroes a CRC to hide it: chunk indexes that point at
/// another chunk or claim other times, statistics that count other chunks, zeroed chunk,
/// data-section and summary CRCs over changed bytes. None may yield changed data with exit 0.
fn crc_consistent_edits() -> Vec<Case> {
    let base = baseline();
    let bytes = &base.bytes;
    let of = |opcode: u8| -> Vec<Record> { base.records.iter().filter(|r| r.opcode == opcode).copied().collect() };
    let (chunks, indexes) = (of(0x06), of(0x08));
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
    let put = |b: &mut Vec<u8>, at: usize, value: u64| b[at..at + 8].copy_from_slice(&value.to_le_bytes());
    let forge = |b: Vec<u8>| with_crcs_recomputed(b, &base.records);
    let picks = |n: usize| [0, n / 2, n - 1];
    let mut cases = Vec::new();
    // Chunk index body: message_start_time u64, message_end_time u64, chunk_start_offset u64,
    // chunk_length u64, …
    for k in picks(indexes.len()) {
        let index = indexes[k];
        let pointed = u64_at(bytes, index.body() + 16) as usize;
        let other = chunks.iter().find(|c| c.offset != pointed).copied().expect("another chunk");
        let mut b = bytes.clone();
        put(&mut b, index.body() + 16, other.offset as u64);
        put(&mut b, index.body() + 24, (PREFIX_LEN + other.len) as u64);
        cases.push(Case::damaged(format!("chunk-index-{}-points-at-chunk-{}", index.offset, other.offset), forge(b)));
        let mut b = bytes.clone();
        let end = u64_at(bytes, index.body() + 8);
        put(&mut b, index.body() + 8, end + 1_000_000_000);
        cases.push(Case::damaged(format!("chunk-index-{}-end-time-later", index.offset), forge(b)));
        let mut b = bytes.clone();
        put(&mut b, index.body(), 0);
        cases.push(Case::damaged(format!("chunk-index-{}-start-time-0", index.offset), forge(b)));
    }
    // Chunk body: message_start_time u64, message_end_time u64, uncompressed_size u64,
    // uncompressed_crc u32, …: a zeroed CRC over a changed byte of the compressed records.
    for k in picks(chunks.len()) {
        let chunk = chunks[k];
        let mut b = bytes.clone();
        b[chunk.body() + 24..chunk.body() + 28].copy_from_slice(&[0; 4]);
        b[chunk.end() - 3] ^= 0x01;
        cases.push(Case::damaged(format!("chunk-{}-crc-zeroed-and-a-byte-flipped", chunk.offset), forge(b)));
    }
    // The data-section CRC zeroed over a changed metadata value; the summary CRC zeroed over a
    // changed statistics count.
    let data_end = of(0x0F)[0];
    let metadata = of(0x0C);
    let mut b = bytes.clone();
    b[metadata[metadata.len() - 1].end() - 2] ^= 0x01;
    let mut b = forge(b);
    b[data_end.body()..data_end.body() + 4].copy_from_slice(&[0; 4]);
    cases.push(Case::damaged("data-crc-zeroed-and-metadata-changed", b));
    let statistics = of(0x0B)[0];
    let footer = of(0x02)[0];
    let mut b = bytes.clone();
    // Statistics body: message_count u64, schema_count u16, channel_count u32,
    // attachment_count u32, metadata_count u32, chunk_count u32, …
    b[statistics.body() + 22] ^= 0x01;
    let mut forged = forge(b.clone());
    cases.push(Case::damaged("statistics-chunk-count-changed", forged.clone()));
    forged[footer.body() + 16..footer.body() + 20].copy_from_slice(&[0; 4]);
    cases.push(Case::damaged("summary-crc-zeroed-and-statistics-changed", forged));
    cases
}

// ---------------------------------------------------------------------------------------
// The tests.

#[test]
fn the_intact_file_reads_everywhere() {
    let base = baseline();
    assert!(!base.replay.is_empty() && !base.at.is_empty());
    assert!(base.records.len() > 20, "{} records", base.records.len());
}

#[test]
fn truncated_files_never_panic_nor_pass_as_whole() {
    check_cases("truncations", &truncations());
}

#[test]
fn flipped_bytes_never_panic_nor_pass_unnoticed() {
    check_cases("flips", &flips());
}

#[test]
fn foreign_files_are_refused_by_name() {
    check_cases("foreign", &foreign());
}

#[test]
fn huge_declared_lengths_neither_allocate_nor_panic() {
    check_cases("huge", &huge_lengths());
}

#[test]
fn crc_consistent_edits_and_zeroed_crcs_never_pass_as_the_intact_file() {
    check_cases("crc-consistent", &crc_consistent_edits());
}

#[test]
fn the_crc_recomputation_matches_the_writer() {
    let base = baseline();
    assert_eq!(with_crcs_recomputed(base.bytes.clone(), &base.records), base.bytes);
}

/// Flips and huge lengths with the CRCs made to match: the record parsers themselves must
/// refuse (or tolerate) them without a panic, an abort or a hang.
#[test]
fn forged_files_with_matching_crcs_never_panic() {
    let cases: Vec<Case> = flips().into_iter().chain(huge_lengths()).map(Case::forged).collect();
    check_cases("forged", &cases);
}

#[test]
fn stats_on_several_files_reports_the_bad_one_and_keeps_the_good_ones() {
    let base = baseline();
    let dir = temp_root().join("several");
    std::fs::create_dir_all(&dir).expect("dir");
    let good = dir.join("good.mcap");
    let good2 = dir.join("good2.mcap");
    std::fs::write(&good, &base.bytes).expect("write");
    std::fs::copy(&good, &good2).expect("copy");
    let bads =
        [("cut-half.mcap", base.bytes[..base.bytes.len() / 2].to_vec()), ("text.mcap", b"not an mcap file\n".to_vec())];
    let mut failures = Vec::new();
    for (name, bytes) in bads {
        let bad = dir.join(name);
        std::fs::write(&bad, bytes).expect("write");
        let outcome = run(STATS, &[good.clone().into(), bad.clone().into(), good2.clone().into(), "--json".into()]);
        let fail = |what: String| format!("plunge-stats GOOD {name} GOOD2 --json: {what} (exit {})", outcome.short());
        if outcome.code != Some(1) {
            failures.push(fail(format!("exit {} (want 1): {}", outcome.short(), outcome.stderr_tail())));
        }
        let bad_given = bad.to_str().expect("UTF-8 path");
        if !outcome.stderr.contains(bad_given) {
            failures.push(fail(format!("stderr does not name {bad_given}: {}", outcome.stderr_tail())));
        }
        match serde_json::from_slice::<Value>(&outcome.stdout) {
            Err(e) => {
                failures.push(fail(format!("stdout is not JSON ({e}): {:?}", String::from_utf8_lossy(&outcome.stdout))))
            }
            Ok(json) => {
                let runs = json["runs"].as_array().cloned().unwrap_or_default();
                let files: Vec<&str> = runs.iter().filter_map(|r| r["file"].as_str()).collect();
                // good2 is a copy of good: analysed, and counted once (left out as a duplicate).
                let want = [good.to_str().expect("UTF-8")];
                if files != want {
                    failures.push(fail(format!("runs of {files:?}, want {want:?}")));
                }
                let left_out = json["left_out"].as_array().cloned().unwrap_or_default();
                let duplicate = left_out.iter().any(|l| {
                    l["file"].as_str() == good2.to_str() && l["reason"].as_str().is_some_and(|r| r.contains("same impact"))
                });
                if left_out.len() != 1 || !duplicate {
                    failures.push(fail(format!("left out {left_out:?}, want GOOD2 as a duplicate of GOOD")));
                }
                let expected = &base.stats["runs"][0];
                for mut run in runs {
                    if let Some(o) = run.as_object_mut() {
                        o.remove("file");
                    }
                    if &run != expected {
                        failures.push(fail("a good file's statistics differ from its own".into()));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plots_onto_a_file_name_the_path() {
    let dir = temp_root().join("plot-onto-file");
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("figs");
    std::fs::write(&file, "a file, not a folder").expect("write");
    let outcome = run(STATS, &[golden_run().into(), "--plot".into(), file.clone().into()]);
    let stderr = &outcome.stderr;
    assert_eq!(outcome.code, Some(1), "{stderr}");
    assert!(stderr.contains(&file.display().to_string()) && stderr.contains("--plot"), "{stderr}");
}
