//! Nothing lost, nothing silently wrong (issue 13): no output may replace an input, two
//! writers of one path never mix, a stop signal during settling finishes the file, a bed
//! recording that is not a settled bed is refused, and absurd input (far-off or absurdly
//! fast discs, three-component gravity, steps beyond patience, motions beyond the step) is
//! refused or stopped with a message naming its cause.

mod common;

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{describe, output, plunge_cmd, resumed_from_step, run_ok, scene_toml, set, TempDir};

/// The small scene, written as `scene.toml`, and its bed prepared as `bed.mcap`.
fn scene_and_bed(name: &str) -> TempDir {
    let dir = TempDir::new(name);
    dir.write("scene.toml", &scene_toml(|_| {}));
    run_ok("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]));
    dir
}

/// Asserts that a command failed with exit status 1 and that its stderr names every one of `words`.
fn refused(what: &str, out: &Output, words: &[&str]) {
    assert_eq!(out.status.code(), Some(1), "{}", describe(what, out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    for w in words {
        assert!(stderr.contains(w), "{what}: stderr does not name `{w}`:\n{}", describe(what, out));
    }
}

fn run_args<'a>(bed: &'a str, output: &'a str) -> Vec<&'a str> {
    vec!["run", "--scene", "scene.toml", "--bed", bed, "--out-dir", ".", "-o", output]
}

/// A bed is written as `.mcap` or `.csv`: another name (a recording as `bed.txt`) is refused
/// before any work, and nothing is written.
#[test]
fn a_bed_output_named_neither_mcap_nor_csv_is_refused() {
    let dir = TempDir::new("bed-extension");
    dir.write("scene.toml", &scene_toml(|_| {}));
    for name in ["bed.txt", "bed", "bed.MCAP.gz"] {
        let out = output("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", name]));
        refused(&format!("prepare -o {name}"), &out, &[name, ".mcap", ".csv"]);
        assert!(!dir.join(name).exists() && plunge_format::output::PartialFile::leftovers(&dir.join(name)).is_empty(), "{name} written");
    }
    run_ok("prepare -o BED.MCAP", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "BED.MCAP"]));
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = scene_and_bed("same-file");
    let bed_before = std::fs::read(dir.join("bed.mcap")).expect("bed");
    let out = output("run -o bed", plunge_cmd(dir.path()).args(run_args("bed.mcap", "bed.mcap")));
    refused("run --bed bed.mcap -o bed.mcap", &out, &["bed.mcap", "same file"]);
    // The same file through another spelling (`sub/../bed.mcap`) and through a hard link.
    std::fs::create_dir_all(dir.join("sub")).expect("mkdir");
    let out = output("run -o ../bed", plunge_cmd(dir.path()).args(run_args("bed.mcap", "sub/../bed.mcap")));
    refused("run -o sub/../bed.mcap", &out, &["same file"]);
    std::fs::hard_link(dir.join("bed.mcap"), dir.join("link.mcap")).expect("hard link");
    let out = output("run -o link", plunge_cmd(dir.path()).args(run_args("bed.mcap", "link.mcap")));
    refused("run -o a hard link of the bed", &out, &["same file"]);
    assert_eq!(std::fs::read(dir.join("bed.mcap")).expect("bed"), bed_before, "the bed is untouched");

    // A CSV bed.
    run_ok("prepare csv", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.csv"]));
    let csv_before = std::fs::read(dir.join("bed.csv")).expect("csv");
    let out = output("run -o bed.csv", plunge_cmd(dir.path()).args(run_args("bed.csv", "bed.csv")));
    refused("run --bed bed.csv -o bed.csv", &out, &["same file"]);
    assert_eq!(std::fs::read(dir.join("bed.csv")).expect("csv"), csv_before, "the CSV bed is untouched");

    // Without --bed, the output may not be where the bed is prepared.
    let out = output("run -o bed-seed1", plunge_cmd(dir.path()).args(["run", "--scene", "scene.toml", "-o", "bed-seed1.mcap"]));
    refused("run -o bed-seed1.mcap without --bed", &out, &["bed-seed1.mcap", "where the bed is prepared"]);

    // resume R -o R.
    let mut run = run_args("bed.mcap", "run.mcap");
    run.extend(["--time-cap-s", "1e-4"]);
    run_ok("run", plunge_cmd(dir.path()).args(&run));
    let run_before = std::fs::read(dir.join("run.mcap")).expect("run");
    let out = output("resume -o same", plunge_cmd(dir.path()).args(["resume", "run.mcap", "-o", "./run.mcap"]));
    refused("resume run.mcap -o ./run.mcap", &out, &["run.mcap", "same file"]);
    assert_eq!(std::fs::read(dir.join("run.mcap")).expect("run"), run_before, "the recording is untouched");
}

