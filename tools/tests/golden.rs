//! Golden fixtures: the tool binaries on the committed recording `fixtures/golden/run.mcap`,
//! their outputs compared with the committed expected files as decoded values (JSON values,
//! CSV fields), not as bytes. `fixtures/golden/regenerate.sh` rewrites the recording and the
//! expected files; see `fixtures/golden/README.md`.
//!
//! Numbers are compared exactly (same f64 bits, or same f32 bits for the f32 columns of the
//! bed CSV): the simulator is bit-for-bit deterministic and the tools print the shortest text
//! that reads back to the same value, so any difference is a change of behaviour. JSON is read
//! by the small parser below rather than by `serde_json`, whose default float parsing is not
//! correctly rounded (its `float_roundtrip` feature is off here): it could map two different
//! printed values to the same f64 and hide a one-ulp change. Rust's `str::parse` is exact.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use plunge_format::number::number;

const STATS: &str = env!("CARGO_BIN_EXE_plunge-stats");
const REPLAY: &str = env!("CARGO_BIN_EXE_plunge-replay");
const SLICE: &str = env!("CARGO_BIN_EXE_plunge-slice");

/// Topics `regenerate.sh` keeps in its slice (the regex it passes to `plunge-slice -y`).
const SLICE_TOPICS: [&str; 2] = ["/projectile/state", "/energy"];

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/golden")
}

fn golden_run() -> PathBuf {
    golden_dir().join("run.mcap")
}

fn read_golden(name: &str) -> String {
    let path = golden_dir().join(name);
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run fixtures/golden/regenerate.sh)", path.display()))
}

/// Runs `bin` with `args`; it must succeed. Returns (stdout, stderr).
fn run_tool(bin: &str, args: &[&std::ffi::OsStr]) -> (String, String) {
    let output = Command::new(bin).args(args).output().unwrap_or_else(|e| panic!("running {bin}: {e}"));
    let stdout = String::from_utf8(output.stdout).expect("stdout is UTF-8");
    let stderr = String::from_utf8(output.stderr).expect("stderr is UTF-8");
    assert!(output.status.success(), "{bin} {args:?} failed ({}):\n{stderr}", output.status);
    (stdout, stderr)
}

// ---------------------------------------------------------------------------------------
// A minimal JSON reader with exact numbers.

#[derive(Clone, Debug, PartialEq)]
enum Json {
    Null,
    Bool(bool),
    /// An integer literal (no fraction, no exponent), kept exactly.
    Int(i128),
    /// Any other number, parsed with correct rounding.
    Float(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(BTreeMap<String, Json>),
}

struct Parser<'a> {
    text: &'a [u8],
    at: usize,
}

impl<'a> Parser<'a> {
    fn parse(text: &'a str) -> Result<Json, String> {
        let mut p = Parser { text: text.as_bytes(), at: 0 };
        let value = p.value()?;
        p.blank();
        if p.at != p.text.len() {
            return Err(p.error("trailing characters"));
        }
        Ok(value)
    }

    fn error(&self, what: &str) -> String {
        format!("{what} at byte {}", self.at)
    }

