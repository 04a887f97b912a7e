//! The stop rules (`stop.rule`): the simulator's `rest` rule and the offline analysis's replay
//! of it agree, run by run; a run recorded with the first-descent rule off and judged by
//! `plunge-stats --stop-rule rest` gets the verdict and the depth of the run that stopped by it.

mod common;

use std::path::Path;

use common::{plunge_cmd, prepare_small_bed, run_ok, small_scene_path, TempDir};
use plunge_format::descent::{StopReason, StopRule};
use plunge_format::recording::Recording;
use plunge_tools::analysis::{analyse, analyse_in_full_with, Rejudge, RunStats};
use plunge_tools::analysis::surface::SurfaceDefinition;

fn open(path: &Path) -> Recording {
    Recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `outcome` metadata of a recording.
fn outcome(path: &Path) -> std::collections::BTreeMap<String, String> {
    open(path).metadata().expect("metadata")["outcome"].clone()
}

fn rest(path: &Path) -> RunStats {
    let rejudge = Rejudge { rule: StopRule::Rest, rest_speed_m_per_s: None, rest_window_s: None };
    analyse_in_full_with(&open(path), SurfaceDefinition::ColumnMean, Some(rejudge)).expect("analyse").stats
}

#[test]
fn the_rest_rule_of_the_simulator_and_of_the_replay_agree() {
    let dir = TempDir::new("stop-rules");
    let small = small_scene_path();
    let bed = prepare_small_bed(&dir);
    let run = |name: &str, speed: &str, settings: &[&str]| {
        let mut cmd = plunge_cmd(dir.path());
        cmd.arg("run").arg("--scene").arg(&small).arg("--bed").arg(&bed).args(["-v", speed, "-o", name]);
        for s in settings {
            cmd.args(["--set", s]);
        }
        run_ok(name, &mut cmd);
        dir.join(name)
    };
    // The small bed throws the projectile back (a rebound at ≈ 0.7 m/s at 8 m/s), and a
    // 2 ms cap stops a run with neither rule deciding.
    for (speed, cap) in [("8", "0.01"), ("20", "0.01"), ("8", "4e-4")] {
        let cap_key = format!("stop.time_cap_s={cap}");
        let stopped = run(&format!("rest-{speed}-{cap}.mcap"), speed, &["stop.rule=\"rest\"", &cap_key]);
        // The first-descent rule off (its window longer than the run): recorded to the cap.
        let whole = run(&format!("whole-{speed}-{cap}.mcap"), speed, &["stop.arrest_window_s=1", &cap_key]);

        let recorded = outcome(&stopped);
        let simulated = StopReason::parse(&recorded["stop_reason"]).expect("a stop reason");
        let expected = if cap == "4e-4" { StopReason::NotArrested } else { StopReason::Rebounded };
        assert_eq!(simulated, expected, "v = {speed} m/s, cap {cap} s");
        let max_depth_m: f64 = recorded["max_depth_m"].parse().expect("a number");
        let first_descent_m: f64 = recorded["first_descent_max_depth_m"].parse().expect("a number");
        assert!(first_descent_m <= max_depth_m, "{first_descent_m} > {max_depth_m}");
        assert_eq!(recorded.contains_key("exit_speed_m_per_s"), simulated == StopReason::Rebounded, "{recorded:?}");

        // The analysis of the stopped run replays its own rule: the same verdict and depth.
        let own = analyse(&open(&stopped)).expect("analyse");
        assert_eq!((own.stop_reason, own.stop_rule, own.max_depth_m), (simulated, StopRule::Rest, max_depth_m));
        // The whole run judged by the rule: the same verdict, depth, time and exit speed.
        let judged = rest(&whole);
        assert_eq!(judged.stop_reason, simulated, "v = {speed} m/s");
        assert_eq!(judged.max_depth_m.to_bits(), max_depth_m.to_bits(), "v = {speed} m/s");
        assert_eq!(judged.first_descent_max_depth_m.to_bits(), first_descent_m.to_bits());
        assert_eq!(judged.exit_speed_m_per_s, own.exit_speed_m_per_s);
        if simulated == StopReason::Rebounded {
            // Nothing after the rebound goes deeper: the whole recording's maximum is the rule's.
            let plain = analyse(&open(&whole)).expect("analyse");
            assert_eq!(plain.max_depth_m, max_depth_m, "v = {speed} m/s");
            assert!(plain.final_time_s > own.final_time_s, "the whole run should go on after the rebound");
        }
    }
}

#[test]
fn a_run_stopped_by_the_first_descent_and_judged_by_rest_is_a_lower_bound() {
    let dir = TempDir::new("stop-rules-censored");
    let small = small_scene_path();
    let bed = prepare_small_bed(&dir);
    let name = "first-descent.mcap";
    run_ok(
        "run",
        plunge_cmd(dir.path()).arg("run").arg("--scene").arg(&small).arg("--bed").arg(&bed).args(["-v", "8", "-o", name]),
    );
    let path = dir.join(name);
    assert_eq!(outcome(&path)["stop_reason"], "arrested");
    // Stopped at the turning point, before the rest rule could decide: not a measured depth.
    let judged = rest(&path);
    assert_eq!(judged.stop_reason, StopReason::NotArrested);
    assert!(!judged.stop_reason.depth_is_measured());
}
