//! The simulator and the offline tools agree: `plunge run`'s summary is `plunge-stats`'s
//! analysis of the same file, and sweeps resume without redoing finished runs.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::topic_counts;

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
    let rec = plunge_format::recording::Recording::open(&dir.join("run.mcap")).expect("open");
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
    // Simulate an interruption: one run never written (its killed writer's cut file left
    // behind, untouched for an hour), one half-written (no summary).
    std::fs::remove_file(&before[0].0).expect("remove");
    let mut cut_name = before[0].0.file_name().expect("name").to_os_string();
    cut_name.push(".4242-0-0badcafe.partial");
    let cut = before[0].0.with_file_name(cut_name);
    let cut_file = std::fs::File::create(&cut).expect("cut file");
    cut_file.set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(3600)).expect("mtime");
    drop(cut_file);
    let half = std::fs::read(&before[1].0).expect("read");
    std::fs::write(&before[1].0, &half[..half.len() / 2]).expect("truncate");
    std::thread::sleep(std::time::Duration::from_millis(20));
    run_ok(&mut sweep_cmd());
    let after = mtimes(&runs);
    assert_eq!(after.len(), 4);
    assert_ne!(after[0].1, before[0].1, "the missing run was redone");
    assert_ne!(after[1].1, before[1].1, "the half-written run was redone");
    assert_eq!(after[2..], before[2..], "finished runs were not redone");
    assert!(!cut.exists(), "the redone run's whole recording supersedes the old cut file");
    // Every run is finished and analysable.
    for (path, _) in &after {
        let rec = plunge_format::recording::Recording::open(path).expect("open");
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
    let names: Vec<String> = std::fs::read_dir(dir.join("out/runs"))
        .expect("runs")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.iter().filter(|n| n.ends_with(".mcap")).count(), 1, "the valid job still ran: {names:?}");
    assert!(names.iter().any(|n| n.ends_with(".mcap.failed")), "the failed job left its error: {names:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn status_reports_a_failed_task_and_only_missing_arrays_list_just_the_tasks_to_redo() {
    let dir = temp_dir("sweep-status");
    let out = dir.join("out");
    let sweep = fixture("sweeps/small.toml");
    // Scripts only (no Slurm needed): the manifest and both arrays.
    let stdout = run_ok(plunge().arg("sweep").arg(&sweep).arg("--out").arg(&out).args(["--slurm", "--partition", "p1"]));
    assert!(stdout.contains("sbatch --dependency=afterok:"), "{stdout}");
    let beds = std::fs::read_to_string(out.join("slurm/beds.sbatch")).expect("beds script");
    assert!(beds.contains("#SBATCH --array=0-1\n") && beds.contains("--bed-task \"$SLURM_ARRAY_TASK_ID\""), "{beds}");
    assert!(beds.contains("#SBATCH --partition=p1\n"), "{beds}");
    let impacts = std::fs::read_to_string(out.join("slurm/impacts.sbatch")).expect("impacts script");
    assert!(impacts.contains("#SBATCH --array=0-3\n") && impacts.contains("--task \"$SLURM_ARRAY_TASK_ID\""), "{impacts}");
    // A time limit reaches plunge as SIGTERM in time to finish the recording as interrupted,
    // and a requeued task continues it (plunge exec'd: it is the batch shell).
    assert!(impacts.contains("#SBATCH --signal=B:TERM@120\n#SBATCH --requeue\n") && impacts.contains("\nexec "), "{impacts}");
    // Break task 2 in the manifest (a negative speed), then run every task as a batch array would.
    let manifest_path = out.join("manifest.jsonl");
    let manifest = std::fs::read_to_string(&manifest_path).expect("manifest");
    let line = manifest.lines().nth(2).expect("line 2").to_string();
    let broken = line.replace("\"impact_speed_m_per_s\":", "\"impact_speed_m_per_s\":-");
    assert_ne!(broken, line);
    std::fs::write(&manifest_path, manifest.replace(&line, &broken)).expect("edit manifest");
    let task = |k: usize| plunge().arg("sweep").arg("--out").arg(&out).args(["--task", &k.to_string()]).output().expect("spawn");
    for k in [0, 1, 3] {
        assert!(task(k).status.success(), "task {k}");
    }
    let failed = task(2);
    assert!(!failed.status.success(), "a task with a bad line fails with its exit status");
    let status = |dir: &Path| plunge().arg("sweep").arg("--out").arg(dir).arg("--status").output().expect("spawn");
    let report = status(&out);
    assert!(!report.status.success(), "an incomplete sweep is a failed --status");
    let text = String::from_utf8_lossy(&report.stdout);
    assert!(text.contains("4 runs: 3 done, 1 failed, 0 missing; beds: 2 of 2 prepared"), "{text}");
    assert!(text.contains("failed: task 2") && text.contains("projectile.impact_speed_m_per_s"), "{text}");
    // Only the failed task is left to submit; the beds are done, so there is no bed array.
    run_ok(plunge().arg("sweep").arg("--out").arg(&out).args(["--slurm", "--only-missing"]));
    let impacts = std::fs::read_to_string(out.join("slurm/impacts.sbatch")).expect("impacts script");
    assert!(impacts.contains("#SBATCH --array=2\n"), "{impacts}");
    assert!(!out.join("slurm/beds.sbatch").exists(), "no stale bed array");
    // Mended, the task completes and the sweep is complete.
    std::fs::write(&manifest_path, manifest).expect("mend manifest");
    assert!(task(2).status.success());
    let report = status(&out);
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stdout));
    assert!(!out.join("runs").read_dir().expect("runs").any(|e| e.expect("entry").path().extension().is_some_and(|x| x == "failed")));
    std::fs::remove_dir_all(&dir).ok();
}

