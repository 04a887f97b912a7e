//! One command-line convention across the tools: a refused command line exits 2, an error 1
//! with one line that names what the user gave (not a temporary file, not a cause twice).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TOOLS: [&str; 3] = [env!("CARGO_BIN_EXE_plunge-stats"), env!("CARGO_BIN_EXE_plunge-replay"), env!("CARGO_BIN_EXE_plunge-slice")];

fn golden_run() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/golden/run.mcap")
}

fn run(bin: &str, args: &[&str]) -> Output {
    Command::new(bin).args(args).output().unwrap_or_else(|e| panic!("running {bin}: {e}"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plunge-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn an_unknown_flag_exits_2_in_every_tool() {
    let run_file = golden_run();
    for bin in TOOLS {
        let out = run(bin, &["--no-such-flag", run_file.to_str().expect("path")]);
        assert_eq!(out.status.code(), Some(2), "{bin}: {}", stderr(&out));
        assert!(stderr(&out).contains("--no-such-flag"), "{bin}: {}", stderr(&out));
    }
}

#[test]
fn a_missing_file_is_named_once_with_its_cause_once() {
    for bin in TOOLS {
        let args: &[&str] = if bin.ends_with("plunge-slice") { &["missing.mcap", "-o", "out.mcap"] } else { &["missing.mcap"] };
        let out = run(bin, args);
        let text = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{bin}: {text}");
        assert_eq!(text.matches("No such file or directory").count(), 1, "{bin}: {text}");
        assert!(text.contains("missing.mcap"), "{bin}: {text}");
    }
}

#[test]
fn a_folder_given_to_plunge_stats_is_refused_saying_what_to_give() {
    let dir = temp_dir("folder-argument");
    for flags in [&[][..], &["--bed-structure"][..], &["--compare"][..]] {
        let mut args: Vec<&str> = flags.to_vec();
        args.push(dir.to_str().expect("path"));
        let out = run(TOOLS[0], &args);
        let text = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{flags:?}: {text}");
        assert!(text.contains("is a folder") && text.contains("/*.mcap"), "{flags:?}: {text}");
        assert!(out.stdout.is_empty(), "{flags:?}: printed {:?}", String::from_utf8_lossy(&out.stdout));
    }
}

#[test]
fn a_missing_output_folder_is_named_as_given() {
    let dir = temp_dir("no-folder");
    let out_path = dir.join("nowhere/slice.mcap");
    let out = run(TOOLS[2], &[golden_run().to_str().expect("path"), "-o", out_path.to_str().expect("path")]);
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("the folder") && text.contains("nowhere does not exist") && !text.contains(".partial"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_group_by_naming_no_column_is_one_usage_error() {
    let run_file = golden_run();
    let path = run_file.to_str().expect("path");
    let out = run(TOOLS[0], &[path, path, "--allow-mixed", "--group-by", "bogus"]);
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert_eq!(text.matches("bogus").count(), 1, "said once, not per file: {text}");
    assert!(text.contains("max_depth_m"), "the columns are listed: {text}");
}

#[test]
fn a_speed_range_is_given_as_min_comma_max() {
    let dir = temp_dir("speed-range");
    let picture = dir.join("p.png");
    let args = |range: &'static str| vec![golden_run().display().to_string(), "--picture".into(), picture.display().to_string(), "--speed-range-m-per-s".into(), range.into()];
    let ok = Command::new(TOOLS[1]).args(args("0,5")).output().expect("replay");
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert!(stderr(&ok).contains("colour scale 0"), "{}", stderr(&ok));
    for bad in ["5,0", "5", "0,5,9"] {
        let out = Command::new(TOOLS[1]).args(args(bad)).output().expect("replay");
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", stderr(&out));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A metadata value that is not UTF-8 (in a file whose writer computes no CRCs, so nothing
/// else catches it) is reported on one plain line, not as the parser's coloured backtrace.
#[test]
fn a_metadata_value_that_is_not_utf8_is_one_plain_line() {
    let dir = temp_dir("bad-utf8");
    let mut bytes = Vec::new();
    {
        let mut writer = mcap::WriteOptions::new()
            .library("a test writer")
            .calculate_data_section_crc(false)
            .calculate_summary_section_crc(false)
            .create(std::io::Cursor::new(&mut bytes))
            .expect("writer");
        let channel = writer.add_channel(0, "/t", "json", &Default::default()).expect("channel");
        let header = mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
        writer.write_to_known_channel(&header, b"{}").expect("message");
        let metadata = [("kind".to_string(), "impact-XYZ".to_string())].into_iter().collect();
        writer.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata }).expect("metadata");
        writer.finish().expect("finish");
    }
    let at = bytes.windows(10).position(|w| w == b"impact-XYZ").expect("the value") + 7;
    bytes[at] = 0xFF;
    let path = dir.join("bad.mcap");
    std::fs::write(&path, &bytes).expect("write");
    let out_path = dir.join("out.mcap");
    for bin in TOOLS {
        let args: Vec<&str> = if bin.ends_with("plunge-slice") { vec![path.to_str().unwrap(), "-o", out_path.to_str().unwrap()] } else { vec![path.to_str().unwrap()] };
        let out = run(bin, &args);
        let text = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{bin}: {text}");
        assert!(!text.contains('\u{1b}') && !text.contains("binrw") && !text.contains(".cargo"), "{bin}: {text}");
        assert!(text.contains("metadata record") && text.contains("at byte") && text.contains("utf-8"), "{bin}: {text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
