//! `--bed-cache DIR` (`plunge sweep`, `plunge accuracy`): a bed is kept under the key of its
//! preparation and copied, not prepared again, by a later sweep or study whose preparation is
//! the same — whatever its impacts — and only then; a damaged entry is prepared again.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Output;

use common::{plunge_cmd, run_ok, scene_toml, set, TempDir};
use plunge::record::read::read_bed;

/// Runs a two-seed sweep of `scene` (TOML) into `dir/name`, with the bed cache `cache` if given.
fn sweep(dir: &TempDir, name: &str, scene: &str, cache: Option<&Path>) -> Output {
    let scene_path = dir.write(&format!("{name}.scene.toml"), scene);
    let sweep = dir.write(&format!("{name}.sweep.toml"), &format!("scene = {:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1, 2]\n", scene_path.display().to_string()));
    let mut cmd = plunge_cmd(dir.path());
    cmd.arg("sweep").arg(&sweep).arg("--out").arg(dir.join(name)).args(["--jobs", "2"]);
    if let Some(cache) = cache {
        cmd.arg("--bed-cache").arg(cache);
    }
    run_ok(name, &mut cmd)
}

/// The cache's files.
fn entries(cache: &Path) -> BTreeSet<PathBuf> {
    std::fs::read_dir(cache).expect("cache folder").map(|e| e.expect("entry").path()).collect()
}

/// The bed file of `seed` in sweep folder `dir/name`.
fn bed(dir: &TempDir, name: &str, seed: u64) -> PathBuf {
    dir.join(name).join("beds").join(format!("bed-seed{seed}.mcap"))
}

/// The settled state a bed file holds: its discs and springs.
fn state(path: &Path) -> (plunge::physics::Particles, Vec<plunge::physics::SpringRecord>) {
    let bed = read_bed(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (bed.particles, bed.springs)
}

#[test]
fn a_bed_cache_reuses_a_bed_only_for_the_same_preparation() {
    let dir = TempDir::new("bed-cache");
    let cache = dir.join("cache");
    let small = scene_toml(|_| {});

    sweep(&dir, "first", &small, Some(&cache));
    let kept = entries(&cache);
    assert_eq!(kept.len(), 2, "one bed a seed kept: {kept:?}");

    // The same sweep again copies both beds: the same bytes, and nothing new in the cache.
    sweep(&dir, "again", &small, Some(&cache));
    assert_eq!(entries(&cache), kept);
    for seed in [1, 2] {
        assert_eq!(std::fs::read(bed(&dir, "again", seed)).expect("bed"), std::fs::read(bed(&dir, "first", seed)).expect("bed"), "seed {seed}");
    }

    // Other impacts on the same preparation (projectile, impact step, time cap): the same
    // beds from the cache, equal to the ones this scene prepares without it.
    let impacts = scene_toml(|t| {
        set(t, "projectile", "diameter_m", 0.0015);
        set(t, "time", "steps_per_contact", 40);
        set(t, "stop", "time_cap_s", 0.001);
    });
    sweep(&dir, "impacts", &impacts, Some(&cache));
    assert_eq!(entries(&cache), kept, "no new preparation");
    sweep(&dir, "impacts-fresh", &impacts, None);
    for seed in [1, 2] {
        assert_eq!(state(&bed(&dir, "impacts", seed)), state(&bed(&dir, "impacts-fresh", seed)), "seed {seed}");
    }

    // A preparation key changed: new beds, kept beside the others, and not the cached ones.
    let quieter = scene_toml(|t| set(t, "settle", "quiet_time_s", 0.01));
    sweep(&dir, "quieter", &quieter, Some(&cache));
    assert_eq!(entries(&cache).len(), 4, "two more beds kept");
    assert_ne!(state(&bed(&dir, "quieter", 1)), state(&bed(&dir, "first", 1)));

    // A damaged entry is named, prepared again and replaced.
    let seed1 = kept.iter().find(|p| std::fs::read(p).expect("entry") == std::fs::read(bed(&dir, "first", 1)).expect("bed")).expect("seed 1's entry").clone();
    let bytes = std::fs::read(&seed1).expect("entry");
    std::fs::write(&seed1, &bytes[..bytes.len() / 2]).expect("truncate");
    let out = sweep(&dir, "after-damage", &small, Some(&cache));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bed cache") && stderr.contains(&seed1.display().to_string()), "{stderr}");
    assert_eq!(state(&bed(&dir, "after-damage", 1)), state(&bed(&dir, "first", 1)));
    assert!(read_bed(&seed1).is_ok(), "the entry was replaced by a whole bed");

    // `plunge accuracy` shares the cache: its base beds are the sweep's.
    let scene = dir.write("accuracy.scene.toml", &small);
    run_ok(
        "accuracy",
        plunge_cmd(dir.path()).arg("accuracy").arg("--scene").arg(&scene).args(["--seeds", "1,2", "--impact-speeds-m-per-s", "20"]).args([
            "--steps-per-contact",
            "25",
            "--stiffness-factors",
            "--sleep-steps-per-contact",
            "--out",
            "accuracy",
            "--bed-cache",
        ]).arg(&cache),
    );
    assert_eq!(entries(&cache).len(), 4, "nothing new prepared");
    for seed in [1, 2] {
        let bed = dir.join("accuracy").join("beds").join(format!("bed-seed{seed}.mcap"));
        assert_eq!(std::fs::read(bed).expect("bed"), std::fs::read(self::bed(&dir, "again", seed)).expect("bed"), "seed {seed}");
    }
}

#[test]
fn the_slurm_scripts_pass_the_bed_cache_on() {
    let dir = TempDir::new("bed-cache-slurm");
    let scene = dir.write("scene.toml", &scene_toml(|_| {}));
    let sweep = dir.write("sweep.toml", &format!("scene = {:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1]\n", scene.display().to_string()));
    std::fs::create_dir_all(dir.join("cache")).expect("cache");
    run_ok("slurm", plunge_cmd(dir.path()).arg("sweep").arg(&sweep).args(["--out", "out", "--bed-cache", "cache", "--slurm"]));
    let absolute = dir.join("cache").canonicalize().expect("cache");
    for script in ["beds.sbatch", "impacts.sbatch"] {
        let text = std::fs::read_to_string(dir.join("out/slurm").join(script)).expect("script");
        assert!(text.contains(&format!("--bed-cache '{}'", absolute.display())), "{script}:\n{text}");
    }
}