/// A slice says what it is, so `plunge-stats` keeps it out of ensembles; a copy of a run and
/// the run resumed (a whole run) are the same impact as the run.
#[test]
fn sliced_recordings_are_not_complete_impacts_and_a_copy_or_a_resumed_run_is_a_duplicate() {
    use plunge_tools::analysis::analyse;
    use plunge_tools::provenance::{content_key, incomplete};
    use plunge_format::recording::Recording;
    let dir = temp_dir("provenance");
    let scene = fixture("scenes/small.toml");
    run_ok(plunge().arg("run").arg("--scene").arg(&scene).arg("--out-dir").arg(&dir).args([
        "-o",
        "run.mcap",
        "--time-cap-s",
        "6e-4",
        "--checkpoint-interval-s",
        "2e-4",
    ]));
    let run = dir.join("run.mcap");
    // Resume from the first checkpoint after the start.
    let first_checkpoint = {
        let rec = Recording::open(&run).expect("open");
        let messages = rec.messages(&[plunge_schemas::topics::CHECKPOINT]).expect("checkpoints");
        let steps = messages.iter().map(|m| plunge_schemas::plunge::root_as_checkpoint(&m.data).expect("checkpoint").step());
        steps.into_iter().find(|s| *s > 0).expect("a checkpoint after the start")
    };
    run_ok(plunge().arg("resume").arg(&run).arg("-o").arg(dir.join("resumed.mcap")).args(["--step", &first_checkpoint.to_string()]));
    let bytes = std::fs::read(&run).expect("run");
    let mut sliced = std::fs::File::create(dir.join("sliced.mcap")).expect("create");
    plunge_tools::slice::slice(&bytes, &plunge_tools::slice::SliceOptions::default(), &mut sliced).expect("slice");
    drop(sliced);
    std::fs::copy(&run, dir.join("copy.mcap")).expect("copy");

    let what = |name: &str| {
        let rec = Recording::open(&dir.join(name)).expect("open");
        let metadata = rec.metadata().expect("metadata");
        (incomplete(&metadata, analyse(&rec).expect("analyse").stop_reason), content_key(&metadata))
    };
    let (run_reason, run_key) = what("run.mcap");
    assert_eq!(run_reason, None, "the run is complete");
    let (resumed, resumed_key) = what("resumed.mcap");
    assert_eq!(resumed, None, "a resumed run is a whole run");
    assert_eq!(resumed_key, run_key, "and the same impact as the run");
    assert!(what("sliced.mcap").0.expect("sliced is partial").starts_with("sliced"));
    let (copy_reason, copy_key) = what("copy.mcap");
    assert_eq!((copy_reason, copy_key.is_some()), (None, true));
    assert_eq!(copy_key, run_key, "a copy is the same impact");
    // Resumed from step 0 too, on the run's own bed.
    run_ok(plunge().arg("resume").arg(&run).arg("-o").arg(dir.join("again.mcap")).args(["--step", "0"]));
    let bed_of = |name: &str| {
        let metadata = Recording::open(&dir.join(name)).expect("open").metadata().expect("metadata");
        metadata["run"].get("bed_file").cloned()
    };
    assert_eq!(bed_of("again.mcap"), bed_of("run.mcap"), "its bed is the run's bed, not the run");
    let (again_reason, again_key) = what("again.mcap");
    assert_eq!(again_reason, None, "a resume from step 0 is a whole run");
    assert_eq!(again_key, run_key, "and the same impact as the run");
    std::fs::remove_dir_all(&dir).ok();
}

