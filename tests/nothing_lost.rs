//! Nothing lost (issue 26, data loss): a panic while recording never publishes the cut file
//! over a whole one; a closed pipe or a hung-up terminal never panics a command (the work goes
//! on to its end and its recording is finished); an output that exists and is not a regular
//! file (a folder, a device node) is refused before any work, and left as it was.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};

use common::{describe, output, plunge_cmd, run_ok, scene_toml, TempDir};
use plunge::physics::{Particles, World};
use plunge::record::{Recorder, RecorderOptions, ViewerGeometry};
use plunge::scene::Scene;

/// The small scene, written as `scene.toml`, and its bed prepared as `bed.mcap`.
fn scene_and_bed(name: &str) -> TempDir {
    let dir = TempDir::new(name);
    dir.write("scene.toml", &scene_toml(|_| {}));
    run_ok("prepare", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]));
    dir
}

#[test]
fn a_panic_while_recording_leaves_the_previous_file_byte_for_byte() {
    let dir = TempDir::new("panic-publish");
    let path = dir.join("run.mcap");
    std::fs::write(&path, b"the previous, whole recording").expect("write");
    let scene = Scene::from_path(&common::small_scene_path()).expect("small scene");
    let world = World::new(Particles::new(&plunge::bed::settle::starting_discs(&scene).expect("discs"), None));
    let dt = scene.settle.step.dt_s;
    let geometry = ViewerGeometry {
        width_m: scene.container.width_m,
        height_m: scene.container.height_m,
        walls: (true, true, true),
        projectile: None,
        hot_speed_m_per_s: 1.0,
    };
    let unwound = std::panic::catch_unwind(|| {
        let mut recorder =
            Recorder::create(&path, RecorderOptions::prepare(), dt, geometry, None, Vec::new(), Vec::new()).expect("recorder");
        recorder.start(&world, dt).expect("start");
        panic!("a panic while the recording is open");
    });
    assert!(unwound.is_err());
    assert_eq!(std::fs::read(&path).expect("read"), b"the previous, whole recording", "the destination is untouched");
    let left = plunge_format::output::PartialFile::leftovers(&path);
    assert_eq!(left.len(), 1, "the cut recording is kept under its temporary name: {left:?}");
    // It was finished (summary, indexes), so it reads as a valid MCAP.
    let bytes = std::fs::read(&left[0]).expect("partial");
    mcap::Summary::read(&bytes).expect("a finished MCAP").expect("with a summary");
}

/// Runs `cmd` with the given standard stream closed by its reader at once (as `| head -0`
/// does); returns the exit code and the other stream's text.
fn with_closed(cmd: &mut Command, close_stdout: bool) -> (Option<i32>, String) {
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("spawn");
    let (closed, mut kept): (Box<dyn Read>, Box<dyn Read>) = if close_stdout {
        (Box::new(child.stdout.take().expect("stdout")), Box::new(child.stderr.take().expect("stderr")))
    } else {
        (Box::new(child.stderr.take().expect("stderr")), Box::new(child.stdout.take().expect("stdout")))
    };
    drop(closed);
    let mut text = String::new();
    kept.read_to_string(&mut text).expect("read");
    (child.wait().expect("wait").code(), text)
}

#[test]
fn a_closed_pipe_stops_output_quietly_and_the_work_finishes() {
    let dir = scene_and_bed("closed-pipe");
    // `plunge scene | head -0`.
    let (code, stderr) = with_closed(plunge_cmd(dir.path()).args(["scene", "--scene", "scene.toml"]), true);
    assert_eq!(code, Some(0), "scene with stdout closed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");

    // A preparation whose stderr (progress) is closed still settles and publishes its bed.
    let before = std::fs::read(dir.join("bed.mcap")).expect("bed");
    let (code, stdout) =
        with_closed(plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "again.mcap"]), false);
    assert_eq!(code, Some(0), "prepare with stderr closed: {stdout}");
    assert_eq!(std::fs::read(dir.join("again.mcap")).expect("bed"), before, "the same settled bed, whole");

    // A run printing progress rows often into a closed stderr ends as the run without them.
    let run = |out: &str| {
        let mut cmd = plunge_cmd(dir.path());
        cmd.args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "-o", out, "--json", "--progress-interval-s", "0.000001"]);
        cmd
    };
    let reference = run_ok("run", &mut run("reference.mcap"));
    let analysis = |json: &[u8]| {
        let mut value: serde_json::Value = serde_json::from_slice(json).expect("summary JSON");
        let mut analysis = value["analysis"].take();
        analysis["file"].take();
        analysis
    };
    let (code, stdout) = with_closed(&mut run("closed.mcap"), false);
    assert_eq!(code, Some(0), "run with stderr closed");
    assert_eq!(analysis(stdout.as_bytes()), analysis(&reference.stdout), "the same summary");
    // And with stdout closed, the run still finishes its recording.
    let (code, stderr) = with_closed(&mut run("no-stdout.mcap"), true);
    assert_eq!(code, Some(0), "run with stdout closed: {stderr}");
    let summary = |name: &str| {
        let rec = plunge_format::recording::Recording::open(&dir.join(name)).expect("open");
        let mut value = serde_json::to_value(plunge_tools::analysis::analyse(&rec).expect("analyse")).expect("json");
        value["file"].take();
        value
    };
    assert_eq!(summary("no-stdout.mcap"), summary("reference.mcap"), "the whole run was recorded");
}

