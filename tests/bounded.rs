//! Bounded resources and early refusals: what would exhaust memory or fail late is refused
//! before any work, by name, or bounded.

mod common;

use common::{describe, output, plunge_cmd, run_ok, small_scene_path, topic_counts, TempDir};

#[test]
fn a_progress_interval_beyond_what_a_duration_holds_is_refused_before_work() {
    let dir = TempDir::new("progress-interval");
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("run").arg("--scene").arg(small_scene_path()).args(["-v", "20", "-o", "run.mcap", "--progress-interval-s", "1e20"]);
    let out = output("run --progress-interval-s 1e20", &mut cmd);
    assert_eq!(out.status.code(), Some(1), "{}", describe("run", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--progress-interval-s 1e20: too long"), "{stderr}");
    assert!(std::fs::read_dir(dir.path()).expect("dir").next().is_none(), "nothing written, no bed prepared");
}

/// `plunge run --frame-interval-s 0` without `--bed` recorded every step of its bed's
/// preparation (167 MB for 60 discs): the run's flags are the run's, its bed is recorded as
/// `plunge prepare` records one.
#[test]
fn a_runs_recording_flags_do_not_apply_to_the_bed_it_prepares() {
    let dir = TempDir::new("run-flags-bed");
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("run").arg("--scene").arg(small_scene_path()).args(["-v", "20", "-o", "run.mcap", "--frame-interval-s", "0"]);
    run_ok("run --frame-interval-s 0", &mut cmd);
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("prepare").arg("--scene").arg(small_scene_path()).args(["-o", "prepared.mcap"]);
    run_ok("prepare", &mut cmd);
    let (bed, prepared) = (topic_counts(&dir.join("bed-seed1.mcap")), topic_counts(&dir.join("prepared.mcap")));
    assert_eq!(bed, prepared, "the run's bed is recorded as a prepared bed");
    let run = topic_counts(&dir.join("run.mcap"));
    let steps = run["/projectile/state"];
    assert!(run["/particles/state"] + 1 >= steps, "the run itself records a frame every step: {run:?}");
}

/// A CSV of 20,000 discs piled on one point (2·10⁸ overlapping pairs) is refused after a
/// bounded search: the message says "at least" and names lines.
#[test]
fn a_csv_bed_of_discs_piled_on_one_point_is_refused_with_a_bounded_list() {
    let dir = TempDir::new("csv-pile");
    let mut csv = format!("{}\n", plunge::bed::csv::HEADER);
    for k in 0..20_000 {
        csv += &format!("{},0.005,0.0005,0,0,0\n", 0.005 + 1e-9 * (k % 5) as f64);
    }
    dir.write("pile.csv", &csv);
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("run").arg("--scene").arg(small_scene_path()).args(["--bed", "pile.csv", "-v", "20", "-o", "run.mcap"]);
    let out = output("run on a pile", &mut cmd);
    assert_eq!(out.status.code(), Some(1), "{}", describe("run", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("pile.csv") && stderr.contains("at least 1000 overlaps") && stderr.contains("(line 2)"), "{stderr}");
    assert!(!dir.join("run.mcap").exists());
}
