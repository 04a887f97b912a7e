//! What a recording is, from its metadata: a complete impact, or something an ensemble must
//! not average as one (a failed, interrupted, resumed, sliced or recovered run), and which
//! recordings hold the same impact (the same bed, scene and speed), and whether two runs are
//! the same experiment (their scenes differ only where an ensemble or its grouping may).

use std::collections::BTreeMap;

use plunge_schemas::metadata::{
    BED, BED_CONTENT_SHA256, BED_PREPARATION_PREFIX, BED_SOURCE, BED_SOURCE_CSV, BED_SOURCE_RECORDING, ERROR, OUTCOME, PREPARATION_ONLY_PREFIX, RESUMED_AT_STEP, RUN, SCENE,
    SCENE_IMPACT_SPEED, SCENE_SEED, SLICE, SLICE_RECOVERED,
};

use plunge_format::descent::StopReason;

/// A recording's metadata records, by name.
pub type Metadata = BTreeMap<String, BTreeMap<String, String>>;

/// Why the run of a recording (with this metadata and stop reason) is not a complete
/// impact, or `None` when it is.
pub fn incomplete(metadata: &Metadata, stop_reason: StopReason) -> Option<String> {
    let get = |record: &str, key: &str| metadata.get(record).and_then(|m| m.get(key));
    if let Some(error) = get(OUTCOME, ERROR) {
        return Some(format!("failed: {error}"));
    }
    if stop_reason == StopReason::Interrupted {
        return Some("interrupted: stopped by a signal before its end".into());
    }
    if let Some(slice) = metadata.get(SLICE) {
        return Some(if slice.get(SLICE_RECOVERED).is_some_and(|r| r == "true") {
            "recovered: what plunge-slice --recover salvaged of a damaged recording".into()
        } else {
            "sliced: a part of another recording (plunge-slice)".into()
        });
    }
    if let Some(step) = get(RUN, RESUMED_AT_STEP) {
        let parent = get(RUN, "bed_file").map_or("its parent", String::as_str);
        return Some(format!("resumed from {parent} at step {step}: its samples start there (the tail an older plunge resume wrote)"));
    }
    if !metadata.contains_key(OUTCOME) {
        return Some("no outcome record: the recording was cut before its end (a crash, a kill, a full disk), so it is not a whole run".into());
    }
    None
}

/// Why the bed a recording holds is not a bed to describe (`plunge-stats --bed-structure`):
/// a bed recording whose preparation did not settle (interrupted, failed, cut), or any
/// recording that [`incomplete`] names; `None` for a settled bed or a whole impact's bed.
pub fn unsettled_bed(metadata: &Metadata) -> Option<String> {
    let kind = metadata.get(RUN).and_then(|m| m.get("kind")).map(String::as_str);
    let stop = metadata.get(OUTCOME).and_then(|m| m.get("stop_reason")).map(String::as_str);
    if let Some(why) = incomplete(metadata, StopReason::Arrested) {
        return Some(why);
    }
    match (kind, stop) {
        (Some("prepare"), Some("settled")) | (Some("impact"), _) => None,
        (Some("prepare"), other) => Some(format!("a preparation that did not settle (outcome stop_reason = {})", other.unwrap_or("none"))),
        _ => None,
    }
}

/// The pseudo scene key [`scene_as_run`] names a run's bed source with: `recording` (a bed
/// `plunge prepare` settled, whose preparation the scene's `settle.*` keys are) or `csv`.
pub const SCENE_BED_SOURCE: &str = "bed.source";

/// Where a run's bed came from: its `bed` record's source, or for a recording made before that
/// record, `csv` when its bed file was a CSV and `recording` otherwise.
fn bed_source(metadata: &Metadata) -> &str {
    if let Some(source) = metadata.get(BED).and_then(|b| b.get(BED_SOURCE)) {
        return source;
    }
    let csv_file = metadata.get(RUN).and_then(|r| r.get("bed_file")).is_some_and(|f| f.to_ascii_lowercase().ends_with(".csv"));
    if csv_file { BED_SOURCE_CSV } else { BED_SOURCE_RECORDING }
}

