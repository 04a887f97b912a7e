//! Parallel stepping is deterministic: a bed prepared and an impact recorded with `--threads`
//! 1 and 2 are the same files, byte for byte; and the parallel path, forced on a pool of 2
//! threads, gives the serial path's world and contact events bit for bit.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A bed of 2300 discs: 9 blocks of the force loop (256 rows) and 3 chunks of the
/// integration (1024 discs). Below `PARALLEL_MIN_DISCS`, so the CLI steps it serially whatever
/// `--threads` says; the library test below forces the parallel path on it.
const SCENE: &str = r#"
[bed]
count = 2300
[projectile]
impact_speed_m_per_s = 65.0
[time]
steps_per_contact = 50
[settle]
steps_per_contact = 10
[stop]
time_cap_s = 0.0003
"#;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plunge-threads-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn plunge(dir: &Path, threads: usize, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_plunge"))
        .current_dir(dir)
        .arg("--threads")
        .arg(threads.to_string())
        .args(args)
        .output()
        .expect("spawn plunge");
    assert!(out.status.success(), "plunge {args:?} on {threads} threads: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn one_and_two_threads_give_byte_identical_beds_and_recordings() {
    let dir = temp_dir("cli");
    std::fs::write(dir.join("scene.toml"), SCENE).expect("scene");
    for threads in [1, 2] {
        let bed = format!("bed{threads}.mcap");
        plunge(&dir, threads, &["prepare", "--scene", "scene.toml", "-o", &bed]);
        let run = format!("run{threads}.mcap");
        plunge(&dir, threads, &["run", "--scene", "scene.toml", "--bed", "bed1.mcap", "-o", &run, "--out-dir", "."]);
    }
    let read = |name: &str| std::fs::read(dir.join(name)).expect("read");
    assert!(read("bed1.mcap") == read("bed2.mcap"), "beds differ between 1 and 2 threads");
    let (run1, run2) = (read("run1.mcap"), read("run2.mcap"));
    assert!(run1.len() > 100_000, "a real recording ({} bytes)", run1.len());
    assert!(run1 == run2, "recordings differ between 1 and 2 threads");
    std::fs::remove_dir_all(&dir).ok();
}

/// Collects every step's contact events.
#[derive(Default)]
struct Events(Vec<plunge::physics::ContactEvent>);

impl plunge::physics::StepSink for Events {
    type Error = std::convert::Infallible;

    fn wants_contact_events(&self) -> bool {
        true
    }

    fn end_step(&mut self, view: &plunge::physics::StepView<'_>) -> Result<(), Self::Error> {
        self.0.extend_from_slice(view.contact_events);
        Ok(())
    }
}

/// `steps` steps of the 65 m/s impact on `bed`, parallel from the first disc on, on a pool of
/// `threads` threads: the final world and every contact event.
fn impact_on_threads(scene: &plunge::scene::Scene, bed: &plunge::bed::BedState, threads: usize, steps: u64) -> (plunge::physics::World, Events) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    pool.install(|| {
        let mut impact = plunge::run::Impact::launch(scene, bed);
        let config = plunge::physics::StepperConfig { parallel_min_discs: 0, ..impact.stepper.config().clone() };
        impact.stepper = plunge::physics::Stepper::new(config);
        impact.stepper.resume(&mut impact.world);
        let mut events = Events::default();
        for _ in 0..steps {
            impact.stepper.step(&mut impact.world, &mut events).expect("step");
        }
        (impact.world, events)
    })
}

/// Prepares `scene_text`'s bed and asserts that `steps` steps of its impact give the same world
/// and contact events on the serial and the forced parallel path; returns the final world.
fn assert_parallel_matches_serial(name: &str, scene_text: &str, steps: u64) -> plunge::physics::World {
    let dir = temp_dir(name);
    std::fs::write(dir.join("scene.toml"), scene_text).expect("scene");
    plunge(&dir, 1, &["prepare", "--scene", "scene.toml", "-o", "bed.mcap"]);
    let scene = plunge::scene::Scene::from_path(&dir.join("scene.toml")).expect("scene");
    let checkpoint = plunge::record::read::read_checkpoint(&dir.join("bed.mcap"), None).expect("bed");
    let p = &checkpoint.particles;
    let bed = plunge::bed::BedState { discs: (0..p.len()).map(|i| p.disc(i)).collect(), springs: checkpoint.springs.clone() };
    let (one, events_one) = impact_on_threads(&scene, &bed, 1, steps);
    let (two, events_two) = impact_on_threads(&scene, &bed, 2, steps);
    assert!(events_one.0.len() > 100, "a real impact ({} contact events)", events_one.0.len());
    assert!(one == two, "worlds differ between 1 and 2 threads");
    assert!(events_one.0 == events_two.0, "contact events differ between 1 and 2 threads");
    std::fs::remove_dir_all(&dir).ok();
    one
}

#[test]
fn parallel_stepping_on_1_and_2_threads_gives_the_same_bits() {
    // The CLI test above runs a bed below the parallel threshold; this one forces the
    // parallel path on a bed of 2300 discs: 9 blocks of 256 rows, 3 integration chunks.
    assert_parallel_matches_serial("library", SCENE, 4000);
}

#[test]
fn parallel_stepping_with_sleeping_discs_gives_the_same_bits() {
    // A slower impact from 0.5 mm up: the bed falls asleep before the projectile arrives
    // (step ~80), then the impact wakes discs (after some 1000 steps, the whole bed).
    let slow = SCENE.replace("impact_speed_m_per_s = 65.0", "impact_speed_m_per_s = 5.0\nstart_gap_m = 0.5e-3");
    let world = assert_parallel_matches_serial("sleep", &format!("{slow}\n[sleep]\nenabled = true\ncalm_time_s = 2e-5\n"), 400);
    assert!(world.sleep.asleep_count() > 0, "no disc asleep at the end");
}
