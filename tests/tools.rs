//! The simulator and the offline tools agree: `plunge run`'s summary is `plunge-stats`'s
//! analysis of the same file, and sweeps resume without redoing finished runs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn plunge() -> Command {
    Command::new(env!("CARGO_BIN_EXE_plunge"))
}

fn fixture(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(path)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plunge-tools-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("spawn");
    assert!(out.status.success(), "{cmd:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8")
}

#[test]
fn run_summary_equals_the_offline_analysis_of_its_recording() {
    let dir = temp_dir("online");
    let scene = fixture("scenes/small.toml");
    let stdout = run_ok(plunge().arg("run").arg("--scene").arg(&scene).arg("--out-dir").arg(&dir).args([
        "-o",
        "run.mcap",
        "--time-cap-s",
        "1e-3",
        "--json",
    ]));
    let online: serde_json::Value = serde_json::from_str(stdout.trim()).expect("json");
    let rec = plunge_tools::recording::Recording::open(&dir.join("run.mcap")).expect("open");
    let offline = serde_json::to_value(plunge_tools::analysis::analyse(&rec).expect("analyse")).expect("json");
    assert_eq!(online["analysis"], offline);
    // And it is a real analysis, not an empty one.
    assert!(offline["max_depth_m"].as_f64().expect("depth") > 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

fn mtimes(dir: &Path) -> Vec<(PathBuf, std::time::SystemTime)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .expect("runs")
        .map(|e| {
            let p = e.expect("entry").path();
            let t = std::fs::metadata(&p).and_then(|m| m.modified()).expect("mtime");
            (p, t)
        })
        .collect();
    out.sort();
    out
}

#[test]
fn an_interrupted_sweep_resumes_without_redoing_finished_runs() {
    let dir = temp_dir("sweep");
    let sweep = fixture("sweeps/small.toml");
    let sweep_cmd = || {
        let mut c = plunge();
        c.arg("sweep").arg(&sweep).arg("--out").arg(&dir).args(["--jobs", "2"]);
        c
    };
    run_ok(&mut sweep_cmd());
    let runs = dir.join("runs");
    let before = mtimes(&runs);
    assert_eq!(before.len(), 4, "2 speeds × 2 seeds");
    // Simulate an interruption: one run never written, one half-written (no summary).
    std::fs::remove_file(&before[0].0).expect("remove");
    let half = std::fs::read(&before[1].0).expect("read");
    std::fs::write(&before[1].0, &half[..half.len() / 2]).expect("truncate");
    std::thread::sleep(std::time::Duration::from_millis(20));
    run_ok(&mut sweep_cmd());
    let after = mtimes(&runs);
    assert_eq!(after.len(), 4);
    assert_ne!(after[0].1, before[0].1, "the missing run was redone");
    assert_ne!(after[1].1, before[1].1, "the half-written run was redone");
    assert_eq!(after[2..], before[2..], "finished runs were not redone");
    // Every run is finished and analysable.
    for (path, _) in &after {
        let rec = plunge_tools::recording::Recording::open(path).expect("open");
        assert!(rec.is_finished(), "{} has no summary", path.display());
        plunge_tools::analysis::analyse(&rec).expect("analyse");
    }
    // The manifest has one self-contained job a line; --task runs just that line.
    let manifest = std::fs::read_to_string(dir.join("manifest.jsonl")).expect("manifest");
    assert_eq!(manifest.lines().count(), 4);
    let job: serde_json::Value = serde_json::from_str(manifest.lines().nth(3).expect("line")).expect("job");
    let output = PathBuf::from(job["output"].as_str().expect("output"));
    std::fs::remove_file(&output).expect("remove");
    run_ok(sweep_cmd().args(["--task", "3"]));
    assert!(output.exists(), "--task 3 wrote its run");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_failed_sweep_job_is_reported_and_the_others_finish() {
    let dir = temp_dir("sweep-fail");
    // A projectile wider than the small scene's 10 mm box fails validation.
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "scene = {:?}\nimpact_speeds_m_per_s = [20]\nprojectile_diameters_m = [0.002, 0.02]\nseeds = [1]\n",
            fixture("scenes/small.toml")
        ),
    )
    .expect("sweep file");
    let out = plunge().arg("sweep").arg(&sweep).arg("--out").arg(dir.join("out")).output().expect("spawn");
    assert!(!out.status.success(), "a failed job must fail the sweep");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("projectile.diameter_m"), "the failure names the field: {stderr}");
    assert!(stderr.contains("1 of 2 jobs failed"), "{stderr}");
    let runs: Vec<_> = std::fs::read_dir(dir.join("out/runs")).expect("runs").collect();
    assert_eq!(runs.len(), 1, "the valid job still ran");
    std::fs::remove_dir_all(&dir).ok();
}
