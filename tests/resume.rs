//! `plunge resume` yields the whole run: the parent's messages up to the checkpoint and the
//! continuation, recorded as the parent was. Its messages, summary and statistics are the
//! uninterrupted run's, bit for bit, from any checkpoint (the run is deterministic).

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{describe, output, plunge_cmd, resumed_from_step, run_ok, small_scene_path, TempDir};
use plunge_schemas::metadata::{CONTINUED_FROM_FILE, CONTINUED_FROM_STEP};
use plunge_format::recording::{RecordedMessage, Recording};

fn open(path: &Path) -> Recording {
    Recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn messages(path: &Path) -> Vec<RecordedMessage> {
    open(path).every_message().map(|m| m.unwrap_or_else(|e| panic!("{}: {e}", path.display()))).collect()
}

fn metadata(path: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    open(path).metadata().expect("metadata")
}

/// `plunge-stats`' statistics of the run, but the file name.
fn statistics(path: &Path) -> serde_json::Value {
    let mut stats = serde_json::to_value(plunge_tools::analysis::analyse(&open(path)).expect("analyse")).expect("json");
    stats.as_object_mut().expect("an object").remove("file");
    stats
}

fn checkpoint_steps(path: &Path) -> Vec<u64> {
    let rec = open(path);
    let checkpoints = rec.messages(&[plunge_schemas::topics::CHECKPOINT]).expect("checkpoints");
    checkpoints.iter().map(|m| plunge_schemas::plunge::root_as_checkpoint(&m.data).expect("checkpoint").step()).collect()
}

/// Asserts that the recordings `a` and `b` hold the same messages, naming the first that differs.
fn assert_same_messages(a: &Path, b: &Path, what: &str) {
    let (a, b) = (messages(a), messages(b));
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            x == y,
            "{what}: message {i} differs: {} seq {} at {} ns ({} bytes) vs {} seq {} at {} ns ({} bytes)",
            x.topic, x.sequence, x.log_time_ns, x.data.len(), y.topic, y.sequence, y.log_time_ns, y.data.len()
        );
    }
    assert_eq!(a.len(), b.len(), "{what}: message count");
}

/// Asserts that `resumed` is the run `run` recorded, but for the metadata naming its parent.
fn assert_whole_run(run: &Path, resumed: &Path, step: u64) {
    let what = format!("resumed at step {step}");
    assert_same_messages(run, resumed, &what);
    let (mut ma, mut mb) = (metadata(run), metadata(resumed));
    let continued = mb.get_mut("run").expect("run metadata");
    assert_eq!(continued.remove(CONTINUED_FROM_STEP), Some(step.to_string()), "{what}: names its checkpoint");
    assert_eq!(continued.remove(CONTINUED_FROM_FILE).as_deref(), run.file_name().and_then(|n| n.to_str()), "{what}: names its parent as given");
    // Equal up to the plunge version that wrote them (the same binary here).
    ma.values_mut().chain(mb.values_mut()).for_each(|m| m.retain(|k, _| k != "plunge_version"));
    assert_eq!(ma, mb, "{what}: metadata (scene, run, outcome)");
    let attachment = |p: &Path| open(p).attachment("scene.toml").expect("attachment");
    assert_eq!(attachment(run), attachment(resumed), "{what}: scene.toml");
    assert_eq!(statistics(run), statistics(resumed), "{what}: statistics");
}

fn prepared(name: &str) -> TempDir {
    let dir = TempDir::new(name);
    let scene = small_scene_path();
    run_ok("prepare", plunge_cmd(dir.path()).arg("prepare").arg("--scene").arg(&scene).args(["-o", "bed.mcap"]));
    dir
}