    fn blank(&mut self) {
        while self.text.get(self.at).is_some_and(|c| c.is_ascii_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.blank();
        self.text.get(self.at).copied()
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.peek() == Some(c) {
            self.at += 1;
            Ok(())
        } else {
            Err(self.error(&format!("expected {:?}", c as char)))
        }
    }

    fn literal(&mut self, word: &str, value: Json) -> Result<Json, String> {
        if self.text[self.at..].starts_with(word.as_bytes()) {
            self.at += word.len();
            Ok(value)
        } else {
            Err(self.error("unknown literal"))
        }
    }

    fn value(&mut self) -> Result<Json, String> {
        match self.peek().ok_or_else(|| self.error("unexpected end"))? {
            b'{' => {
                self.at += 1;
                let mut map = BTreeMap::new();
                if self.peek() == Some(b'}') {
                    self.at += 1;
                    return Ok(Json::Obj(map));
                }
                loop {
                    let key = self.string()?;
                    self.expect(b':')?;
                    let value = self.value()?;
                    if map.insert(key.clone(), value).is_some() {
                        return Err(self.error(&format!("duplicate key {key:?}")));
                    }
                    match self.peek() {
                        Some(b',') => self.at += 1,
                        Some(b'}') => {
                            self.at += 1;
                            return Ok(Json::Obj(map));
                        }
                        _ => return Err(self.error("expected ',' or '}'")),
                    }
                }
            }
            b'[' => {
                self.at += 1;
                let mut items = Vec::new();
                if self.peek() == Some(b']') {
                    self.at += 1;
                    return Ok(Json::Arr(items));
                }
                loop {
                    items.push(self.value()?);
                    match self.peek() {
                        Some(b',') => self.at += 1,
                        Some(b']') => {
                            self.at += 1;
                            return Ok(Json::Arr(items));
                        }
                        _ => return Err(self.error("expected ',' or ']'")),
                    }
                }
            }
            b'"' => Ok(Json::Str(self.string()?)),
            b't' => self.literal("true", Json::Bool(true)),
            b'f' => self.literal("false", Json::Bool(false)),
            b'n' => self.literal("null", Json::Null),
            _ => self.number(),
        }
    }

    fn string(&mut self) -> Result<String, String> {
        self.expect(b'"')?;
        let mut out = String::new();
        loop {
            let rest = std::str::from_utf8(&self.text[self.at..]).map_err(|_| self.error("invalid UTF-8"))?;
            let mut chars = rest.chars();
            let c = chars.next().ok_or_else(|| self.error("unterminated string"))?;
            self.at += c.len_utf8();
            match c {
                '"' => return Ok(out),
                '\\' => {
                    let e = chars.next().ok_or_else(|| self.error("unterminated escape"))?;
                    self.at += 1;
                    match e {
                        '"' | '\\' | '/' => out.push(e),
                        'b' => out.push('\u{8}'),
                        'f' => out.push('\u{c}'),
                        'n' => out.push('\n'),
                        'r' => out.push('\r'),
                        't' => out.push('\t'),
                        'u' => {
                            let mut unit = self.hex4()?;
                            if (0xD800..0xDC00).contains(&unit) {
                                if !self.text[self.at..].starts_with(b"\\u") {
                                    return Err(self.error("lone surrogate"));
                                }
                                self.at += 2;
                                let low = self.hex4()?;
                                unit = 0x10000 + ((unit - 0xD800) << 10) + (low.wrapping_sub(0xDC00) & 0x3FF);
                            }
                            out.push(char::from_u32(unit).ok_or_else(|| self.error("bad \\u escape"))?);
                        }
                        _ => return Err(self.error("unknown escape")),
                    }
                }
                c => out.push(c),
            }
        }
    }

    fn hex4(&mut self) -> Result<u32, String> {
        let digits = self.text.get(self.at..self.at + 4).ok_or_else(|| self.error("short \\u escape"))?;
        let digits = std::str::from_utf8(digits).map_err(|_| self.error("bad \\u escape"))?;
        let unit = u32::from_str_radix(digits, 16).map_err(|_| self.error("bad \\u escape"))?;
        self.at += 4;
        Ok(unit)
    }

    fn number(&mut self) -> Result<Json, String> {
        let start = self.at;
        while self.text.get(self.at).is_some_and(|c| matches!(c, b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9')) {
            self.at += 1;
        }
        let token = std::str::from_utf8(&self.text[start..self.at]).map_err(|_| self.error("bad number"))?;
        if token.is_empty() {
            return Err(self.error("unexpected character"));
        }
        if token.contains(['.', 'e', 'E']) {
            token.parse::<f64>().map(Json::Float).map_err(|e| self.error(&format!("number {token:?}: {e}")))
        } else {
            token.parse::<i128>().map(Json::Int).map_err(|e| self.error(&format!("number {token:?}: {e}")))
        }
    }
}

fn parse_json(text: &str, what: &str) -> Json {
    Parser::parse(text).unwrap_or_else(|e| panic!("{what}: not JSON: {e}"))
}

/// One JSON value per non-empty line.
fn parse_json_lines(text: &str, what: &str) -> Vec<Json> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| parse_json(line, &format!("{what} line {}", i + 1)))
        .collect()
}