#[test]
fn two_runs_onto_one_path_leave_one_whole_recording() {
    let dir = scene_and_bed("two-writers");
    let start = || {
        let mut args = run_args("bed.mcap", "same.mcap");
        args.extend(["--time-cap-s", "3e-4", "--json"]);
        plunge_cmd(dir.path()).args(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("start run")
    };
    let (a, b) = (start(), start());
    for child in [a, b] {
        let out = child.wait_with_output().expect("wait");
        assert!(out.status.success(), "{}", describe("concurrent run", &out));
    }
    // Each writer wrote its own temporary file; the one renamed last is whole and finished.
    let recording = plunge_format::recording::Recording::open(&dir.join("same.mcap")).expect("readable");
    assert!(recording.is_finished(), "the recording has its summary");
    assert!(recording.metadata().expect("metadata").contains_key("outcome"), "and its outcome");
    assert!(plunge_format::output::PartialFile::leftovers(&dir.join("same.mcap")).is_empty(), "no temporary file is left");
}

#[test]
fn a_sweep_with_a_repeated_value_is_refused() {
    let dir = TempDir::new("sweep-duplicates");
    dir.write("scene.toml", &scene_toml(|_| {}));
    for (field, list) in [
        ("seeds", "seeds = [1, 1]\nimpact_speeds_m_per_s = [5.0]"),
        ("impact_speeds_m_per_s", "seeds = [1]\nimpact_speeds_m_per_s = [5.0, 7.0, 5.0]"),
        ("projectile_diameters_m", "seeds = [1]\nimpact_speeds_m_per_s = [5.0]\nprojectile_diameters_m = [0.002, 0.002]"),
    ] {
        dir.write("sweep.toml", &format!("scene = \"scene.toml\"\n{list}\n"));
        let out = output("sweep", plunge_cmd(dir.path()).args(["sweep", "sweep.toml", "--out", "out"]));
        refused(&format!("sweep with a repeated {field}"), &out, &[field, "listed twice"]);
    }
    assert!(!dir.join("out/runs").exists(), "nothing ran");
}

#[test]
fn sigint_during_settling_stops_promptly_and_the_file_is_no_bed() {
    let dir = TempDir::new("sigint-settle");
    // A bed that cannot settle for a long time: a threshold no real bed reaches.
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            set(t, "settle", "kinetic_energy_per_disc_j", 1e-300);
            set(t, "settle", "max_time_s", 50.0);
        }),
    );
    let mut child = plunge_cmd(dir.path())
        .args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start prepare");
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().expect("try_wait").is_none(), "prepare ended before the signal");
    let clock = Instant::now();
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("wait");
    let stopped_in = clock.elapsed();
    assert_eq!(out.status.code(), Some(130), "{}", describe("prepare after SIGINT", &out));
    assert!(stopped_in < Duration::from_secs(5), "prepare took {stopped_in:?} to stop after SIGINT");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("before the bed settled") && stderr.contains("kept as"), "{}", describe("prepare", &out));
    // The recording is finished (nothing recorded is lost), says it is no bed, and keeps its
    // temporary name, so that it never replaces a bed.
    assert!(!dir.join("bed.mcap").exists(), "no bed under the bed's name");
    let kept = plunge_format::output::PartialFile::leftovers(&dir.join("bed.mcap")).pop().expect("the kept recording");
    let recording = plunge_format::recording::Recording::open(&kept).expect("readable");
    assert!(recording.is_finished(), "the stopped preparation's recording has its summary");
    std::fs::rename(&kept, dir.join("stopped.mcap")).expect("rename");
    let out = output("run on it", plunge_cmd(dir.path()).args(run_args("stopped.mcap", "run.mcap")));
    refused("run on an interrupted preparation", &out, &["stopped.mcap", "not a settled bed", "interrupted"]);
}