#[test]
fn an_output_that_is_a_folder_or_a_device_is_refused_before_any_work() {
    let dir = scene_and_bed("not-regular");
    std::fs::create_dir(dir.join("folder.mcap")).expect("mkdir");
    for args in [
        vec!["run", "--scene", "scene.toml", "--bed", "bed.mcap", "-o", "folder.mcap"],
        vec!["prepare", "--scene", "scene.toml", "-o", "folder.mcap"],
    ] {
        let out = output("to a folder", plunge_cmd(dir.path()).args(&args));
        assert_eq!(out.status.code(), Some(1), "{}", describe("to a folder", &out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("folder.mcap") && stderr.contains("is a folder"), "{stderr}");
        // Refused before the work: no progress, no impact line.
        assert!(!stderr.contains("impact at") && !stderr.contains("settled"), "{stderr}");
        assert!(dir.join("folder.mcap").is_dir());
    }
    // A missing folder is named as such, not by a temporary file's name.
    let out = output("missing folder", plunge_cmd(dir.path()).args(["prepare", "--scene", "scene.toml", "-o", "nowhere/bed.mcap"]));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(1) && stderr.contains("the folder nowhere does not exist") && !stderr.contains(".partial"), "{stderr}");
    // /dev/null is a character device: refused, and left alone.
    let null = std::fs::metadata("/dev/null").expect("/dev/null");
    let out = output("run -o /dev/null", plunge_cmd(dir.path()).args(["run", "--scene", "scene.toml", "--bed", "bed.mcap", "-o", "/dev/null"]));
    assert_eq!(out.status.code(), Some(1), "{}", describe("run -o /dev/null", &out));
    let after = std::fs::metadata("/dev/null").expect("/dev/null");
    assert!(!after.is_file() && std::os::unix::fs::MetadataExt::rdev(&after) == std::os::unix::fs::MetadataExt::rdev(&null));
}

#[test]
fn two_sigints_in_quick_succession_are_one_stop_request_and_the_file_is_finished() {
    // As coreutils `timeout -s INT` sends them: to the child, then to its group, at once.
    let dir = TempDir::new("two-sigints");
    let mut child = plunge_cmd(dir.path())
        .args(["prepare", "-o", "bed.mcap"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // Until the settling runs (its recording exists under its temporary name).
    let started = std::time::Instant::now();
    while plunge_format::output::PartialFile::leftovers(&dir.join("bed.mcap")).is_empty() {
        assert!(started.elapsed().as_secs() < 60, "the preparation did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    for _ in 0..2 {
        run_ok("kill -INT", Command::new("kill").args(["-INT", &child.id().to_string()]));
    }
    let mut stderr = String::new();
    child.stderr.take().expect("stderr").read_to_string(&mut stderr).expect("read");
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(!stderr.contains("second SIGINT"), "taken as a second request: {stderr}");
    let kept = plunge_format::output::PartialFile::leftovers(&dir.join("bed.mcap"));
    assert_eq!(kept.len(), 1, "{stderr}");
    let bytes = std::fs::read(&kept[0]).expect("kept");
    mcap::Summary::read(&bytes).expect("a finished MCAP").expect("with a summary");
    assert!(!dir.join("bed.mcap").exists(), "an unsettled bed is not published");
}

/// A write that fails (here the file-size limit, `ulimit -f`, standing in for a full disk:
/// both are the writer's own I/O error) is reported with the operating system's reason and
/// the temporary file's name, not as "the writer thread stopped early"; the cut file keeps
/// its temporary name and `plunge-slice --recover` reads it.
#[test]
fn a_failed_write_names_its_reason_and_the_cut_file_which_recovers() {
    let dir = scene_and_bed("write-fails");
    // SIGXFSZ ignored (inherited through exec), so that the write fails with EFBIG instead.
    let script = format!(
        "trap '' XFSZ; ulimit -f 1024; exec {} run --scene scene.toml --bed bed.mcap -v 20 --frame-interval-s 0 -o run.mcap",
        env!("CARGO_BIN_EXE_plunge")
    );
    let out = output("run under ulimit -f", Command::new("sh").arg("-c").arg(&script).current_dir(dir.path()));
    assert_eq!(out.status.code(), Some(1), "{}", describe("run", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("File too large") && stderr.contains(".partial") && stderr.contains("plunge-slice --recover"), "{stderr}");
    assert!(!stderr.contains("stopped early"), "{stderr}");
    assert!(!dir.join("run.mcap").exists(), "a cut file is never published");
    let partials: Vec<_> = plunge_format::output::PartialFile::leftovers(&dir.join("run.mcap"));
    assert_eq!(partials.len(), 1, "{partials:?}");
    let bytes = std::fs::read(&partials[0]).expect("read the cut file");
    let options = plunge_tools::slice::SliceOptions { recover: true, ..Default::default() };
    let report = plunge_tools::slice::slice(&bytes, &options, std::io::Cursor::new(Vec::new())).expect("recover");
    assert!(report.messages_kept > 100 && report.damage.is_some(), "{report}");
}