/// Whether the recording says what prepared its bed (its `bed` record; recordings made before
/// session 24 have none: their bed's preparation is their own scene's claim, unchecked for
/// runs made before such beds were refused).
pub fn bed_preparation_recorded(metadata: &Metadata) -> bool {
    metadata.contains_key(BED)
}

/// The scene of a run as run: the run's own `scene` record for everything the impact does, and
/// the bed's for its preparation — the preparation-only keys (`settle.*`) are those the bed
/// recording was settled with (its `bed` record), and a CSV bed, which no preparation of
/// plunge's made, has none, only [`SCENE_BED_SOURCE`] = `csv`. Experiments, groups and
/// identity are formed from it, so that a run's own `settle.*` keys never file it under a
/// preparation its bed did not have.
pub fn scene_as_run(metadata: &Metadata) -> BTreeMap<String, String> {
    let mut scene = metadata.get(SCENE).cloned().unwrap_or_default();
    let source = bed_source(metadata);
    if source == BED_SOURCE_CSV || metadata.contains_key(BED) {
        scene.retain(|k, _| !k.starts_with(PREPARATION_ONLY_PREFIX));
    }
    if let Some(bed) = metadata.get(BED) {
        for (key, value) in bed {
            if let Some(key) = key.strip_prefix(BED_PREPARATION_PREFIX).filter(|k| k.starts_with(PREPARATION_ONLY_PREFIX)) {
                scene.insert(key.to_string(), value.clone());
            }
        }
    }
    scene.insert(SCENE_BED_SOURCE.into(), source.into());
    scene
}

/// What makes two recordings the same impact: what it starts from — the bed at launch (its
/// content hash, `run.bed_content_sha256`, discs and springs to the bit; for recordings made
/// before it, the bed file's SHA-256) — and what it does: every value of the scene as run
/// except those that only label or made the bed (the seed, the preparation's `settle.*` keys,
/// the bed's source), which the bed's content already fixes. So two runs on one CSV bed are one
/// impact whatever seeds they say; a run on a CSV export of a bed recording is the same impact
/// as one on the recording only if the export starts from the same state — a CSV carries no
/// springs and no angles, so a settled bed's export is another bed. `None` without a bed hash.
pub fn content_key(metadata: &Metadata) -> Option<String> {
    let run = metadata.get(RUN)?;
    let bed = run.get(BED_CONTENT_SHA256).or_else(|| run.get("bed_sha256"))?;
    let labels = |k: &str| k == SCENE_SEED || k == SCENE_BED_SOURCE || k.starts_with(PREPARATION_ONLY_PREFIX);
    let scene = metadata.get(SCENE).map(|s| s.iter().filter(|(k, _)| !labels(k)).map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(";"));
    Some(format!("{bed}|{}", scene.unwrap_or_default()))
}

/// One recording given to a tool that counts impacts: its file, its [`content_key`] and, if it
/// is not a whole run, why ([`incomplete`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunCopy<'a> {
    /// The file as given.
    pub file: &'a str,
    /// Its impact's identity (bed content and scene), if it has one.
    pub key: Option<String>,
    /// Why it is not a whole run (sliced, recovered, interrupted, cut, failed, resumed tail).
    pub partial: Option<String>,
}

/// The identity rule: which recordings count, and why each other one is left out. One impact
/// counts once, however many copies of it are given and in whatever order: a whole recording
/// is preferred to any partial copy (sliced, recovered, cut, interrupted), and among equals the
/// first file by name. A partial recording is left out for what it is unless `include_partial`,
/// and a copy of a kept impact is named with the file kept. `None` for a recording that counts.
pub fn count_once(copies: &[RunCopy<'_>], include_partial: bool) -> Vec<Option<String>> {
    // The copy each key keeps: the best by (partial, file name) among those that may count.
    let mut kept: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, c) in copies.iter().enumerate() {
        let (Some(key), true) = (&c.key, include_partial || c.partial.is_none()) else { continue };
        let rank = |k: usize| (copies[k].partial.is_some(), copies[k].file);
        kept.entry(key.as_str()).and_modify(|best| if rank(i) < rank(*best) { *best = i }).or_insert(i);
    }
    copies
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if let (Some(why), false) = (&c.partial, include_partial) {
                return Some(why.clone());
            }
            match c.key.as_deref().and_then(|key| kept.get(key)) {
                Some(&k) if k != i => Some(format!("the same impact as {} (same bed, scene and speed): counted once", copies[k].file)),
                _ => None,
            }
        })
        .collect()
}