fn run_args<'a>(extra: &[&'a str]) -> Vec<String> {
    let mut args: Vec<String> = vec!["run".into(), "--scene".into(), small_scene_path().display().to_string()];
    args.extend(["--bed", "bed.mcap", "-o", "run.mcap", "-v", "20", "--checkpoint-interval-s", "1e-4"].map(String::from));
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

#[test]
fn a_run_resumed_from_any_checkpoint_is_the_uninterrupted_run_bit_for_bit() {
    let dir = prepared("resume-whole");
    // Contact forces too: the optional channel is continued like the others.
    run_ok("run", plunge_cmd(dir.path()).args(run_args(&["--contact-forces", "true"])));
    let run = dir.join("run.mcap");
    let steps = checkpoint_steps(&run);
    assert!(steps.len() >= 4, "periodic checkpoints before the final one: {steps:?}");
    // Every checkpoint but the final one (where the run ended): the start, the middle, the last.
    for &step in &steps[..steps.len() - 1] {
        let name = format!("resumed-{step}.mcap");
        run_ok("resume", plunge_cmd(dir.path()).args(["resume", "run.mcap", "--step", &step.to_string(), "-o", &name]));
        assert_whole_run(&run, &dir.join(&name), step);
    }
    // The final checkpoint has nothing to continue.
    let out = output("resume at the end", plunge_cmd(dir.path()).args(["resume", "run.mcap", "-o", "end.mcap"]));
    assert_eq!(out.status.code(), Some(1), "{}", describe("resume at the end", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("run.mcap") && stderr.contains("nothing to continue"), "{stderr}");
    assert!(!dir.join("end.mcap").exists());
}

#[test]
fn a_killed_run_resumed_is_the_whole_run_and_one_impact_with_it() {
    let dir = prepared("resume-killed");
    // With sleeping discs: their state crosses the checkpoint too.
    let scene = dir.write("scene.toml", &common::scene_toml(|t| common::set(t, "sleep", "enabled", true)));
    let mut args = run_args(&[]);
    args[2] = scene.display().to_string();
    run_ok("run", plunge_cmd(dir.path()).args(&args));
    let run = dir.join("run.mcap");
    // Cut as a killed writer leaves it: no footer, the last chunks gone.
    let bytes = std::fs::read(&run).expect("run");
    std::fs::write(dir.join("cut.mcap"), &bytes[..bytes.len() / 2]).expect("write");
    let out = run_ok("resume cut", plunge_cmd(dir.path()).args(["resume", "cut.mcap", "--allow-unfinished", "-o", "whole.mcap"]));
    let step = resumed_from_step(&out);
    assert!(step > 0, "resumed after the start");
    assert_eq!(statistics(&run), statistics(&dir.join("whole.mcap")), "the statistics of the uninterrupted run");
    assert_same_messages(&run, &dir.join("whole.mcap"), &format!("resumed at step {step} of the cut file"));
    // A whole run, and the same impact as its parent: plunge-stats counts the two once.
    use plunge_tools::provenance::{content_key, incomplete};
    let whole = metadata(&dir.join("whole.mcap"));
    let stop = plunge_tools::analysis::analyse(&open(&dir.join("whole.mcap"))).expect("analyse").stop_reason;
    assert_eq!(incomplete(&whole, stop), None, "a resumed run is a complete impact");
    assert_eq!(content_key(&whole), content_key(&metadata(&run)), "and the same impact as the run");
    assert!(content_key(&whole).is_some());
}

/// Issue 35: a run stopped by SIGTERM (Slurm's time limit) is finished as interrupted with a
/// checkpoint at the stop; `plunge resume` without options continues it from its last periodic
/// checkpoint to the run's own stop rule, and the whole run it writes is the uninterrupted
/// run bit for bit. `--list` names every checkpoint and why it was written.
#[test]
fn a_run_stopped_by_sigterm_resumes_without_options_to_the_uninterrupted_run() {
    let dir = prepared("resume-sigterm");
    // Long enough to be stopped mid-run (the arrest rule off: it runs to its 0.3 s cap).
    let extra = ["--set", "stop.arrest_window_s=1", "--time-cap-s", "0.3", "--sample-interval-s", "1e-4"];
    let mut whole_args = run_args(&extra);
    whole_args[6] = "whole.mcap".into();
    run_ok("uninterrupted run", plunge_cmd(dir.path()).args(&whole_args));
    let whole = dir.join("whole.mcap");
    let child = plunge_cmd(dir.path()).args(run_args(&extra)).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().expect("spawn");
    // Stopped once it has written a periodic checkpoint after the start.
    let partial_has_checkpoint = || {
        std::fs::read_dir(dir.path()).expect("dir").filter_map(Result::ok).any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("run.mcap.") && name.ends_with(".partial") && e.metadata().is_ok_and(|m| m.len() > 200_000)
        })
    };
    let started = std::time::Instant::now();
    while !partial_has_checkpoint() && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(143), "{}", String::from_utf8_lossy(&out.stderr));
    let stopped = dir.join("run.mcap");
    let outcome = &metadata(&stopped)["outcome"];
    assert_eq!(outcome["stop_reason"], "interrupted");
    let end: u64 = outcome["steps"].parse().expect("steps");
    assert!(checkpoint_steps(&stopped).contains(&end), "a checkpoint at the stop");

    let listed = run_ok("list", plunge_cmd(dir.path()).args(["resume", "--list", "run.mcap"]));
    let listed = String::from_utf8_lossy(&listed.stdout).into_owned();
    assert!(listed.starts_with("step\ttime_s\twritten\n0\t0\tstart\n") && listed.contains("\tperiodic\n"), "{listed}");
    assert!(listed.trim_end().ends_with("end (interrupted)") && listed.contains(&format!("\n{end}\t")), "{listed}");

    let resumed = run_ok("resume", plunge_cmd(dir.path()).args(["resume", "run.mcap", "-o", "resumed.mcap"]));
    let step = resumed_from_step(&resumed);
    assert!(0 < step && step < end, "from the last periodic checkpoint before the stop at {end}: {step}");
    assert_same_messages(&whole, &dir.join("resumed.mcap"), "resumed after SIGTERM");
    assert_eq!(statistics(&whole), statistics(&dir.join("resumed.mcap")), "statistics");
    assert_eq!(metadata(&whole)["outcome"], metadata(&dir.join("resumed.mcap"))["outcome"], "outcome");
}