/// Whether two numbers are the same value: same f64 bits (so −0 ≠ +0), an integer equal to
/// a float only when the float is that integer exactly.
fn same_number(a: &Json, b: &Json) -> Option<bool> {
    let int_float = |i: i128, f: f64| f.fract() == 0.0 && f.is_finite() && f as i128 == i && i as f64 == f;
    match (a, b) {
        (Json::Int(x), Json::Int(y)) => Some(x == y),
        (Json::Float(x), Json::Float(y)) => Some(x.to_bits() == y.to_bits()),
        (Json::Int(i), Json::Float(f)) | (Json::Float(f), Json::Int(i)) => Some(int_float(*i, *f)),
        _ => None,
    }
}

/// Every difference between `actual` and `expected`, as "path: …" lines.
fn json_diff(path: &str, actual: &Json, expected: &Json, out: &mut Vec<String>) {
    if let Some(same) = same_number(actual, expected) {
        if !same {
            out.push(format!("{path}: {actual:?}, expected {expected:?}"));
        }
        return;
    }
    match (actual, expected) {
        (Json::Obj(a), Json::Obj(e)) => {
            for (key, ev) in e {
                match a.get(key) {
                    Some(av) => json_diff(&format!("{path}.{key}"), av, ev, out),
                    None => out.push(format!("{path}.{key}: missing, expected {ev:?}")),
                }
            }
            for key in a.keys().filter(|k| !e.contains_key(*k)) {
                out.push(format!("{path}.{key}: unexpected key"));
            }
        }
        (Json::Arr(a), Json::Arr(e)) => {
            if a.len() != e.len() {
                out.push(format!("{path}: {} items, expected {}", a.len(), e.len()));
            }
            for (i, (av, ev)) in a.iter().zip(e).enumerate() {
                json_diff(&format!("{path}[{i}]"), av, ev, out);
            }
        }
        (a, e) if a == e => {}
        (a, e) => out.push(format!("{path}: {a:?}, expected {e:?}")),
    }
}

fn assert_json_eq(actual: &Json, expected: &Json, what: &str) {
    let mut diffs = Vec::new();
    json_diff("$", actual, expected, &mut diffs);
    assert!(
        diffs.is_empty(),
        "{what}: {} differences from the golden file (regenerate with fixtures/golden/regenerate.sh if intended):\n{}",
        diffs.len(),
        diffs.iter().take(30).cloned().collect::<Vec<_>>().join("\n")
    );
}

fn assert_json_lines_eq(actual: &[Json], expected: &[Json], what: &str) {
    assert_json_eq(&Json::Arr(actual.to_vec()), &Json::Arr(expected.to_vec()), what);
}

fn get<'j>(value: &'j Json, key: &str) -> &'j Json {
    match value {
        Json::Obj(map) => map.get(key).unwrap_or_else(|| panic!("no key {key:?} in {value:?}")),
        _ => panic!("not an object where {key:?} was expected: {value:?}"),
    }
}

fn topic(line: &Json) -> &str {
    match get(line, "topic") {
        Json::Str(s) => s,
        other => panic!("topic is not a string: {other:?}"),
    }
}