/// Scene keys whose value follows from other keys of the scene (masses, contact-derived
/// quantities, a step's checks), or is a label (`preset`): never a difference of their own.
fn derived(key: &str) -> bool {
    key == "preset"
        || key.starts_with("derived.")
        || key.ends_with(".mass_kg")
        || ["stability_limit_s", "unstable"].iter().any(|k| key == format!("time.{k}") || key == format!("settle.step.{k}"))
}

/// Whether `key` of a step (`time` or `settle.step`) follows from the step's other keys in
/// both scenes: a step both chose automatically is its N (`steps_per_contact`), its dt following
/// from N and the contacts; any other step is its dt, N following from dt and the contacts.
fn follows_from_the_step(key: &str, a: &BTreeMap<String, String>, b: &BTreeMap<String, String>) -> bool {
    ["time", "settle.step"].iter().any(|step| {
        let auto = [a, b].iter().all(|s| s.get(&format!("{step}.choice")).is_some_and(|c| c == "auto"));
        key == format!("{step}.{}", if auto { "dt_s" } else { "steps_per_contact" })
    })
}

/// Whether `key` is a contact law's stiffness or normal damping that differs between the two
/// scenes only by their `contact.stiffness_factor` (× f, × √f for dampings): it follows from
/// the factor, which is the difference.
fn follows_from_the_stiffness_factor(key: &str, a: &BTreeMap<String, String>, b: &BTreeMap<String, String>) -> bool {
    let power = if key.ends_with(".normal_stiffness_n_per_m") || key.ends_with(".tangential_stiffness_n_per_m") {
        1.0
    } else if key.ends_with(".normal_damping_n_s_per_m") {
        0.5
    } else {
        return false;
    };
    if !key.starts_with("contact.") {
        return false;
    }
    let number = |s: &BTreeMap<String, String>, k: &str| s.get(k).and_then(|v| v.parse::<f64>().ok());
    let unscaled = |s: &BTreeMap<String, String>| Some(number(s, key)? / number(s, "contact.stiffness_factor")?.powf(power));
    match (unscaled(a), unscaled(b)) {
        (Some(x), Some(y)) => number(a, "contact.stiffness_factor") != number(b, "contact.stiffness_factor") && ((x - y) / x).abs() <= 1e-12,
        _ => false,
    }
}

/// Scene keys that recordings made before them lack, with the value they had then (a run
/// recorded before bed protocols existed was poured; before the preparation options of
/// session 17, beds were of equal discs at rest, the square lattice's keys did nothing).
const ADDED_LATER: &[(&str, &str)] = &[
    ("contact.stiffness_factor", "1.0"),
    ("stop.rule", "first_descent"),
    ("settle.protocol", "pour"),
    ("bed.diameter_spread", "0.0"),
    ("settle.initial_velocity_rms_m_per_s", "0.0"),
    ("settle.square_lattice_spacing_m", "0.001195"),
    ("settle.square_lattice_offset_m", "0.00005"),
];

/// Scene keys that recordings made before them lack, with the key whose value they had then
/// (the preparation used the contacts' friction).
const ADDED_LATER_AS: &[(&str, &str)] = &[
    ("settle.bed_bed_friction_coefficient", "contact.bed_bed.friction_coefficient"),
    ("settle.wall_friction_coefficient", "contact.wall.friction_coefficient"),
];

/// A scene key's value, with the value a recording made before the key existed had.
fn scene_value<'a>(scene: &'a BTreeMap<String, String>, key: &str) -> Option<&'a str> {
    scene
        .get(key)
        .map(String::as_str)
        .or_else(|| ADDED_LATER.iter().find(|(k, _)| *k == key).map(|(_, v)| *v))
        .or_else(|| ADDED_LATER_AS.iter().find(|(k, _)| *k == key).and_then(|(_, from)| scene.get(*from).map(String::as_str)))
}