#[test]
fn a_bed_recording_cut_short_or_without_its_settled_state_is_refused() {
    let dir = scene_and_bed("cut-bed");
    let bytes = std::fs::read(dir.join("bed.mcap")).expect("bed");
    // Cut between the pour and the settled checkpoint: no summary.
    std::fs::write(dir.join("cut.mcap"), &bytes[..bytes.len() / 2]).expect("write");
    let out = output("run on a cut bed", plunge_cmd(dir.path()).args(run_args("cut.mcap", "run.mcap")));
    refused("run on a cut bed", &out, &["cut.mcap", "not a settled bed", "not finished"]);
    // The cut file recovered by plunge-slice: finished, but its last checkpoint is the pour's.
    let mut recovered = std::io::Cursor::new(Vec::new());
    let options = plunge_tools::slice::SliceOptions { recover: true, ..Default::default() };
    plunge_tools::slice::slice(&bytes[..bytes.len() / 2], &options, &mut recovered).expect("recover");
    std::fs::write(dir.join("recovered.mcap"), recovered.into_inner()).expect("write");
    let out = output("run on a recovered bed", plunge_cmd(dir.path()).args(run_args("recovered.mcap", "run.mcap")));
    refused("run on a recovered bed", &out, &["recovered.mcap", "not a settled bed"]);
    assert!(!dir.join("run.mcap").exists(), "nothing was run");
}