/// Issue 35: a sweep stopped by SIGTERM mid-job (Slurm's time limit) and run again continues
/// the stopped job from its last checkpoint instead of starting it again, and the run it
/// leaves is the uninterrupted sweep's bit for bit.
#[test]
fn a_sweep_rerun_continues_a_job_stopped_by_sigterm() {
    let dir = TempDir::new("resume-sweep");
    let sweep = dir.write(
        "sweep.toml",
        &format!("scene = {:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1]\n", small_scene_path().display().to_string()),
    );
    let args = |out: &str| -> Vec<String> {
        ["sweep", &sweep.display().to_string(), "--out", out, "--jobs", "1", "--set", "stop.arrest_window_s=1", "--set", "stop.time_cap_s=1"]
            .map(String::from)
            .to_vec()
    };
    run_ok("uninterrupted sweep", plunge_cmd(dir.path()).args(args("whole")));
    let mut child = plunge_cmd(dir.path()).args(args("stopped")).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().expect("spawn");
    let runs = dir.join("stopped").join("runs");
    let growing = || {
        std::fs::read_dir(&runs).is_ok_and(|d| d.filter_map(Result::ok).any(|e| e.file_name().to_string_lossy().ends_with(".partial")))
    };
    let started = std::time::Instant::now();
    while !growing() && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // A second into the job (its 1 s cap takes several): past some of its checkpoints.
    std::thread::sleep(std::time::Duration::from_secs(1));
    assert!(std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().expect("kill").success());
    assert_eq!(child.wait().expect("wait").code(), Some(143), "stopped mid-job");
    let run = "runs/run-seed1-v20mps.mcap";
    assert_eq!(metadata(&dir.join("stopped").join(run))["outcome"]["stop_reason"], "interrupted");
    let again = run_ok("sweep again", plunge_cmd(dir.path()).args(args("stopped")));
    assert!(String::from_utf8_lossy(&again.stderr).contains("continuing"), "{}", describe("sweep again", &again));
    assert_same_messages(&dir.join("whole").join(run), &dir.join("stopped").join(run), "the continued job");
    assert_eq!(metadata(&dir.join("whole").join(run))["outcome"], metadata(&dir.join("stopped").join(run))["outcome"]);
    assert!(!dir.join("stopped").join(format!("{run}.interrupted")).exists(), "the stopped attempt is replaced");
}