/// Scene keys that do nothing in both scenes: a lattice's own keys when neither bed starts on
/// that lattice, the rest rule's when neither run stops by it.
fn inert(key: &str, a: &BTreeMap<String, String>, b: &BTreeMap<String, String>) -> bool {
    let protocol_of_key = match key {
        "settle.lattice_jitter" => "lattice_drop",
        "settle.square_lattice_spacing_m" | "settle.square_lattice_offset_m" => "square_lattice_drop",
        // The rest rule's own keys, when neither run stops by it.
        "stop.rest_speed_m_per_s" | "stop.rest_window_s" => {
            return [a, b].iter().all(|s| scene_value(s, "stop.rule") != Some("rest"));
        }
        _ => return false,
    };
    [a, b].iter().all(|s| scene_value(s, "settle.protocol") != Some(protocol_of_key))
}

/// A difference between the scenes of two runs: the key and its two values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneDifference {
    /// The `scene` metadata key.
    pub key: String,
    /// Its value in the first run (`absent` when it has none).
    pub first: String,
    /// Its value in the second run.
    pub second: String,
}

/// The scene keys that the grouping key `group_by` (a `plunge-stats --group-by` value) lets
/// differ between groups.
pub fn keys_of_grouping(group_by: &str) -> Vec<String> {
    match group_by {
        "projectile_diameter_m" => vec!["projectile.radius_m".into()],
        "projectile_density_kg_per_m3" => vec!["projectile.density_kg_per_m3".into()],
        other => other.strip_prefix("scene.").map(|k| vec![k.to_string()]).unwrap_or_default(),
    }
}

/// The first key in which the `scene` records of two runs differ, other than the impact
/// speed, the seed, the keys in `allowed` and the keys that follow from others; a step that
/// both scenes chose automatically (`time.choice = "auto"`) follows from the contacts too.
/// `None` when they are the same experiment.
pub fn scene_difference(first: &Metadata, second: &Metadata, allowed: &[String]) -> Option<SceneDifference> {
    scene_differences(first, second, allowed).into_iter().next()
}

/// Every key in which the `scene` records of two runs differ, as [`scene_difference`] counts
/// differences, the bed protocol first and the others in key order.
pub fn scene_differences(first: &Metadata, second: &Metadata, allowed: &[String]) -> Vec<SceneDifference> {
    let (a, b) = (&scene_as_run(first), &scene_as_run(second));
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    // The bed protocol first: it is what makes the lattice's own keys matter.
    keys.sort_by(|x, y| (*x != "settle.protocol").cmp(&(*y != "settle.protocol")).then(x.cmp(y)));
    keys.dedup();
    keys.into_iter()
        .filter(|key| *key != SCENE_IMPACT_SPEED && *key != SCENE_SEED && !derived(key) && !allowed.contains(key) && !inert(key, a, b))
        .filter(|key| !follows_from_the_step(key, a, b) && !follows_from_the_stiffness_factor(key, a, b))
        .filter(|key| scene_value(a, key) != scene_value(b, key))
        .map(|key| SceneDifference { key: key.clone(), first: scene_value_or_absent(a, key), second: scene_value_or_absent(b, key) })
        .collect()
}

/// A `scene` key's value in a recording's metadata (with the value recordings made before
/// the key existed had), or `absent`.
pub fn scene_value_of(metadata: &Metadata, key: &str) -> String {
    scene_value_or_absent(&scene_as_run(metadata), key)
}

