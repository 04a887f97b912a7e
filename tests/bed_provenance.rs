//! Issue 35 items 1–3: a run records its bed's provenance and structure (metadata record
//! `bed`), takes its bed's preparation, and is filed and identified by the scene as run; a CSV
//! bed must be its scene's bed unless it defines it; one impact counts once whatever seed a
//! CSV run says.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{output, plunge_cmd, run_ok, small_scene_path, TempDir};
use plunge_format::recording::Recording;
use plunge_tools::analysis::structure::{of_recording, BedStructure};

fn stats_cmd() -> Command {
    Command::new(PathBuf::from(env!("CARGO_BIN_EXE_plunge")).with_file_name("plunge-stats"))
}

/// `plunge-stats --json ARGS` in `dir`, parsed.
fn stats_json(dir: &TempDir, args: &[&str]) -> serde_json::Value {
    let out = run_ok("plunge-stats", stats_cmd().current_dir(dir.path()).arg("--json").args(args));
    serde_json::from_slice(&out.stdout).expect("plunge-stats --json prints JSON")
}

fn metadata(dir: &TempDir, name: &str) -> plunge_tools::provenance::Metadata {
    Recording::open(&dir.join(name)).expect("open").metadata().expect("metadata")
}

/// A small-scene command in `dir`: `plunge SUBCOMMAND --scene small.toml ARGS`.
fn small(dir: &TempDir, subcommand: &str, args: &[&str]) -> Command {
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg(subcommand).arg("--scene").arg(small_scene_path()).args(args);
    cmd
}

const SHORT_RUN: [&str; 4] = ["-v", "20", "--time-cap-s", "1e-3"];

/// The case: a plain and a loose (preparation μ = 0.3) bed, each run once with each
/// preparation's scene. A run takes its bed's preparation (recorded in its scene and its `bed`
/// record), so `--compare` forms two experiments by preparation, and the two runs on each bed
/// are one impact, counted once: every impact in exactly one experiment.
#[test]
fn runs_on_two_preparations_form_two_experiments_with_every_impact_once() {
    let dir = TempDir::new("two-preparations");
    let loose = "settle.bed_bed_friction_coefficient=0.3";
    run_ok("prepare plain", &mut small(&dir, "prepare", &["-o", "plain.mcap"]));
    run_ok("prepare loose", &mut small(&dir, "prepare", &["--seed", "2", "--set", loose, "-o", "loose.mcap"]));
    let run = |name: &str, bed: &str, set: &[&str]| {
        let mut args = vec!["--bed", bed, "-o", name];
        args.extend(SHORT_RUN);
        for s in set {
            args.extend(["--set", s]);
        }
        run_ok(name, &mut small(&dir, "run", &args))
    };
    run("a.mcap", "plain.mcap", &[]);
    let taken = run("l.mcap", "loose.mcap", &[]);
    assert!(String::from_utf8_lossy(&taken.stderr).contains("takes the preparation of its bed"), "the run says so");
    run("ll.mcap", "loose.mcap", &[loose]);
    run("p.mcap", "plain.mcap", &[loose]);
    for (name, friction, source) in [("a.mcap", "0.1", "recording"), ("l.mcap", "0.3", "recording"), ("ll.mcap", "0.3", "recording"), ("p.mcap", "0.1", "recording")] {
        let m = metadata(&dir, name);
        assert_eq!(m["scene"]["settle.bed_bed_friction_coefficient"], friction, "{name}: the scene as run");
        assert_eq!(m["bed"]["preparation.settle.bed_bed_friction_coefficient"], friction, "{name}: the bed's preparation");
        assert_eq!(m["bed"]["source"], source);
    }
    let json = stats_json(&dir, &["--compare", "a.mcap", "l.mcap", "ll.mcap", "p.mcap"]);
    let experiments = json["experiments"].as_array().expect("experiments");
    assert_eq!(experiments.len(), 2, "{json}");
    let friction: Vec<&str> = experiments.iter().map(|e| e["differs_in"]["settle.bed_bed_friction_coefficient"].as_str().expect("labelled")).collect();
    assert_eq!(friction, ["0.1", "0.3"]);
    assert_eq!(experiments.iter().map(|e| e["runs"].as_array().expect("runs").len()).sum::<usize>(), 2, "one impact on each bed");
    let left_out: Vec<&str> = json["left_out"].as_array().expect("left out").iter().map(|l| l["file"].as_str().expect("file")).collect();
    assert_eq!(left_out, ["ll.mcap", "p.mcap"], "each a copy of an impact counted under its bed's preparation");
}

