//! Parallel stepping is deterministic: a bed prepared and an impact recorded on 1 and on 2
//! threads are the same files, byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A bed large enough for the parallel paths to split it: 2300 discs are 9 blocks of the
/// force loop (256 rows), 5 chunks of its gather (512 discs) and 3 of the integration (1024).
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

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plunge-threads-test-{}", std::process::id()));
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
    let dir = temp_dir();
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