/// The topics of a recording with their message counts.
#[test]
fn a_sweep_recording_for_analysis_gives_the_statistics_of_the_full_recording() {
    let dir = temp_dir("sweep-recording");
    let stats_of = |recording: &str| {
        let sweep = dir.join(format!("{recording}.toml"));
        let small = std::fs::read_to_string(fixture("sweeps/small.toml")).expect("small sweep");
        let small = small.replace("scene = \"../scenes/small.toml\"", &format!("scene = {:?}", fixture("scenes/small.toml")));
        std::fs::write(&sweep, format!("{small}\nrecording = \"{recording}\"\n")).expect("sweep file");
        let out = dir.join(recording);
        run_ok(plunge().arg("sweep").arg(&sweep).arg("--out").arg(&out).args(["--jobs", "2"]));
        let mut runs: Vec<PathBuf> = std::fs::read_dir(out.join("runs")).expect("runs").map(|e| e.expect("entry").path()).collect();
        runs.sort();
        let stats: Vec<serde_json::Value> = runs
            .iter()
            .map(|path| {
                let rec = plunge_format::recording::Recording::open(path).expect("open");
                let mut stats = serde_json::to_value(plunge_tools::analysis::analyse(&rec).expect("analyse")).expect("json");
                // The one field that names the file (in another folder).
                stats.as_object_mut().expect("an object").remove("file");
                stats
            })
            .collect();
        (stats, runs)
    };
    let (full, full_runs) = stats_of("full");
    let (analysis, analysis_runs) = stats_of("analysis");
    assert_eq!(full.len(), 4, "2 speeds × 2 seeds");
    assert!(full.iter().all(|s| s["max_depth_m"].as_f64().expect("depth") > 0.0), "real analyses: {full:?}");
    assert_eq!(analysis, full, "the analysis of each run from its analysis recording");
    for (a, f) in analysis_runs.iter().zip(&full_runs) {
        let (a_topics, f_topics) = (topic_counts(a), topic_counts(f));
        for topic in ["/particles/state", "/particles/scene"] {
            assert_eq!(a_topics[topic], 2, "{}: {topic} at the start and the end only", a.display());
            assert!(f_topics[topic] > 2, "{}: {topic}", f.display());
        }
        assert_eq!(a_topics["/contacts"], 0, "{}: no contact events", a.display());
        for topic in ["/projectile/state", "/energy", "/checkpoint"] {
            assert_eq!(a_topics[topic], f_topics[topic], "{}: {topic} as in the full recording", a.display());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A sweep's run is done only when its recording is of the job: after the scene file the sweep
/// names changes, `--status` reports the runs as stale and a rerun redoes them.
#[test]
fn a_sweep_redoes_runs_whose_scene_changed() {
    let dir = temp_dir("sweep-stale");
    let scene = std::fs::read_to_string(fixture("scenes/small.toml")).expect("small scene");
    std::fs::write(dir.join("scene.toml"), &scene).expect("scene");
    std::fs::write(dir.join("sweep.toml"), "scene = \"scene.toml\"\nimpact_speeds_m_per_s = [30]\nseeds = [1]\n").expect("sweep");
    let out = dir.join("out");
    let sweep = |extra: &[&str]| {
        let mut c = plunge();
        c.arg("sweep").arg(dir.join("sweep.toml")).arg("--out").arg(&out).args(extra);
        c.output().expect("spawn")
    };
    assert!(sweep(&[]).status.success());
    assert!(sweep(&["--status"]).status.success(), "done");
    let runs = out.join("runs");
    let before = mtimes(&runs);
    // Another time cap: the recording is of another job now.
    std::fs::write(dir.join("scene.toml"), scene.replace("time_cap_s = 0.002", "time_cap_s = 0.0015")).expect("edit");
    let status = sweep(&["--status"]);
    let text = format!("{}{}", String::from_utf8_lossy(&status.stdout), String::from_utf8_lossy(&status.stderr));
    assert!(!status.status.success() && text.contains("stale") && text.contains("stop.time_cap_s"), "{text}");
    std::thread::sleep(std::time::Duration::from_millis(20));
    assert!(sweep(&[]).status.success());
    assert_ne!(mtimes(&runs)[0].1, before[0].1, "the stale run was redone");
    assert!(sweep(&["--status"]).status.success(), "done again");
    std::fs::remove_dir_all(&dir).ok();
}

/// One physical impact is one impact whatever its bed file's bytes: a run that prepared its
/// bed, and a run on that seed's bed file re-prepared by another run (whose metadata names
/// another speed, so its bytes differ), are the same impact to plunge-stats. A sliced bed is
/// refused.
#[test]
fn the_same_impact_on_the_same_bed_is_counted_once() {
    let dir = temp_dir("same-impact");
    let scene = fixture("scenes/small.toml");
    let run = |args: &[&str]| run_ok(plunge().current_dir(&dir).arg("run").arg("--scene").arg(&scene).args(args));
    run(&["-v", "20", "-o", "a.mcap"]);
    let first_bed = std::fs::read(dir.join("bed-seed1.mcap")).expect("bed");
    run(&["-v", "35", "-o", "c.mcap"]);
    assert_ne!(std::fs::read(dir.join("bed-seed1.mcap")).expect("bed"), first_bed, "the bed file was rewritten with other bytes");
    run(&["--bed", "bed-seed1.mcap", "-v", "20", "-o", "d.mcap"]);
    let metadata = |name: &str| plunge_format::recording::Recording::open(&dir.join(name)).expect("open").metadata().expect("metadata");
    let (a, d) = (metadata("a.mcap"), metadata("d.mcap"));
    assert_ne!(a["run"]["bed_sha256"], d["run"]["bed_sha256"], "other bed files");
    assert_eq!(a["run"]["bed_content_sha256"], d["run"]["bed_content_sha256"], "one bed");
    // plunge-stats counts recordings of one content key once.
    let key = |m: &plunge_tools::provenance::Metadata| plunge_tools::provenance::content_key(m).expect("a key");
    assert_eq!(key(&a), key(&d));
    assert_ne!(key(&a), key(&metadata("c.mcap")));
    // A slice of the bed is not a bed.
    let bytes = std::fs::read(dir.join("bed-seed1.mcap")).expect("bed");
    let mut sliced = std::io::Cursor::new(Vec::new());
    plunge_tools::slice::slice(&bytes, &plunge_tools::slice::SliceOptions::default(), &mut sliced).expect("slice");
    std::fs::write(dir.join("sliced.mcap"), sliced.into_inner()).expect("write");
    let refused = plunge().current_dir(&dir).arg("run").arg("--scene").arg(&scene).args(["--bed", "sliced.mcap", "-o", "e.mcap"]).output().expect("spawn");
    assert!(!refused.status.success() && String::from_utf8_lossy(&refused.stderr).contains("slice"), "{}", String::from_utf8_lossy(&refused.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

/// `plunge-stats --compare`'s grouping and exponent difference on two real experiments of the
/// small scene: as it is (A) and with a projectile twice as dense (B), each at 10, 15 and 20 m/s
/// with a 4 ms cap (every run arrests: B bottoms out at 40 m/s in this 6 mm bed, and one of its
/// 10 m/s runs is still sinking at the scene's 2 ms cap, cells that are bounds, not fitted) on
/// the beds of seeds 1–3 (the same bed files: the projectile is not in the preparation).
/// The experiments are found from the recordings' scenes alone and labelled by the one key in
/// which they differ; their beds pair by seed; the difference is that of the two groups' fits.
#[test]
fn compare_finds_two_real_experiments_and_pairs_their_beds() {
    use plunge_tools::stats::{exponent_difference, group_stats, FitOptions, Resampling};
    let dir = temp_dir("compare");
    let dense = dir.join("dense.toml");
    std::fs::write(&dense, common::scene_toml(|t| common::set(t, "projectile", "density_kg_per_m3", 5000.0))).expect("scene");
    let mut files = Vec::new();
    for (name, scene) in [("a", fixture("scenes/small.toml")), ("b", dense)] {
        for seed in [1, 2, 3] {
            for v in [10, 15, 20] {
                let out = format!("{name}-seed{seed}-v{v}.mcap");
                let bed = dir.join(format!("bed-seed{seed}.mcap"));
                let mut cmd = plunge();
                cmd.current_dir(&dir).arg("run").arg("--scene").arg(&scene).args(["--seed", &seed.to_string(), "-v", &v.to_string(), "--time-cap-s", "4e-3", "-o", &out]);
                if bed.exists() {
                    cmd.arg("--bed").arg(&bed);
                }
                run_ok(&mut cmd);
                files.push(dir.join(out));
            }
        }
    }
    let recordings: Vec<_> = files.iter().map(|f| plunge_format::recording::Recording::open(f).expect("open")).collect();
    let metadata: Vec<_> = recordings.iter().map(|r| r.metadata().expect("metadata")).collect();
    let runs: Vec<_> = recordings.iter().map(|r| plunge_tools::analysis::analyse(r).expect("analyse")).collect();
    let experiments = plunge_tools::compare::experiments(&metadata);
    assert_eq!(experiments.len(), 2, "{experiments:?}");
    assert_eq!(experiments[0].runs, (0..9).collect::<Vec<_>>());
    assert_eq!(experiments[1].runs, (9..18).collect::<Vec<_>>());
    for (e, value) in experiments.iter().zip(["2500.0", "5000.0"]) {
        let differs: Vec<(&str, &str)> = e.differs_in.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        assert_eq!(differs, [("projectile.density_kg_per_m3", value)], "{} (its mass follows: not a difference of its own)", e.name);
    }
    assert_eq!(runs[0].bed, runs[9].bed, "one bed for seed 1 in both experiments");
    let group = |k: usize| experiments[k].runs.iter().map(|&i| &runs[i]).collect::<Vec<_>>();
    let options = FitOptions::default();
    let exponent = |k: usize| group_stats(&experiments[k].name, &group(k), &options).fit.expect("a fit").exponent;
    let d = exponent_difference(&group(0), &group(1), &options).expect("both fitted");
    assert_eq!((d.resampling, d.beds), (Resampling::PairedBySeed, (3, 3)));
    assert!((d.difference - (exponent(1) - exponent(0))).abs() < 1e-12, "{d:?}");
    let ci = d.ci95.expect("a CI over three beds");
    assert!(ci.low < ci.high, "three different beds give a spread: {ci:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 35: `plunge-replay --at-s` answers only with a frame the time belongs to. A sweep's
/// run records frames at its start and end only: a time between is refused naming both frames
/// (it answered with one of them, exit 0), `--nearest` takes the nearer; a time beyond the end
/// is refused; a time inside a run recorded every 10 µs is answered as before.
#[test]
fn at_s_is_answered_only_by_a_frame_within_the_recordings_frame_interval() {
    let dir = temp_dir("at-s");
    let scene = fixture("scenes/small.toml");
    let replay = PathBuf::from(env!("CARGO_BIN_EXE_plunge")).with_file_name("plunge-replay");
    let at = |run: &str, t: &str, nearest: bool| {
        let mut cmd = Command::new(&replay);
        cmd.arg(dir.join(run)).args(["--at-s", t]);
        if nearest {
            cmd.arg("--nearest");
        }
        cmd.output().expect("plunge-replay")
    };
    // A sweep-style recording: `recording = "analysis"` records no frames between start and end.
    let sweep = dir.join("sweep.toml");
    std::fs::write(&sweep, format!("scene = {:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1]\n", scene.display().to_string())).expect("sweep file");
    run_ok(plunge().arg("sweep").arg(&sweep).arg("--out").arg(dir.join("sweep")).args(["--jobs", "1"]));
    let swept = "sweep/runs/run-seed1-v20mps.mcap";
    let refused = at(swept, "3e-4", false);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("frames on either side are at 0 s (step 0)") && refused.stdout.is_empty(), "{stderr}");
    let nearest = at(swept, "3e-4", true);
    assert!(nearest.status.success() && String::from_utf8_lossy(&nearest.stderr).contains("frame at t = 0 s"), "{nearest:?}");
    assert!(at(swept, "0", false).status.success(), "the start frame itself");
    // A run with frames every 10 µs: any time inside, not beyond.
    run_ok(plunge().arg("run").arg("--scene").arg(&scene).arg("--out-dir").arg(&dir).args(["-o", "full.mcap", "--time-cap-s", "3e-4"]));
    assert!(at("full.mcap", "1.234e-4", false).status.success());
    let beyond = at("full.mcap", "5", false);
    assert_eq!(beyond.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&beyond.stderr).contains("beyond the recording"), "{beyond:?}");
    std::fs::remove_dir_all(&dir).ok();
}