/// Two runs on one CSV bed are one impact whatever seeds they say; a run on a bed recording
/// and one on its CSV export are two (a CSV carries no springs: another starting state), and
/// two experiments, the CSV's preparation being unknown to plunge.
#[test]
fn a_csv_beds_seed_is_a_label_and_its_export_is_another_bed() {
    let dir = TempDir::new("csv-identity");
    run_ok("prepare csv", &mut small(&dir, "prepare", &["-o", "bed.csv"]));
    run_ok("prepare mcap", &mut small(&dir, "prepare", &["-o", "bed.mcap"]));
    for (name, seed, bed) in [("s1.mcap", "1", "bed.csv"), ("s7.mcap", "7", "bed.csv"), ("m.mcap", "1", "bed.mcap")] {
        let mut args = vec!["--bed", bed, "--seed", seed, "-o", name];
        args.extend(SHORT_RUN);
        run_ok(name, &mut small(&dir, "run", &args));
    }
    assert_eq!(metadata(&dir, "s7.mcap")["bed"]["source"], "csv");
    assert_eq!(metadata(&dir, "s7.mcap")["bed"]["defines_bed"], "false");
    let json = stats_json(&dir, &["s1.mcap", "s7.mcap"]);
    assert_eq!(json["runs"].as_array().expect("runs").len(), 1, "{json}");
    assert!(json["left_out"][0]["reason"].as_str().expect("reason").contains("the same impact as s1.mcap"), "{json}");
    let (csv, recording) = (metadata(&dir, "s1.mcap"), metadata(&dir, "m.mcap"));
    assert_ne!(csv["run"]["bed_content_sha256"], recording["run"]["bed_content_sha256"], "the export lacks the springs");
    let json = stats_json(&dir, &["--compare", "s1.mcap", "m.mcap"]);
    let sources: Vec<&str> = json["experiments"].as_array().expect("experiments").iter().map(|e| e["differs_in"]["bed.source"].as_str().expect("source")).collect();
    assert_eq!(sources, ["csv", "recording"], "{json}");
}

/// A CSV bed of another scene is refused naming the first difference; `--bed-defines-bed`
/// takes its discs as they are, the scene's count and sizes set from them and recorded so.
#[test]
fn a_csv_bed_must_fit_its_scene_unless_it_defines_it() {
    let dir = TempDir::new("csv-fit");
    run_ok("prepare csv", &mut small(&dir, "prepare", &["-o", "bed.csv"]));
    let refused = |what: &str, cmd: &mut Command, words: &[&str]| {
        let out = output(what, cmd);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {stderr}");
        for w in words {
            assert!(stderr.contains(w), "{what}: stderr does not name {w}: {stderr}");
        }
    };
    // The paper scene (2050 discs, 50 mm box) on the small scene's 60 discs.
    refused("paper scene", plunge_cmd(dir.path()).args(["run", "--bed", "bed.csv", "-o", "p.mcap"]), &["bed.csv", "bed.count", "60", "2050", "--bed-defines-bed"]);
    let with = |extra: &[&str]| {
        let mut args = vec!["--bed", "bed.csv", "-o", "d.mcap"];
        args.extend(SHORT_RUN);
        args.extend(extra);
        small(&dir, "run", &args)
    };
    refused("one disc fewer", &mut with(&["--set", "bed.count=59"]), &["bed.count", "the bed has 60 discs, the scene 59"]);
    refused("larger grains", &mut with(&["--set", "bed.diameter_m=0.0012"]), &["bed.diameter_m", "radius 0.0005 m"]);
    // The paper's box is five times wider than the small bed: defining the bed does not
    // define the box.
    refused("paper box", plunge_cmd(dir.path()).args(["run", "--bed", "bed.csv", "--bed-defines-bed", "-o", "p.mcap"]), &["box.width_m", "right wall"]);
    assert!(!dir.join("p.mcap").exists() && !dir.join("d.mcap").exists(), "nothing recorded");
    run_ok("defines the bed", &mut with(&["--set", "bed.count=59", "--bed-defines-bed"]));
    let m = metadata(&dir, "d.mcap");
    assert_eq!((m["scene"]["bed.count"].as_str(), m["scene"]["bed.diameter_spread"].as_str()), ("60", "0.0"), "the bed's count and sizes are the scene's");
    assert_eq!(m["bed"]["defines_bed"], "true");
    run_ok("prepare mcap", &mut small(&dir, "prepare", &["-o", "bed.mcap"]));
    refused("a recording", &mut small(&dir, "run", &["--bed", "bed.mcap", "--bed-defines-bed", "-o", "r.mcap"]), &["--bed-defines-bed is for CSV beds"]);
}

