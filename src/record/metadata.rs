//! Metadata records: the validated scene as flat key/values, and the run's identity.

use std::collections::BTreeMap;

use serde::Serialize;

/// Flattens any serialisable value into dotted keys (`projectile.radius_m`)
/// with round-trip number strings; arrays are kept as JSON text.
pub fn flatten(value: &impl Serialize) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Ok(json) = serde_json::to_value(value) {
        walk("", &json, &mut out);
    }
    out
}

fn walk(prefix: &str, value: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                walk(&key, v, out);
            }
        }
        serde_json::Value::String(s) => {
            out.insert(prefix.to_string(), s.clone());
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// SHA-256 of a file's bytes, hex, to identify a bed file.
pub fn file_sha256(path: &std::path::Path) -> std::io::Result<String> {
    Ok(sha256_hex(&std::fs::read(path)?))
}

/// The [`plunge_schemas::metadata::SCENE_SHA256`] of a flattened scene: SHA-256 of its
/// `key=value` lines in key order, without the impact speed and the seed.
pub fn scene_sha256(flat_scene: &BTreeMap<String, String>) -> String {
    use plunge_schemas::metadata::{SCENE_IMPACT_SPEED, SCENE_SEED};
    let lines: String = flat_scene
        .iter()
        .filter(|(key, _)| *key != SCENE_IMPACT_SPEED && *key != SCENE_SEED)
        .map(|(key, value)| format!("{key}={value}\n"))
        .collect();
    sha256_hex(lines.as_bytes())
}

/// SHA-256 of `bytes`, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Name of the metadata record saying how a run or a bed preparation ended.
pub const OUTCOME: &str = "outcome";
/// Key of [`OUTCOME`] naming the stop reason.
pub const STOP_REASON: &str = plunge_schemas::metadata::STOP_REASON;
/// The impact stop reason the [`OUTCOME`] record of `metadata` (record name → key → value)
/// names; `None` without an outcome or for a name outside the set (a preparation's `settled`).
pub fn outcome_stop_reason(metadata: &BTreeMap<String, BTreeMap<String, String>>) -> Option<plunge_format::descent::StopReason> {
    metadata.get(OUTCOME).and_then(|o| o.get(STOP_REASON)).and_then(|r| plunge_format::descent::StopReason::parse(r))
}

/// [`STOP_REASON`] of a bed preparation that settled.
pub const SETTLED: &str = plunge_schemas::metadata::PREPARATION_STOP_REASONS[0];
/// Key of [`OUTCOME`]: the step of a settled bed's last (its bed) checkpoint.
pub const SETTLED_STEP: &str = "settled_step";

/// The [`OUTCOME`] record of a bed that settled at `step`, after `time_s` of settling, with
/// `kinetic_energy_per_disc_j` left.
pub fn settled_bed_outcome(step: u64, time_s: f64, kinetic_energy_per_disc_j: f64) -> BTreeMap<String, String> {
    [
        (STOP_REASON, SETTLED.to_string()),
        (SETTLED_STEP, step.to_string()),
        ("settle_time_s", time_s.to_string()),
        ("kinetic_energy_per_disc_j", kinetic_energy_per_disc_j.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_hash_ignores_only_the_speed_and_the_seed() {
        let scene = |speed: &str, seed: &str, count: &str| -> BTreeMap<String, String> {
            [("projectile.impact_speed_m_per_s", speed), ("seed", seed), ("bed.count", count)]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        };
        assert_eq!(scene_sha256(&scene("35", "1", "2050")), scene_sha256(&scene("65", "7", "2050")));
        assert_ne!(scene_sha256(&scene("35", "1", "2050")), scene_sha256(&scene("35", "1", "60")));
        // SHA-256 of the empty string: nothing but the speed and the seed is hashed as nothing.
        let empty = "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";
        assert_eq!(scene_sha256(&BTreeMap::from([("seed".to_string(), "3".to_string())])), empty);
    }
}
