//! What a recording records of its bed (metadata record `bed`, `plunge_schemas::metadata::BED`):
//! where the bed came from, the preparation that settled it and its structure. The structure
//! is computed as `plunge-stats --bed-structure` computes it from a recording's frames (the
//! discs' single-precision positions, the same function), so that the recorded and the
//! recomputed numbers are the same bits and a study of many runs need not read their frames.

use std::collections::BTreeMap;

use plunge::physics::DiscSpec;
use plunge_schemas::metadata::{BED_DEFINES_BED, BED_PREPARATION_PREFIX, BED_SOURCE, BED_SOURCE_CSV, BED_SOURCE_PREPARED, BED_SOURCE_RECORDING, SCENE_SEED};
use plunge_tools::analysis::structure::bed_structure;

/// The `bed` record of a bed recording: its source (`prepared`) and the settled bed's structure.
pub fn of_prepared(discs: &[DiscSpec], width_m: f64) -> BTreeMap<String, String> {
    with_structure(BED_SOURCE_PREPARED, discs, width_m)
}

/// The `bed` record of a run on a bed recording whose scene (flattened) is `bed_scene`: the
/// preparation keys of that scene (those of `preparation_keys`, and the seed) and the bed's
/// structure.
pub fn of_recording(bed_scene: &BTreeMap<String, String>, preparation_keys: impl Fn(&str) -> bool, discs: &[DiscSpec], width_m: f64) -> BTreeMap<String, String> {
    let mut record = with_structure(BED_SOURCE_RECORDING, discs, width_m);
    for (key, value) in bed_scene.iter().filter(|(k, _)| preparation_keys(k) || *k == SCENE_SEED) {
        record.insert(format!("{BED_PREPARATION_PREFIX}{key}"), value.clone());
    }
    record
}

/// The `bed` record of a run on a CSV bed: its source, whether it defined the scene's bed
/// (`--bed-defines-bed`), and its structure.
pub fn of_csv(discs: &[DiscSpec], width_m: f64, defines_bed: bool) -> BTreeMap<String, String> {
    let mut record = with_structure(BED_SOURCE_CSV, discs, width_m);
    record.insert(BED_DEFINES_BED.into(), defines_bed.to_string());
    record
}

/// A record with `source` and the structure of `discs` in a box `width_m` wide (none when no
/// disc lies far enough from the walls and the top to count).
fn with_structure(source: &str, discs: &[DiscSpec], width_m: f64) -> BTreeMap<String, String> {
    // As recorded: a frame holds f32 positions and radii.
    let single = |f: fn(&DiscSpec) -> f64| discs.iter().map(|d| f(d) as f32).collect::<Vec<f32>>();
    let (x, y, r) = (single(|d| d.position_m.x), single(|d| d.position_m.y), single(|d| d.radius_m));
    let mut record: BTreeMap<String, String> = [(BED_SOURCE.to_string(), source.to_string())].into();
    if let Some(structure) = bed_structure(&x, &y, &r, width_m, |_| true) {
        record.extend(structure.metadata_keys());
    }
    record
}
