//! `plunge accuracy` as a study that can stop and go on: every finished run is a journal line,
//! a rerun reuses exactly the runs of its own scenes, and the results are those of one run.

mod common;

use common::{plunge_cmd, run_ok, small_scene_path, TempDir};

/// A tiny study: the small scene, 3 beds, 2 speeds, 2 projectile sizes, the reference and N = 25.
fn study(dir: &TempDir, scene: &std::path::Path) -> std::process::Output {
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("accuracy").arg("--scene").arg(scene);
    cmd.args(["--seeds", "1,2,3", "--impact-speeds-m-per-s", "10,20", "--projectile-diameters-m", "0.002,0.003"]);
    cmd.args(["--steps-per-contact", "25", "--stiffness-factors", "--sleep-steps-per-contact", "--jobs", "2", "--out", "study"]);
    run_ok("plunge accuracy", &mut cmd)
}

fn results(dir: &TempDir) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("study/accuracy.json")).expect("accuracy.json");
    let mut json: serde_json::Value = serde_json::from_str(&text).expect("json");
    // Wall times differ from run to run; everything else must not.
    for run in json["runs"].as_array_mut().expect("runs") {
        run["wall_time_s"] = serde_json::Value::Null;
    }
    for row in json["rows"].as_array_mut().expect("rows") {
        row["mean_wall_time_s"] = serde_json::Value::Null;
        row["speed_up"] = serde_json::Value::Null;
    }
    json
}

fn journal_lines(dir: &TempDir) -> Vec<String> {
    std::fs::read_to_string(dir.join("study/runs.jsonl")).expect("journal").lines().map(str::to_string).collect()
}

#[test]
fn a_stopped_study_goes_on_with_the_runs_it_has_and_only_its_own() {
    let dir = TempDir::new("accuracy-journal");
    let scene = small_scene_path();
    study(&dir, &scene);
    let first = results(&dir);
    let lines = journal_lines(&dir);
    assert_eq!(lines.len(), 3 * 2 * 2 * 2, "one line per run: 3 beds × 2 speeds × 2 sizes × 2 settings");
    let rows = first["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2 * 2 * 2, "a row per setting, size and speed");
    assert!(rows.iter().all(|r| r["pairs"] == 3), "every row pairs the 3 beds: {rows:?}");
    assert_eq!(first["exponents"].as_array().expect("exponents").len(), 2 * 2, "b per setting and size");

    // A rerun reuses every run and gives the same results.
    let out = study(&dir, &scene);
    assert!(String::from_utf8_lossy(&out.stderr).contains("24 of 24 runs already"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(journal_lines(&dir), lines, "nothing rerun, nothing appended");
    assert_eq!(results(&dir), first);

    // A study stopped while writing its last line: that line is dropped, its run redone.
    let mut cut = lines[..lines.len() - 1].join("\n");
    cut.push('\n');
    cut.push_str(&lines[lines.len() - 1][..20]);
    std::fs::write(dir.join("study/runs.jsonl"), cut).expect("write");
    let out = study(&dir, &scene);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("line 24 is cut") && stderr.contains("23 of 24 runs already"), "{stderr}");
    assert_eq!(journal_lines(&dir).len(), 24);
    assert_eq!(results(&dir), first, "the redone run is the same run");

    // Another scene (a longer time cap: these runs arrest before either, but it is another
    // scene): no journal line is its run.
    let mut table: toml::Table = toml::from_str(&std::fs::read_to_string(&scene).expect("scene")).expect("toml");
    table["stop"].as_table_mut().expect("[stop]").insert("time_cap_s".into(), toml::Value::Float(0.0021));
    let other = dir.write("other.toml", &toml::to_string(&table).expect("toml"));
    let out = study(&dir, &other);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("already in"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(journal_lines(&dir).len(), 48);
}

#[test]
fn a_journal_line_that_is_not_a_run_is_an_error_naming_it() {
    let dir = TempDir::new("accuracy-bad-journal");
    std::fs::create_dir_all(dir.join("study")).expect("mkdir");
    std::fs::write(dir.join("study/runs.jsonl"), "{\"key\": 3}\n").expect("write");
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("accuracy").arg("--scene").arg(small_scene_path()).args(["--seeds", "1", "--out", "study"]);
    let out = common::output("plunge accuracy", &mut cmd);
    assert_eq!(out.status.code(), Some(1), "{}", common::describe("accuracy", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("runs.jsonl: line 1 is not a run"), "{stderr}");
}