fn scene_value_or_absent(scene: &BTreeMap<String, String>, key: &str) -> String {
    scene_value(scene, key).unwrap_or("absent").to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metadata(records: &[(&str, &[(&str, &str)])]) -> Metadata {
        records
            .iter()
            .map(|(name, keys)| (name.to_string(), keys.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()))
            .collect()
    }

    #[test]
    fn each_kind_of_partial_run_is_named() {
        let complete = metadata(&[(RUN, &[("kind", "impact")]), (OUTCOME, &[("stop_reason", "arrested")])]);
        assert_eq!(incomplete(&complete, StopReason::Arrested), None);
        // A time cap or the floor is a complete run (stats counts it as not arrested).
        assert_eq!(incomplete(&complete, StopReason::NotArrested), None);
        let reason = |m: &Metadata, stop| incomplete(m, stop).expect("incomplete");
        assert!(reason(&complete, StopReason::Interrupted).starts_with("interrupted"));
        let failed = metadata(&[(RUN, &[("kind", "impact")]), (OUTCOME, &[(ERROR, "blew up at step 7")])]);
        assert_eq!(reason(&failed, StopReason::Arrested), "failed: blew up at step 7");
        let sliced = metadata(&[(RUN, &[]), (SLICE, &[(SLICE_RECOVERED, "false")])]);
        assert!(reason(&sliced, StopReason::Arrested).starts_with("sliced"));
        let recovered = metadata(&[(RUN, &[]), (SLICE, &[(SLICE_RECOVERED, "true")])]);
        assert!(reason(&recovered, StopReason::Arrested).starts_with("recovered"));
        let resumed = metadata(&[(RUN, &[(RESUMED_AT_STEP, "1200"), ("bed_file", "cut.mcap")])]);
        assert_eq!(reason(&resumed, StopReason::Arrested), "resumed from cut.mcap at step 1200: its samples start there (the tail an older plunge resume wrote)");
        // A recording cut before its end has no outcome record.
        let cut = metadata(&[(RUN, &[("kind", "impact")])]);
        assert!(reason(&cut, StopReason::NotArrested).starts_with("no outcome record"));
        // A bed is described only when it settled.
        let settled = metadata(&[(RUN, &[("kind", "prepare")]), (OUTCOME, &[("stop_reason", "settled")])]);
        assert_eq!(unsettled_bed(&settled), None);
        let stopped = metadata(&[(RUN, &[("kind", "prepare")]), (OUTCOME, &[("stop_reason", "interrupted")])]);
        assert!(unsettled_bed(&stopped).expect("refused").contains("did not settle"));
        assert!(unsettled_bed(&metadata(&[(RUN, &[("kind", "prepare")])])).expect("refused").starts_with("no outcome record"));
        assert_eq!(unsettled_bed(&complete), None);
    }

    #[test]
    fn the_same_bed_and_scene_is_the_same_impact() {
        let run = |bed: &str, speed: &str| metadata(&[(RUN, &[("bed_sha256", bed)]), (SCENE, &[("projectile.impact_speed_m_per_s", speed)])]);
        assert_eq!(content_key(&run("ab", "35")), content_key(&run("ab", "35")));
        assert_ne!(content_key(&run("ab", "35")), content_key(&run("ab", "36")));
        assert_ne!(content_key(&run("ab", "35")), content_key(&run("cd", "35")));
        assert_eq!(content_key(&metadata(&[(RUN, &[])])), None);
    }

    /// The identity rule's table of cases: what one impact is, and what never merges.
    #[test]
    fn identity_is_what_the_impact_starts_from_and_does() {
        let base: &[(&str, &str)] = &[
            ("seed", "1"),
            ("projectile.impact_speed_m_per_s", "20"),
            ("projectile.radius_m", "0.0015"),
            ("contact.bed_bed.normal_stiffness_n_per_m", "1241.9"),
            ("time.dt_s", "5e-8"),
            ("settle.protocol", "pour"),
        ];
        let run = |bed: &str, changes: &[(&str, &str)], source: Option<&str>| {
            let mut scene: BTreeMap<&str, &str> = base.iter().copied().collect();
            scene.extend(changes.iter().copied());
            let scene: Vec<(&str, &str)> = scene.into_iter().collect();
            let mut records: Vec<(&str, &[(&str, &str)])> = vec![(RUN, &[]), (SCENE, &scene)];
            let bed_record: Vec<(&str, &str)> = source.map(|s| vec![(BED_SOURCE, s)]).unwrap_or_default();
            if source.is_some() {
                records.push((BED, &bed_record));
            }
            let mut m = metadata(&records);
            m.get_mut(RUN).expect("run").insert(BED_CONTENT_SHA256.into(), bed.into());
            content_key(&m).expect("a key")
        };
        let one = run("ab", &[], Some("csv"));
        let same: [(&str, String); 4] = [
            ("another seed (a CSV bed's is a label)", run("ab", &[("seed", "7")], Some("csv"))),
            ("another claimed preparation of the same bed", run("ab", &[("settle.protocol", "lattice_drop")], Some("csv"))),
            ("the same starting state from a bed recording", run("ab", &[], Some("recording"))),
            ("a recording made before the bed record", run("ab", &[], None)),
        ];
        for (case, key) in same {
            assert_eq!(key, one, "{case}: the same impact");
        }
        let different: [(&str, String); 5] = [
            ("another bed (another preparation, or the springs a CSV lacks)", run("cd", &[], Some("csv"))),
            ("another speed", run("ab", &[("projectile.impact_speed_m_per_s", "35")], Some("csv"))),
            ("another projectile", run("ab", &[("projectile.radius_m", "0.002")], Some("csv"))),
            ("another contact", run("ab", &[("contact.bed_bed.normal_stiffness_n_per_m", "4967.6")], Some("csv"))),
            ("another step", run("ab", &[("time.dt_s", "2.5e-8")], Some("csv"))),
        ];
        for (case, key) in different {
            assert_ne!(key, one, "{case}: another impact");
        }
    }

    /// The scene as run: the preparation's keys are the bed's; a CSV bed has none.
    #[test]
    fn the_scene_as_run_takes_the_preparation_from_the_bed() {
        let scene: &[(&str, &str)] = &[("settle.protocol", "pour"), ("bed.count", "60")];
        let on = |bed: &[(&str, &str)], bed_file: &str| scene_as_run(&metadata(&[(SCENE, scene), (BED, bed), (RUN, &[("bed_file", bed_file)])]));
        let recording = on(&[(BED_SOURCE, BED_SOURCE_RECORDING), ("preparation.settle.protocol", "lattice_drop"), ("preparation.bed.count", "60")], "b.mcap");
        assert_eq!(recording.get("settle.protocol").map(String::as_str), Some("lattice_drop"));
        assert_eq!(recording.get(SCENE_BED_SOURCE).map(String::as_str), Some("recording"));
        let csv = on(&[(BED_SOURCE, BED_SOURCE_CSV)], "b.csv");
        assert_eq!((csv.get("settle.protocol"), csv.get("bed.count").map(String::as_str)), (None, Some("60")));
        // Before the bed record: a CSV bed file is known by its name, a recording keeps its scene.
        let old_csv = scene_as_run(&metadata(&[(SCENE, scene), (RUN, &[("bed_file", "old.CSV")])]));
        assert_eq!((old_csv.get("settle.protocol"), old_csv.get(SCENE_BED_SOURCE).map(String::as_str)), (None, Some("csv")));
        let old = scene_as_run(&metadata(&[(SCENE, scene), (RUN, &[("bed_file", "old.mcap")])]));
        assert_eq!(old.get("settle.protocol").map(String::as_str), Some("pour"));
        assert!(!bed_preparation_recorded(&metadata(&[(SCENE, scene)])));
    }

    fn scene(keys: &[(&str, &str)]) -> Metadata {
        metadata(&[(SCENE, keys)])
    }

    #[test]
    fn scenes_may_differ_in_speed_seed_grouping_key_and_derived_values_only() {
        let base = [("bed.count", "2050"), ("projectile.radius_m", "0.0015"), ("projectile.mass_kg", "1.7e-5"), ("time.choice", "given"), ("time.dt_s", "5e-8")];
        let with = |changes: &[(&'static str, &'static str)]| {
            let mut keys: BTreeMap<&str, &str> = base.iter().copied().collect();
            keys.extend(changes.iter().copied());
            scene(&keys.into_iter().collect::<Vec<_>>())
        };
        let a = with(&[(SCENE_IMPACT_SPEED, "35"), (SCENE_SEED, "1")]);
        assert_eq!(scene_difference(&a, &with(&[(SCENE_IMPACT_SPEED, "65"), (SCENE_SEED, "4"), ("derived.bed_bed.restitution", "0.3")]), &[]), None);
        let other_bed = with(&[("bed.count", "60")]);
        let difference = scene_difference(&a, &other_bed, &[]).expect("bed.count differs");
        assert_eq!(difference, SceneDifference { key: "bed.count".into(), first: "2050".into(), second: "60".into() });
        // Another projectile: a difference unless the grouping is by its size.
        let bigger = with(&[("projectile.radius_m", "0.003"), ("projectile.mass_kg", "7e-5")]);
        assert_eq!(scene_difference(&a, &bigger, &[]).map(|d| d.key), Some("projectile.radius_m".into()));
        assert_eq!(scene_difference(&a, &bigger, &keys_of_grouping("projectile_diameter_m")), None);
        // A given step is an input; an automatic one follows from the contacts.
        assert_eq!(scene_difference(&a, &with(&[("time.dt_s", "1e-7")]), &[]).map(|d| d.key), Some("time.dt_s".into()));
        // An automatic step is its N: the same N on other contacts is one step choice; another
        // N is another step, whatever dt it gives (issue 35: N = 50 and 100 once merged).
        let auto = |dt, n| with(&[("time.choice", "auto"), ("time.dt_s", dt), ("time.steps_per_contact", n)]);
        assert_eq!(scene_difference(&auto("5e-8", "100.0"), &auto("1e-7", "100.0"), &[]), None);
        let other_n = scene_difference(&auto("5e-8", "100.0"), &auto("1e-7", "50.0"), &[]).expect("another N");
        assert_eq!((other_n.key.as_str(), other_n.first.as_str(), other_n.second.as_str()), ("time.steps_per_contact", "100.0", "50.0"));
        // A given step is its dt, whatever N it gives.
        let given = |dt, n| with(&[("time.choice", "given"), ("time.dt_s", dt), ("time.steps_per_contact", n)]);
        assert_eq!(scene_difference(&given("5e-8", "100.0"), &given("5e-8", "90.0"), &[]), None);
        // Laws scaled by contact.stiffness_factor differ by the factor alone.
        let stiff = |f: f64, k: f64, c: f64| scene(&[("contact.stiffness_factor", &f.to_string()), ("contact.bed_bed.normal_stiffness_n_per_m", &k.to_string()), ("contact.bed_bed.normal_damping_n_s_per_m", &c.to_string())]);
        let (k, c) = (1241.946, 0.021066965963327);
        let differences: Vec<String> = scene_differences(&stiff(1.0, k, c), &stiff(16.0, k * 16.0, c * 4.0), &[]).into_iter().map(|d| d.key).collect();
        assert_eq!(differences, ["contact.stiffness_factor"]);
        let differences: Vec<String> = scene_differences(&stiff(1.0, k, c), &stiff(16.0, k * 17.0, c * 4.0), &[]).into_iter().map(|d| d.key).collect();
        assert_eq!(differences, ["contact.bed_bed.normal_stiffness_n_per_m", "contact.stiffness_factor"], "a law that differs beyond the factor is named");
        // A key only one run has is a difference too.
        let extra = with(&[("options.lever_arm", "contact_point")]);
        assert_eq!(scene_difference(&a, &extra, &[]).map(|d| (d.first, d.second)), Some(("absent".into(), "contact_point".into())));
        assert_eq!(keys_of_grouping("scene.contact.bed_bed.friction_coefficient"), vec!["contact.bed_bed.friction_coefficient".to_string()]);
    }

    /// Every order of a list of copies (Heap's algorithm).
    fn orders<T: Clone>(items: &[T]) -> Vec<Vec<T>> {
        fn heap<T: Clone>(k: usize, a: &mut Vec<T>, out: &mut Vec<Vec<T>>) {
            if k <= 1 {
                out.push(a.clone());
                return;
            }
            for i in 0..k {
                heap(k - 1, a, out);
                let j = if k % 2 == 0 { i } else { 0 };
                a.swap(j, k - 1);
            }
        }
        let mut out = Vec::new();
        heap(items.len(), &mut items.to_vec(), &mut out);
        out
    }

    /// The identity rule's table: each case a set of copies and, per file, the file it counts
    /// as (`Some(itself)`: counted; `Some(other)`: a copy of it; `None`: left out as partial),
    /// checked in every order of the command line.
    #[test]
    fn one_impact_counts_once_in_every_order() {
        let copy = |file: &'static str, key: Option<&str>, partial: bool| RunCopy { file, key: key.map(String::from), partial: partial.then(|| format!("{file} is partial")) };
        type Case = (&'static str, Vec<RunCopy<'static>>, bool, Vec<(&'static str, Option<&'static str>)>);
        let cases: Vec<Case> = vec![
            ("a slice before its whole run", vec![copy("slice.mcap", Some("k"), true), copy("whole.mcap", Some("k"), false)], false,
             vec![("slice.mcap", None), ("whole.mcap", Some("whole.mcap"))]),
            ("recovered and interrupted copies", vec![copy("rec.mcap", Some("k"), true), copy("int.mcap", Some("k"), true), copy("z-whole.mcap", Some("k"), false)], false,
             vec![("rec.mcap", None), ("int.mcap", None), ("z-whole.mcap", Some("z-whole.mcap"))]),
            ("two whole copies: the first by name", vec![copy("b.mcap", Some("k"), false), copy("a.mcap", Some("k"), false)], false,
             vec![("b.mcap", Some("a.mcap")), ("a.mcap", Some("a.mcap"))]),
            ("partials included: the whole one still wins", vec![copy("a-slice.mcap", Some("k"), true), copy("b-whole.mcap", Some("k"), false)], true,
             vec![("a-slice.mcap", Some("b-whole.mcap")), ("b-whole.mcap", Some("b-whole.mcap"))]),
            ("only a partial copy, included", vec![copy("slice.mcap", Some("k"), true)], true, vec![("slice.mcap", Some("slice.mcap"))]),
            ("different impacts never merge", vec![copy("a.mcap", Some("k1"), false), copy("b.mcap", Some("k2"), false), copy("c.mcap", None, false)], false,
             vec![("a.mcap", Some("a.mcap")), ("b.mcap", Some("b.mcap")), ("c.mcap", Some("c.mcap"))]),
        ];
        for (name, copies, include_partial, expected) in cases {
            for order in orders(&copies) {
                let verdicts = count_once(&order, include_partial);
                for (c, verdict) in order.iter().zip(&verdicts) {
                    let want = expected.iter().find(|(f, _)| *f == c.file).expect("listed").1;
                    let got = match verdict {
                        None => Some(c.file),
                        Some(why) if why.starts_with("the same impact as ") => order.iter().map(|o| o.file).find(|f| why.contains(&format!("as {f} "))),
                        Some(_) => None,
                    };
                    assert_eq!(got, want, "{name}: {} in order {:?}: {verdict:?}", c.file, order.iter().map(|o| o.file).collect::<Vec<_>>());
                }
            }
        }
    }

    #[test]
    fn a_run_recorded_before_bed_protocols_was_poured_and_a_pours_jitter_does_nothing() {
        let old = scene(&[("bed.count", "2050")]);
        let poured = scene(&[("bed.count", "2050"), ("settle.protocol", "pour"), ("settle.lattice_jitter", "1.0")]);
        assert_eq!(scene_difference(&old, &poured, &[]), None);
        let jittered_less = scene(&[("bed.count", "2050"), ("settle.protocol", "pour"), ("settle.lattice_jitter", "0.5")]);
        assert_eq!(scene_difference(&poured, &jittered_less, &[]), None);
        let lattice = scene(&[("bed.count", "2050"), ("settle.protocol", "lattice_drop"), ("settle.lattice_jitter", "1.0")]);
        let difference = scene_difference(&old, &lattice, &[]).expect("another protocol");
        assert_eq!((difference.key.as_str(), difference.first.as_str(), difference.second.as_str()), ("settle.protocol", "pour", "lattice_drop"));
        let lattice_less = scene(&[("bed.count", "2050"), ("settle.protocol", "lattice_drop"), ("settle.lattice_jitter", "0.5")]);
        assert_eq!(scene_difference(&lattice, &lattice_less, &[]).map(|d| d.key), Some("settle.lattice_jitter".into()));
    }
}