/// The structure a bed recording and a run record is what `--bed-structure` computes from
/// their frames, to the bit, and `--bed-structure` reads it from the record.
#[test]
fn the_recorded_bed_structure_is_the_structure_of_the_recorded_bed() {
    let dir = TempDir::new("recorded-structure");
    run_ok("prepare", &mut small(&dir, "prepare", &["-o", "bed.mcap"]));
    run_ok("prepare csv", &mut small(&dir, "prepare", &["-o", "bed.csv"]));
    let mut args = vec!["--bed", "bed.mcap", "-o", "run.mcap"];
    args.extend(SHORT_RUN);
    run_ok("run", &mut small(&dir, "run", &args));
    args[1] = "bed.csv";
    args[3] = "csv-run.mcap";
    run_ok("run on csv", &mut small(&dir, "run", &args));
    for name in ["bed.mcap", "run.mcap", "csv-run.mcap"] {
        let rec = Recording::open(&dir.join(name)).expect("open");
        let recorded = BedStructure::from_metadata(&rec.metadata().expect("metadata")["bed"]).expect("recorded").expect("parses");
        assert_eq!(recorded, of_recording(&rec).expect("computed"), "{name}");
    }
    let json = stats_json(&dir, &["--bed-structure", "bed.mcap", "run.mcap", "csv-run.mcap"]);
    let origins: Vec<(&str, &str)> =
        json["beds"].as_array().expect("beds").iter().map(|b| (b["structure_from"].as_str().expect("from"), b["bed"].as_str().expect("bed"))).collect();
    assert_eq!(origins, [("recorded", "prepared"), ("recorded", "recording"), ("recorded", "csv")]);
    // The same as CSV, the numbers in round-trip form.
    let csv = run_ok("--bed-structure --csv", stats_cmd().current_dir(dir.path()).args(["--bed-structure", "--csv", "bed.mcap", "csv-run.mcap"]));
    let text = String::from_utf8_lossy(&csv.stdout).into_owned();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "file,seed,window_discs,packing_fraction,coordination_number,rattler_fraction,mean_psi6,crystalline_fraction,structure_from,bed");
    let phi: f64 = lines[1].split(',').nth(3).expect("phi").parse().expect("a number");
    assert_eq!(phi, json["beds"][0]["structure"]["packing_fraction"].as_f64().expect("phi"));
    assert!(lines[2].ends_with(",recorded,csv"), "{}", lines[2]);
}

/// plunge-stats' readable report holds the table only: the drag-fit warnings (the small
/// scene's descents leave ≈ 30 % unexplained) go to stderr, as every warning does; the CSV
/// names each run's group (with --compare, its experiment).
#[test]
fn warnings_stay_out_of_the_report_and_the_csv_names_the_group() {
    let dir = TempDir::new("report-warnings");
    run_ok("prepare", &mut small(&dir, "prepare", &["-o", "bed.mcap"]));
    let mut args = vec!["--bed", "bed.mcap", "-o", "run.mcap"];
    args.extend(SHORT_RUN);
    run_ok("run", &mut small(&dir, "run", &args));
    let out = run_ok("plunge-stats", stats_cmd().current_dir(dir.path()).arg("run.mcap"));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stderr.contains("warning: run.mcap: eq. 1"), "{stderr}");
    assert!(!stdout.contains("warning"), "{stdout}");
    let csv = run_ok("--compare --csv", stats_cmd().current_dir(dir.path()).args(["--compare", "--csv", "run.mcap"]));
    let text = String::from_utf8_lossy(&csv.stdout).into_owned();
    let (header, row) = (text.lines().next().expect("header"), text.lines().nth(1).expect("row"));
    assert!(header.ends_with(",group") && row.ends_with(",A"), "{header}\n{row}");
}