#[test]
fn absurd_bed_csv_discs_are_refused_naming_the_line() {
    let dir = scene_and_bed("absurd-csv");
    run_ok("prepare csv", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.csv"]));
    let text = std::fs::read_to_string(dir.join("bed.csv")).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    // Line 3 of the file (the second disc), with one field replaced.
    let with = |column: usize, value: &str| {
        let mut fields: Vec<String> = lines[2].split(',').map(str::to_string).collect();
        fields[column] = value.to_string();
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        out[2] = fields.join(",");
        out.join("\n") + "\n"
    };
    for (what, column, value, words) in [
        ("far above the box", 1, "1e6", &["line 3", "outside the box"][..]),
        ("at y = 1e19", 1, "1e19", &["line 3", "outside the box"][..]),
        ("left of the box", 0, "-0.5", &["line 3", "outside the box"][..]),
        ("at vy = 1e20", 4, "1e20", &["line 3", "speed", "more than its radius"][..]),
        ("spinning at 1e12 rad/s", 5, "1e12", &["line 3", "rim speed", "more than its radius"][..]),
    ] {
        dir.write("broken.csv", &with(column, value));
        let out = output(what, plunge_cmd(dir.path()).args(run_args("broken.csv", "run.mcap")));
        refused(&format!("a disc {what}"), &out, words);
        assert_ne!(out.status.code(), Some(101), "no panic");
    }
}

#[test]
fn absurd_scenes_are_refused_naming_the_field() {
    let dir = TempDir::new("absurd-scenes");
    for (what, edit, words) in [
        ("three gravity components", ("gravity", "acceleration_m_per_s2", toml::Value::from(vec![0.0, -9.81, 1.0])), &["gravity.acceleration_m_per_s2", "3 components"][..]),
        ("dt = 1e-300 s", ("time", "dt_s", toml::Value::from(1e-300)), &["stop.time_cap_s", "steps"][..]),
        ("N = 1e12", ("time", "steps_per_contact", toml::Value::from(1e12)), &["stop.time_cap_s", "steps"][..]),
        ("1e5 m/s", ("projectile", "impact_speed_m_per_s", toml::Value::from(1e5)), &["projectile.impact_speed_m_per_s", "more than its radius"][..]),
        ("a pour 1e-6 dense", ("settle", "pour_packing_fraction", toml::Value::from(1e-6)), &["settle.pour_packing_fraction", "could never settle"][..]),
        ("a bed density of 1e-300", ("bed", "density_kg_per_m3", toml::Value::from(1e-300)), &["bed.density_kg_per_m3", "disc mass"][..]),
    ] {
        let (table, key, value) = edit;
        dir.write("scene.toml", &scene_toml(|t| set(t, table, key, value)));
        let out = output(what, plunge_cmd(dir.path()).args(["scene", "--scene", "scene.toml"]));
        refused(&format!("a scene with {what}"), &out, words);
    }
}

#[test]
fn a_wide_box_costs_no_pour_grid_memory() {
    // A 1 km box, the widest accepted (10⁶ diameters): the pour's cell grid is sparse (it was
    // 710 MB dense at 1e4 m).
    let dir = TempDir::new("wide-box");
    dir.write("scene.toml", &scene_toml(|t| set(t, "box", "width_m", 1e3)));
    let out = run_ok("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]));
    assert!(out.status.success());
}

#[test]
fn huge_gravity_stops_with_the_disc_that_left_the_box() {
    // Gravity 1e11 × g's: discs are flung through the floor within a few steps.
    let dir = TempDir::new("huge-gravity");
    dir.write(
        "scene.toml",
        &scene_toml(|t| {
            set(t, "gravity", "acceleration_m_per_s2", toml::Value::from(vec![0.0, -1e12]));
            set(t, "settle", "max_time_s", 1e-3);
            set(t, "settle", "quiet_time_s", 1e-4);
        }),
    );
    let out = output("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]));
    refused("settling under 1e12 m/s² gravity", &out, &["disc", "step"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("is wholly beyond the bottom wall") || stderr.contains("more than its radius"),
        "{}",
        describe("huge gravity", &out)
    );
}

#[test]
fn an_unfinished_recording_resumes_only_when_asked() {
    let dir = scene_and_bed("resume-unfinished");
    let mut run = run_args("bed.mcap", "run.mcap");
    run.extend(["--time-cap-s", "3e-4", "--checkpoint-interval-s", "5e-5"]);
    run_ok("run", plunge_cmd(dir.path()).args(&run));
    // Cut as a killed writer leaves it: no footer, the last chunks gone.
    let bytes = std::fs::read(dir.join("run.mcap")).expect("run");
    std::fs::write(dir.join("cut.mcap"), &bytes[..bytes.len() * 3 / 5]).expect("write");
    let out = output("resume cut", plunge_cmd(dir.path()).args(["resume", "cut.mcap", "-o", "resumed.mcap"]));
    refused("resume of an unfinished recording", &out, &["cut.mcap", "not finished", "--allow-unfinished"]);
    let out = run_ok(
        "resume cut --allow-unfinished",
        plunge_cmd(dir.path()).args(["resume", "cut.mcap", "--allow-unfinished", "-o", "resumed.mcap", "--json"]),
    );
    let step = resumed_from_step(&out);
    assert!(step > 0, "resumed from a checkpoint after the start, before the cut ({step})");
    let resumed = plunge_format::recording::Recording::open(&dir.join("resumed.mcap")).expect("the continuation is whole");
    assert!(resumed.is_finished());
}

#[test]
fn a_bed_without_gravity_is_refused_for_what_it_is() {
    let dir = TempDir::new("zero-gravity");
    dir.write("scene.toml", &scene_toml(|t| set(t, "gravity", "acceleration_m_per_s2", toml::Value::from(vec![0.0, 0.0]))));
    let out = output("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]));
    refused("settling without gravity", &out, &["gravity.acceleration_m_per_s2", "must point down"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("kinetic energy per disc"), "{}", describe("prepare", &out));
}

#[test]
fn an_absurd_thread_count_is_refused() {
    let dir = TempDir::new("threads");
    let out = output("--threads 100000", plunge_cmd(dir.path()).args(["--threads", "100000", "scene"]));
    assert_eq!(out.status.code(), Some(2), "{}", describe("--threads 100000", &out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threads 100000"), "{}", describe("--threads", &out));
}

/// A run's seed is its bed's (another `--seed` would pseudo-replicate one packing), and a
/// bed poured for another scene is refused, naming the first value that differs.
#[test]
fn a_run_takes_its_beds_seed_and_refuses_another_scenes_bed() {
    let dir = TempDir::new("bed-seed");
    dir.write("scene.toml", &scene_toml(|_| {}));
    run_ok("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "--seed", "3", "-o", "bed.mcap"]));
    // Without --seed the run is seed 3, as its default file name and metadata say.
    let mut args = vec!["run", "--scene", "scene.toml", "--bed", "bed.mcap", "--out-dir", ".", "--time-cap-s", "2e-4"];
    run_ok("run on the seed-3 bed", plunge_cmd(dir.path()).args(&args));
    let run = plunge_format::recording::Recording::open(&dir.join("run-seed3-v35mps.mcap")).expect("the run is named by the bed's seed");
    assert_eq!(run.metadata().expect("metadata")["run"]["seed"], "3");
    // Another seed for the same packing is refused.
    args.extend(["--seed", "7", "-o", "seed7.mcap"]);
    let out = output("run --seed 7", plunge_cmd(dir.path()).args(&args));
    refused("run --seed 7 on a seed-3 bed", &out, &["--seed 7", "bed.mcap", "seed 3"]);
    assert!(!dir.join("seed7.mcap").exists());
    // The paper scene (2050 discs in a 50 mm box) on the small scene's bed (60 in 10 mm).
    let out = output("paper on small bed", plunge_cmd(dir.path()).args(["run", "--bed", "bed.mcap", "--out-dir", ".", "-o", "paper.mcap"]));
    refused("the paper scene on the small scene's bed", &out, &["bed.mcap", "not this scene's bed", "bed.count", "60", "2050"]);
    // A bed of another preparation is taken with its preparation: tests/bed_provenance.rs.
}

/// Issue 36: `run` without `--bed` prepares into OUT_DIR/bed-seed<N>.mcap; a bed of another
/// scene there is refused, not replaced; this scene's is prepared anew (the same bed).
#[test]
fn run_without_a_bed_never_replaces_another_scenes_bed() {
    let dir = TempDir::new("default-bed");
    dir.write("scene.toml", &scene_toml(|_| {}));
    let run = |args: &[&str]| output("run", plunge_cmd(dir.path()).args(["run", "--out-dir", ".", "--time-cap-s", "2e-4"]).args(args));
    let first = run(&["--scene", "scene.toml", "-o", "a.mcap"]);
    assert!(first.status.success(), "{}", describe("run", &first));
    let bed = std::fs::read(dir.join("bed-seed1.mcap")).expect("the bed it prepared");
    // The paper scene (no --scene) would prepare its own bed onto the small scene's.
    let out = run(&["-o", "b.mcap"]);
    refused("the paper scene onto the small scene's bed", &out, &["bed-seed1.mcap", "another scene's bed", "bed.count", "--bed"]);
    assert_eq!(std::fs::read(dir.join("bed-seed1.mcap")).expect("the bed"), bed, "the small scene's bed is untouched");
    assert!(!dir.join("b.mcap").exists());
    dir.write("bed-seed1.mcap.txt", "x");
    std::fs::copy(dir.join("bed-seed1.mcap.txt"), dir.join("bed-seed1.mcap")).expect("a file that is no bed");
    refused("a file that is no bed", &run(&["--scene", "scene.toml", "-o", "c.mcap"]), &["bed-seed1.mcap", "no bed recording"]);
    std::fs::remove_file(dir.join("bed-seed1.mcap")).expect("remove");
    let again = run(&["--scene", "scene.toml", "-o", "d.mcap"]);
    assert!(again.status.success(), "{}", describe("run", &again));
}
