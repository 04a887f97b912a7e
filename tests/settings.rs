//! Parameter studies over any scene key: `--set KEY=VALUE` on the commands that take a scene,
//! and a sweep's `[vary]` table (its product with the other axes, one folder per combination,
//! beds shared where the preparations agree and only there).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::{output, plunge_cmd, run_ok, small_scene_path, TempDir};

/// The `scene` metadata of a recording.
fn scene_of(path: &Path) -> std::collections::BTreeMap<String, String> {
    let recording = plunge_format::recording::Recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    recording.metadata().expect("metadata")[plunge_schemas::metadata::SCENE].clone()
}

#[test]
fn set_changes_the_recorded_scene_and_a_bad_value_is_refused_naming_its_key() {
    let dir = TempDir::new("settings-set");
    let small = small_scene_path();
    let bed = dir.join("bed.mcap");
    run_ok(
        "prepare",
        plunge_cmd(dir.path()).arg("prepare").arg("--scene").arg(&small).args(["--set", "contact.stiffness_factor=4", "-o"]).arg(&bed),
    );
    assert_eq!(scene_of(&bed)["contact.stiffness_factor"], "4.0");
    run_ok(
        "run",
        plunge_cmd(dir.path())
            .arg("run")
            .arg("--scene")
            .arg(&small)
            .arg("--bed")
            .arg(&bed)
            .args(["--set", "contact.stiffness_factor=4", "--set", "stop.time_cap_s=3e-4", "-o", "run.mcap"]),
    );
    let recorded = scene_of(&dir.join("run.mcap"));
    assert_eq!((recorded["contact.stiffness_factor"].as_str(), recorded["stop.time_cap_s"].as_str()), ("4.0", "0.0003"));
    // The bed was settled under stiffer contacts: the plain scene refuses it.
    let plain = output("run on a stiff bed", plunge_cmd(dir.path()).arg("run").arg("--scene").arg(&small).arg("--bed").arg(&bed).args(["-o", "x.mcap"]));
    assert!(!plain.status.success() && String::from_utf8_lossy(&plain.stderr).contains("contact.bed_bed."), "{plain:?}");

    for (set, key) in [
        ("contact.bed_bed.friction_coefficient=-0.1", "contact.bed_bed.friction_coefficient"),
        ("contact.bed_bed.friction_coefficient=lots", "contact.bed_bed.friction_coefficient"),
        ("contact.bed_bed.frictio=0.1", "contact.bed_bed.frictio"),
        ("contact.stiffness_factor=0", "contact.stiffness_factor"),
    ] {
        for command in ["scene", "prepare", "run", "accuracy"] {
            let out = output(command, plunge_cmd(dir.path()).arg(command).arg("--scene").arg(&small).args(["--set", set]));
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{command} --set {set}: {stderr}");
            assert!(stderr.contains(&format!("`{key}`")), "{command} --set {set} should name {key}: {stderr}");
        }
    }
}

/// The recordings under `dir`, as paths relative to it.
fn recordings(dir: &Path) -> BTreeSet<PathBuf> {
    let mut found = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("folder") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "mcap") {
                found.insert(path.strip_prefix(dir).expect("under dir").to_path_buf());
            }
        }
    }
    found
}

#[test]
fn a_sweep_over_two_keys_runs_their_product_and_shares_beds_where_preparations_agree() {
    let dir = TempDir::new("settings-vary");
    let sweep = dir.write(
        "vary.toml",
        &format!(
            "scene = {:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1, 2]\n[vary]\n\"contact.stiffness_factor\" = [1, 4]\n\"projectile.contact.friction_coefficient\" = [0.1, 0.5]\n",
            small_scene_path().display().to_string()
        ),
    );
    let out = dir.join("out");
    run_ok("sweep", plunge_cmd(dir.path()).arg("sweep").arg(&sweep).arg("--out").arg(&out).args(["--jobs", "2", "--set", "stop.time_cap_s=3e-4"]));
    let files = recordings(&out);
    let combinations = [
        "contact.stiffness_factor=1,projectile.contact.friction_coefficient=0.1",
        "contact.stiffness_factor=1,projectile.contact.friction_coefficient=0.5",
        "contact.stiffness_factor=4,projectile.contact.friction_coefficient=0.1",
        "contact.stiffness_factor=4,projectile.contact.friction_coefficient=0.5",
    ];
    for combination in combinations {
        for seed in [1, 2] {
            let run = PathBuf::from(combination).join("runs").join(format!("run-seed{seed}-v20mps.mcap"));
            assert!(files.contains(&run), "{} missing from {files:?}", run.display());
            let scene = scene_of(&out.join(&run));
            assert_eq!(scene["stop.time_cap_s"], "0.0003", "--set applies to every job");
            for part in combination.split(',') {
                let (key, value) = part.split_once('=').unwrap();
                let recorded: f64 = scene[if key.starts_with("projectile.contact") { "contact.projectile_bed.friction_coefficient" } else { key }].parse().unwrap();
                assert_eq!(recorded, value.parse::<f64>().unwrap(), "{run:?}: {key}");
            }
        }
    }
    // The projectile's friction plays no part in the bed: 2 stiffnesses × 2 seeds = 4 beds,
    // each combination's bed the same bytes as its sibling's.
    let cached: Vec<_> = std::fs::read_dir(out.join("bed-cache")).unwrap().collect();
    assert_eq!(cached.len(), 4, "{cached:?}");
    for seed in [1, 2] {
        let bed = |c: &str| std::fs::read(out.join(c).join("beds").join(format!("bed-seed{seed}.mcap"))).unwrap();
        assert_eq!(bed(combinations[0]), bed(combinations[1]), "same preparation, same bed");
        assert_ne!(bed(combinations[0]), bed(combinations[2]), "other stiffness, another bed");
    }
    let status = run_ok("status", plunge_cmd(dir.path()).args(["sweep", "--status", "--out"]).arg(&out));
    let report = String::from_utf8_lossy(&status.stdout);
    for combination in combinations {
        assert!(report.contains(&format!("{combination}: 2 runs: 2 done")), "{report}");
    }
    // --compare forms one experiment per combination, labelled by the keys that vary (the
    // laws the stiffness factor scales follow from it, not differences of their own).
    let runs: Vec<PathBuf> = files.iter().filter(|f| f.components().any(|c| c.as_os_str() == "runs")).map(|f| out.join(f)).collect();
    let metadata: Vec<_> = runs.iter().map(|f| plunge_format::recording::Recording::open(f).expect("open").metadata().expect("metadata")).collect();
    let labels: Vec<BTreeSet<(String, String)>> =
        plunge_tools::compare::experiments(&metadata).into_iter().map(|e| e.differs_in.into_iter().collect()).collect();
    let label = |pairs: &[(&str, &str)]| pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<BTreeSet<_>>();
    let (friction, factor) = ("contact.projectile_bed.friction_coefficient", "contact.stiffness_factor");
    assert_eq!(
        labels,
        [label(&[(friction, "0.1"), (factor, "1.0")]), label(&[(friction, "0.5")]), label(&[(factor, "4.0")]), label(&[(friction, "0.5"), (factor, "4.0")])],
        "{runs:?}"
    );
}