fn float(value: &Json) -> f64 {
    match value {
        Json::Float(f) => *f,
        Json::Int(i) => *i as f64,
        other => panic!("not a number: {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// The bed CSV.

/// A bed-state CSV: its header's column names and its rows (id, then the f32 columns).
#[derive(Debug, PartialEq)]
struct BedCsv {
    columns: Vec<String>,
    rows: Vec<(u64, Vec<u32>)>,
}

/// Reads a bed CSV; the value columns are f32 in the recording and printed as the shortest
/// text that reads back to the same f32, so they are compared as f32 bits.
fn parse_bed_csv(text: &str, what: &str) -> BedCsv {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let columns: Vec<String> =
        lines.next().unwrap_or_else(|| panic!("{what}: empty")).split(',').map(|c| c.trim().to_string()).collect();
    assert_eq!(columns.first().map(String::as_str), Some("id"), "{what}: first column");
    let rows = lines
        .enumerate()
        .map(|(i, line)| {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            assert_eq!(fields.len(), columns.len(), "{what} row {}: {line:?}", i + 1);
            let id = fields[0].parse::<u64>().unwrap_or_else(|e| panic!("{what} row {}: id: {e}", i + 1));
            let values = fields[1..]
                .iter()
                .map(|f| f.parse::<f32>().unwrap_or_else(|e| panic!("{what} row {}: {f:?}: {e}", i + 1)).to_bits())
                .collect();
            (id, values)
        })
        .collect();
    BedCsv { columns, rows }
}

fn assert_bed_eq(actual: &BedCsv, expected: &BedCsv, what: &str) {
    assert_eq!(actual.columns, expected.columns, "{what}: columns");
    assert_eq!(actual.rows.len(), expected.rows.len(), "{what}: rows");
    let mut diffs = Vec::new();
    for ((aid, av), (eid, ev)) in actual.rows.iter().zip(&expected.rows) {
        if aid != eid {
            diffs.push(format!("id {aid}, expected {eid}"));
            continue;
        }
        for (k, (a, e)) in av.iter().zip(ev).enumerate() {
            if a != e {
                diffs.push(format!(
                    "id {aid} {}: {:?}, expected {:?}",
                    actual.columns[k + 1],
                    f32::from_bits(*a),
                    f32::from_bits(*e)
                ));
            }
        }
    }
    assert!(diffs.is_empty(), "{what}: {} differences:\n{}", diffs.len(), diffs.iter().take(30).cloned().collect::<Vec<_>>().join("\n"));
}

// ---------------------------------------------------------------------------------------
// The tests.

/// Whether any object key in `value` names a wall-clock quantity.
fn wall_clock_keys(path: &str, value: &Json, out: &mut Vec<String>) {
    match value {
        Json::Obj(map) => {
            for (k, v) in map {
                if k.contains("wall_time") || k.contains("steps_per_s") {
                    out.push(format!("{path}.{k}"));
                }
                wall_clock_keys(&format!("{path}.{k}"), v, out);
            }
        }
        Json::Arr(items) => items.iter().enumerate().for_each(|(i, v)| wall_clock_keys(&format!("{path}[{i}]"), v, out)),
        _ => {}
    }
}

/// `runs[*].file` is a path (relative in the golden file, absolute here): checked to name the
/// recording, then dropped.
fn without_file_paths(mut stats: Json, what: &str) -> Json {
    if let Json::Obj(top) = &mut stats {
        if let Some(Json::Arr(runs)) = top.get_mut("runs") {
            for run in runs {
                if let Json::Obj(fields) = run {
                    match fields.remove("file") {
                        Some(Json::Str(path)) => {
                            assert!(path.ends_with("run.mcap"), "{what}: file {path:?} does not name run.mcap")
                        }
                        other => panic!("{what}: runs[].file is {other:?}"),
                    }
                }
            }
        }
    }
    stats
}

#[test]
fn stats_json_matches_golden() {
    let (stdout, _) = run_tool(STATS, &["--json".as_ref(), golden_run().as_os_str()]);
    let actual = parse_json(&stdout, "plunge-stats --json");
    let expected = parse_json(&read_golden("expected-stats.json"), "expected-stats.json");

    let mut wall = Vec::new();
    wall_clock_keys("$", &actual, &mut wall);
    assert!(wall.is_empty(), "plunge-stats --json reports wall-clock values: {wall:?}");

    let runs = |j: &Json| match get(j, "runs") {
        Json::Arr(runs) => runs.len(),
        other => panic!("runs is {other:?}"),
    };
    assert_eq!(runs(&actual), 1, "one run in the golden recording");
    assert_json_eq(
        &without_file_paths(actual, "plunge-stats"),
        &without_file_paths(expected, "expected-stats.json"),
        "plunge-stats --json",
    );
}

#[test]
fn replay_of_the_projectile_matches_golden() {
    let (stdout, _) = run_tool(REPLAY, &[golden_run().as_os_str(), "-y".as_ref(), "^/projectile/state$".as_ref()]);
    let actual = parse_json_lines(&stdout, "plunge-replay -y /projectile/state");
    let expected = parse_json_lines(&read_golden("expected-replay-projectile.jsonl"), "expected-replay-projectile.jsonl");
    assert!(!expected.is_empty(), "the golden projectile stream is empty");
    assert!(actual.iter().all(|l| topic(l) == "/projectile/state"), "other topics in the projectile stream");
    assert_json_lines_eq(&actual, &expected, "plunge-replay -y /projectile/state");
}

#[test]
fn bed_at_a_frame_time_matches_golden() {
    let at = read_golden("expected-bed-at.time_s");
    let at = at.trim();
    let at_s: f64 = at.parse().unwrap_or_else(|e| panic!("expected-bed-at.time_s: {at:?}: {e}"));
    let expected = parse_bed_csv(&read_golden("expected-bed-at.csv"), "expected-bed-at.csv");

    let (stdout, stderr) = run_tool(REPLAY, &[golden_run().as_os_str(), "--at-s".as_ref(), at.as_ref()]);
    assert_bed_eq(&parse_bed_csv(&stdout, "plunge-replay --at"), &expected, "plunge-replay --at");
    assert!(stderr.contains(&format!("frame at t = {} s", number(at_s))), "--at {at}: stderr names another frame:\n{stderr}");

    // The time is that of a recorded frame, and any time before the next frame gives it too.
    let (frames, _) = run_tool(REPLAY, &[golden_run().as_os_str(), "-y".as_ref(), "^/particles/state$".as_ref()]);
    let times: Vec<f64> =
        parse_json_lines(&frames, "/particles/state").iter().map(|l| float(get(get(l, "data"), "time_s"))).collect();
    let k = times
        .iter()
        .position(|t| t.to_bits() == at_s.to_bits())
        .unwrap_or_else(|| panic!("{at_s:e} s is no recorded frame time: {times:?}"));
    let next = *times.get(k + 1).expect("a frame after the golden one");
    let between = format!("{:e}", 0.5 * (at_s + next));
    let (stdout, stderr) = run_tool(REPLAY, &[golden_run().as_os_str(), "--at-s".as_ref(), between.as_ref()]);
    assert_bed_eq(&parse_bed_csv(&stdout, "plunge-replay --at (between frames)"), &expected, "--at between frames");
    assert!(stderr.contains(&format!("frame at t = {} s", number(at_s))), "--at {between}: stderr names another frame:\n{stderr}");
    assert_eq!(expected.rows.len(), 61, "60 bed discs and the projectile");
}

#[test]
fn slice_matches_golden() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden-slice-{}.mcap", std::process::id()));
    let _ = std::fs::remove_file(&out);
    run_tool(
        SLICE,
        &[golden_run().as_os_str(), "-o".as_ref(), out.as_os_str(), "-y".as_ref(), SLICE_TOPICS.join("|").as_ref()],
    );
    let (stdout, _) = run_tool(REPLAY, &[out.as_os_str()]);
    let _ = std::fs::remove_file(&out);
    let actual = parse_json_lines(&stdout, "plunge-replay of the slice");
    let expected = parse_json_lines(&read_golden("expected-slice.jsonl"), "expected-slice.jsonl");
    assert_json_lines_eq(&actual, &expected, "plunge-replay of the slice");

    // The slice holds exactly the original's messages on its topics, decoded alike.
    let (full, _) = run_tool(REPLAY, &[golden_run().as_os_str()]);
    let kept: Vec<Json> = parse_json_lines(&full, "plunge-replay of the golden run")
        .into_iter()
        .filter(|l| SLICE_TOPICS.contains(&topic(l)))
        .collect();
    assert!(!kept.is_empty(), "no /projectile/state or /energy in the golden run");
    assert_json_lines_eq(&expected, &kept, "expected-slice.jsonl against the golden run's own messages");
}

#[test]
fn the_json_reader_is_exact() {
    // Neighbouring f64s apart, and integers beyond 2^53 kept.
    let a = parse_json("[0.1, 0.10000000000000002, 9007199254740993, -0.0, 1e-320]", "sample");
    let Json::Arr(items) = a else { panic!("not an array") };
    assert_eq!(items[0], Json::Float(0.1));
    assert_eq!(items[1], Json::Float(f64::from_bits(0.1f64.to_bits() + 1)));
    assert_eq!(items[2], Json::Int(9_007_199_254_740_993));
    assert_eq!(same_number(&items[3], &Json::Float(0.0)), Some(false));
    assert_eq!(items[4], Json::Float(1e-320));
    assert_eq!(same_number(&Json::Int(35), &Json::Float(35.0)), Some(true));
    assert_eq!(
        parse_json(r#"{"a":"x\"\u00e9\ud83d\ude00","b":[true,false,null]}"#, "sample"),
        Json::Obj(BTreeMap::from([
            ("a".to_string(), Json::Str("x\"é😀".to_string())),
            ("b".to_string(), Json::Arr(vec![Json::Bool(true), Json::Bool(false), Json::Null])),
        ]))
    );
    assert!(Parser::parse("[1,]").is_err() && Parser::parse("{\"a\":1}x").is_err());
}

/// A reader that closes its end of the pipe early (`plunge-stats … | head -1`) ends
/// `plunge-stats` quietly, as it does `plunge-replay`: no panic, no error message.
#[test]
fn stats_stops_quietly_on_a_closed_pipe() {
    for format in ["--csv", "--json"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_plunge-stats"))
            .arg(golden_run())
            .arg(format)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn plunge-stats");
        drop(child.stdout.take()); // the reader is gone before anything is written
        let out = child.wait_with_output().expect("wait");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{format}: exit {:?}, stderr: {stderr}", out.status.code());
        assert!(!stderr.contains("panicked") && !stderr.contains("error"), "{format}: {stderr}");
    }
}

/// `-y`/`-n` mean the same in `plunge-replay` and `plunge-slice` (whole topics, as in `mcap
/// filter`); they exclude each other; a selection that matches nothing is an error in both.
#[test]
fn replay_and_slice_share_one_topic_grammar() {
    let dir = std::env::temp_dir().join(format!("plunge-grammar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let out = dir.join("out.mcap");
    let replay = |args: &[&str]| Command::new(REPLAY).arg(golden_run()).args(args).output().expect("run plunge-replay");
    let slice = |args: &[&str]| Command::new(SLICE).arg(golden_run()).arg("-o").arg(&out).args(args).output().expect("run plunge-slice");
    let replayed_topics = |args: &[&str]| -> Vec<String> {
        let o = replay(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut topics: Vec<String> = parse_json_lines(&String::from_utf8_lossy(&o.stdout), "replay")
            .iter()
            .map(|l| topic(l).to_string())
            .collect();
        topics.sort();
        topics.dedup();
        topics
    };
    let sliced_topics = |args: &[&str]| -> Vec<String> {
        let o = slice(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(&out).expect("slice output");
        let mut topics: Vec<String> =
            mcap::MessageStream::new(&bytes).expect("mcap").map(|m| m.expect("message").channel.topic.clone()).collect();
        topics.sort();
        topics.dedup();
        topics
    };
    for args in [&["-y", "/energy|/log"][..], &["-y", "/particles/.*"], &["-n", "/particles/.*|/contacts|/checkpoint"]] {
        assert_eq!(replayed_topics(args), sliced_topics(args), "{args:?}");
    }
    assert_eq!(replayed_topics(&["-y", "/particles/.*"]), ["/particles/scene", "/particles/state"]);
    // A prefix is not a topic: nothing matches, in both tools; the earlier slice stays as it was.
    let earlier = std::fs::read(&out).expect("the last slice");
    let (r, s) = (replay(&["-y", "/particles"]), slice(&["-y", "/particles"]));
    for (o, tool) in [(&r, "replay"), (&s, "slice")] {
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{tool}: {stderr}");
        assert!(stderr.contains("no message") && stderr.contains("matches the selection"), "{tool}: {stderr}");
    }
    assert!(r.stdout.is_empty(), "nothing printed");
    assert_eq!(std::fs::read(&out).expect("the last slice"), earlier, "nothing written");
    assert!(String::from_utf8_lossy(&r.stderr).contains("/projectile/state"), "the error lists the file's topics");
    // Include and exclude together: refused by both.
    for o in [replay(&["-y", "/energy", "-n", "/log"]), slice(&["-y", "/energy", "-n", "/log"])] {
        assert_ne!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `plunge-replay --format xyz` writes every `/particles/state` frame as extended XYZ with the
/// recorded values (f32, exact), each disc's type and the box from the scene.
#[test]
fn xyz_export_holds_every_frame_with_its_recorded_values() {
    let (xyz, _) = run_tool(REPLAY, &[golden_run().as_os_str(), "--format".as_ref(), "xyz".as_ref()]);
    let (frames, _) = run_tool(REPLAY, &[golden_run().as_os_str(), "-y".as_ref(), "/particles/state".as_ref()]);
    let frames: Vec<serde_json::Value> = frames.lines().map(|l| serde_json::from_str(l).expect("JSON line")).collect();
    assert!(!frames.is_empty());
    let mut lines = xyz.lines();
    for (k, frame) in frames.iter().enumerate() {
        let data = &frame["data"];
        let ids = data["id"].as_array().expect("ids");
        assert_eq!(lines.next().map(str::to_string), Some(ids.len().to_string()), "frame {k}: disc count");
        let comment = lines.next().expect("comment line");
        assert!(comment.starts_with("Lattice=\"0.01 0 0 0 0.02 0 0 0 0.001\" Properties=id:I:1:type:S:1:radius:R:1:pos:R:3:velo:R:3:omega:R:3"), "{comment}");
        assert!(comment.contains(&format!("Time={} step={}", data["time_s"].as_f64().expect("time_s"), data["step"])), "{comment}");
        for (i, id) in ids.iter().enumerate() {
            let line: Vec<&str> = lines.next().expect("disc line").split(' ').collect();
            // The projectile, an impact's last disc, is typed so for OVITO's particle types.
            assert_eq!(line[1], if i + 1 == ids.len() { "projectile" } else { "bed" }, "frame {k}, disc {i}: type");
            let columns: Vec<f64> = line.iter().enumerate().filter(|(c, _)| *c != 1).map(|(_, c)| c.parse::<f32>().expect("number") as f64).collect();
            let recorded = |name: &str| data[name][i].as_f64().expect("a recorded value");
            let expected = [id.as_f64().expect("id"), recorded("radius_m"), recorded("x_m"), recorded("y_m"), 0.0, recorded("vx_m_per_s"), recorded("vy_m_per_s"), 0.0, 0.0, 0.0, recorded("omega_rad_per_s")];
            assert_eq!(columns, expected, "frame {k}, disc {i}");
        }
    }
    assert_eq!(lines.next(), None, "nothing after the last frame");
}

/// Each tool names itself in `--version` and describes itself (not the crate) in `-h`.
#[test]
fn each_tool_names_and_describes_itself() {
    for (bin, name, about) in [
        (STATS, "plunge-stats", "Penetration-depth statistics"),
        (SLICE, "plunge-slice", "Filter, decimate or salvage"),
        (REPLAY, "plunge-replay", "Replay a plunge recording"),
    ] {
        let version = Command::new(bin).arg("--version").output().expect("run");
        assert!(String::from_utf8_lossy(&version.stdout).starts_with(&format!("{name} ")), "{name} --version");
        let help = Command::new(bin).arg("-h").output().expect("run");
        assert!(String::from_utf8_lossy(&help.stdout).starts_with(about), "{name} -h: {}", String::from_utf8_lossy(&help.stdout));
    }
}

#[test]
fn a_bed_and_the_impact_on_it_have_the_same_structure() {
    // The settled bed of bed.mcap (its last frame) is the bed of run.mcap at launch (its first
    // frame without the projectile): two paths through `--bed-structure`, one answer.
    use plunge_tools::analysis::structure;
    use plunge_format::recording::Recording;
    let of = |name: &str| structure::of_recording(&Recording::open(&golden_dir().join(name)).expect("open")).expect("structure");
    let (bed, run) = (of("bed.mcap"), of("run.mcap"));
    assert_eq!(bed, run);
    assert!(bed.window_discs > 0 && bed.packing_fraction > 0.5 && bed.packing_fraction < 0.91, "{bed:?}");
    let (stdout, _) = run_tool(STATS, &["--bed-structure".as_ref(), "--json".as_ref(), golden_dir().join("bed.mcap").as_os_str()]);
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    assert_eq!(json["beds"][0]["structure"]["window_discs"].as_u64(), Some(bed.window_discs as u64));
}

/// Issue 35: a sliced copy given before its whole recording no longer takes the whole one down
/// with it (the copy left out as a slice, the whole run as "the same impact as" the copy: no
/// run, exit 0); and a selection that leaves no run exits 1 saying why, `--compare` too.
#[test]
fn a_slice_before_its_whole_run_leaves_the_run_counted_and_no_run_is_an_error() {
    let dir = std::env::temp_dir().join(format!("plunge-identity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let slice = dir.join("a-slice.mcap");
    let made = Command::new(SLICE).arg(golden_run()).arg("-o").arg(&slice).args(["--every", "2"]).output().expect("plunge-slice");
    assert!(made.status.success(), "{made:?}");
    for order in [[slice.as_os_str(), golden_run().as_os_str()], [golden_run().as_os_str(), slice.as_os_str()]] {
        let (stdout, stderr) = run_tool(STATS, &[std::ffi::OsStr::new("--json"), order[0], order[1]]);
        let json: serde_json::Value = serde_json::from_str(&stdout).expect("json");
        let runs = json["runs"].as_array().expect("runs");
        assert_eq!(runs.len(), 1, "{stderr}");
        assert!(runs[0]["file"].as_str().expect("file").ends_with("golden/run.mcap"), "{stdout}");
        assert!(stderr.contains("sliced"), "{stderr}");
    }
    for extra in [&[][..], &["--compare"][..]] {
        let out = Command::new(STATS).args(extra).arg(&slice).output().expect("plunge-stats");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {stderr}");
        assert!(stderr.contains("no run to analyse") && out.stdout.is_empty(), "{extra:?}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
