//! What a recording is, from its metadata: a complete impact, or something an ensemble must
//! not average as one (a failed, interrupted, resumed, sliced or recovered run), and which
//! recordings hold the same impact (the same bed, scene and speed).

use std::collections::BTreeMap;

use plunge_schemas::metadata::{ERROR, OUTCOME, RESUMED_AT_STEP, RUN, SCENE};

use crate::analysis::descent::StopReason;
use crate::slice::{SLICE_METADATA, SLICE_RECOVERED};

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
    if let Some(slice) = metadata.get(SLICE_METADATA) {
        return Some(if slice.get(SLICE_RECOVERED).is_some_and(|r| r == "true") {
            "recovered: what plunge-slice --recover salvaged of a damaged recording".into()
        } else {
            "sliced: a part of another recording (plunge-slice)".into()
        });
    }
    if let Some(step) = get(RUN, RESUMED_AT_STEP) {
        let parent = get(RUN, "bed_file").map_or("its parent", String::as_str);
        return Some(format!("resumed from {parent} at step {step}: its samples start there"));
    }
    None
}

/// What makes two recordings the same impact: the bed's SHA-256 and every scene value (the
/// speed and seed among them). `None` without a bed hash.
pub fn content_key(metadata: &Metadata) -> Option<String> {
    let bed = metadata.get(RUN)?.get("bed_sha256")?;
    let scene = metadata.get(SCENE).map(|s| s.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(";"));
    Some(format!("{bed}|{}", scene.unwrap_or_default()))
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
        let sliced = metadata(&[(RUN, &[]), (SLICE_METADATA, &[(SLICE_RECOVERED, "false")])]);
        assert!(reason(&sliced, StopReason::Arrested).starts_with("sliced"));
        let recovered = metadata(&[(RUN, &[]), (SLICE_METADATA, &[(SLICE_RECOVERED, "true")])]);
        assert!(reason(&recovered, StopReason::Arrested).starts_with("recovered"));
        let resumed = metadata(&[(RUN, &[(RESUMED_AT_STEP, "1200"), ("bed_file", "cut.mcap")])]);
        assert_eq!(reason(&resumed, StopReason::Arrested), "resumed from cut.mcap at step 1200: its samples start there");
    }

    #[test]
    fn the_same_bed_and_scene_is_the_same_impact() {
        let run = |bed: &str, speed: &str| metadata(&[(RUN, &[("bed_sha256", bed)]), (SCENE, &[("projectile.impact_speed_m_per_s", speed)])]);
        assert_eq!(content_key(&run("ab", "35")), content_key(&run("ab", "35")));
        assert_ne!(content_key(&run("ab", "35")), content_key(&run("ab", "36")));
        assert_ne!(content_key(&run("ab", "35")), content_key(&run("cd", "35")));
        assert_eq!(content_key(&metadata(&[(RUN, &[])])), None);
    }
}