#[test]
fn a_bad_vary_table_is_refused_before_anything_runs() {
    let dir = TempDir::new("settings-bad-vary");
    let small = small_scene_path().display().to_string();
    for (vary, mentions) in [
        ("\"contact.stiffness_factor\" = []", "at least one value"),
        ("\"contact.stiffness_factor\" = [4, 4]", "listed twice"),
        ("\"contact.stiffness_factor\" = [1, -4]", "contact.stiffness_factor"),
        ("\"contact.bed_bed.frictio\" = [0.1]", "contact.bed_bed.frictio"),
    ] {
        let sweep = dir.write("bad.toml", &format!("scene = {small:?}\nimpact_speeds_m_per_s = [20]\nseeds = [1]\n[vary]\n{vary}\n"));
        let out = output(vary, plunge_cmd(dir.path()).arg("sweep").arg(&sweep).arg("--out").arg(dir.join("out")));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{vary}: {stderr}");
        assert!(stderr.contains(mentions), "{vary}: {stderr}");
        assert!(!dir.join("out").join("manifest.jsonl").exists(), "{vary}: a manifest was written");
    }
}

/// Issue 35 item 7: two steps × two projectile sizes × two speeds on one bed. `--compare` forms
/// one experiment per step (the step separates experiments; it merged them), and the
/// projectile's size is a group within each (its own fit), each size's exponent compared with
/// the baseline's at the same size.
#[test]
fn compare_separates_steps_and_groups_projectile_sizes_within_an_experiment() {
    let dir = TempDir::new("compare-steps-sizes");
    let small = small_scene_path().display().to_string();
    let sweep = dir.write(
        "steps.toml",
        &format!(
            "scene = {small:?}\nimpact_speeds_m_per_s = [10, 20]\nprojectile_diameters_m = [0.002, 0.003]\nseeds = [1]\n[vary]\n\"time.steps_per_contact\" = [50, 100]\n"
        ),
    );
    let out = dir.join("out");
    run_ok("sweep", plunge_cmd(dir.path()).arg("sweep").arg(&sweep).arg("--out").arg(&out).args(["--set", "stop.time_cap_s=0.001"]));
    let mut runs: Vec<PathBuf> = Vec::new();
    for combination in ["time.steps_per_contact=50", "time.steps_per_contact=100"] {
        let folder = out.join(combination).join("runs");
        let mut found: Vec<PathBuf> = std::fs::read_dir(&folder).unwrap().map(|e| e.unwrap().path()).collect();
        found.sort();
        assert_eq!(found.len(), 4, "{found:?}");
        runs.extend(found);
    }
    let stats = PathBuf::from(env!("CARGO_BIN_EXE_plunge")).with_file_name("plunge-stats");
    let report = run_ok("compare", std::process::Command::new(stats).arg("--compare").arg("--json").args(&runs));
    let json: serde_json::Value = serde_json::from_slice(&report.stdout).expect("JSON");
    let experiments = json["experiments"].as_array().expect("experiments");
    assert_eq!(experiments.len(), 2, "one experiment per step: {json}");
    for (e, n) in experiments.iter().zip(["50.0", "100.0"]) {
        assert_eq!(e["differs_in"]["time.steps_per_contact"], n, "{e}");
        assert_eq!(e["runs"].as_array().expect("runs").len(), 4, "both sizes in the experiment: {e}");
    }
    let groups: Vec<&str> = json["groups"].as_array().expect("groups").iter().map(|g| g["group"].as_str().expect("label")).collect();
    assert_eq!(groups, ["A, D = 0.002 m", "A, D = 0.003 m", "B, D = 0.002 m", "B, D = 0.003 m"]);
    let pairs: Vec<(&str, &str)> = json["exponent_differences"]
        .as_array()
        .expect("differences")
        .iter()
        .map(|d| (d["experiment"].as_str().expect("experiment"), d["baseline"].as_str().expect("baseline")))
        .collect();
    assert_eq!(pairs, [("B, D = 0.002 m", "A, D = 0.002 m"), ("B, D = 0.003 m", "A, D = 0.003 m")], "{json}");
}
