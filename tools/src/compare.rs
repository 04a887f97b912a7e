//! Experiments side by side (`plunge-stats --compare`): runs grouped by their scene as run (all
//! of it but the impact speed, the seed and the projectile's size, as
//! [`provenance::scene_differences`] counts differences), each experiment named A, B, … in the
//! order of its first run. The projectile's size is a sweep axis, a group within an experiment
//! (each size its own series and fit), not an experiment. A is the baseline: every other
//! experiment is labelled by its values of the scene keys in which it differs from A, and A by
//! its own values of all those keys.

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use crate::provenance::{self, Metadata};

/// One experiment: the runs whose scenes differ in the impact speed and the seed only.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Experiment {
    /// `A`, `B`, … in the order of the experiments' first runs (`E27`, `E28`, … after `Z`).
    pub name: String,
    /// Its values of the scene keys in which it differs from the baseline A (A's: its values
    /// of every key in which another experiment differs from it); `absent` where its scene has
    /// no such key.
    pub differs_in: BTreeMap<String, String>,
    /// Its runs, as indices into the list of metadata given to [`experiments`].
    pub runs: Vec<usize>,
}

impl Experiment {
    /// Its name and up to four of its differing keys, one a line, as a figure's legend shows
    /// it (`contact.` left out of a key's name, numbers to six significant digits).
    pub fn legend_name(&self) -> String {
        const LINES: usize = 4;
        let baseline = if self.name == name(0) { " (baseline)" } else { "" };
        let mut lines = vec![format!("{}{baseline}", self.name)];
        lines.extend(self.differs_in.iter().take(LINES).map(|(key, value)| format!("{} = {}", key.trim_start_matches("contact."), readable(value))));
        if self.differs_in.len() > LINES {
            lines.push(format!("(+{} more keys)", self.differs_in.len() - LINES));
        }
        lines.join("\n")
    }

    /// Its differing keys and values on one line, numbers to six significant digits.
    pub fn description(&self) -> String {
        if self.differs_in.is_empty() {
            return "(the only experiment)".into();
        }
        self.differs_in.iter().map(|(key, value)| format!("{key} = {}", readable(value))).collect::<Vec<_>>().join(", ")
    }
}

/// The scene key of a sweep axis that groups runs within an experiment: the projectile's size.
pub const WITHIN_EXPERIMENT: &str = "projectile.radius_m";

/// The experiments of runs with these metadata, in the order of their first runs.
pub fn experiments(metadata: &[Metadata]) -> Vec<Experiment> {
    let within = [WITHIN_EXPERIMENT.to_string()];
    // The first run of each experiment stands for it.
    let mut firsts: Vec<usize> = Vec::new();
    let mut runs: Vec<Vec<usize>> = Vec::new();
    for (i, m) in metadata.iter().enumerate() {
        match firsts.iter().position(|&first| provenance::scene_difference(&metadata[first], m, &within).is_none()) {
            Some(k) => runs[k].push(i),
            None => {
                firsts.push(i);
                runs.push(vec![i]);
            }
        }
    }
    // Each experiment's differences from the baseline (the first), and the baseline's values
    // of all of them.
    let mut differs: Vec<BTreeMap<String, String>> = firsts
        .iter()
        .map(|&first| provenance::scene_differences(&metadata[firsts[0]], &metadata[first], &within).into_iter().map(|d| (d.key, d.second)).collect())
        .collect();
    let keys: BTreeSet<String> = differs.iter().flat_map(|d| d.keys().cloned()).collect();
    differs[0] = keys.into_iter().map(|key| {
        let value = provenance::scene_value_of(&metadata[firsts[0]], &key);
        (key, value)
    }).collect();
    differs
        .into_iter()
        .zip(runs)
        .enumerate()
        .map(|(k, (differs_in, runs))| Experiment { name: name(k), differs_in, runs })
        .collect()
}

/// The `k`-th experiment's name: `A`…`Z`, then `E27`, `E28`, ….
fn name(k: usize) -> String {
    match u8::try_from(k) {
        Ok(k) if k < 26 => char::from(b'A' + k).to_string(),
        _ => format!("E{}", k + 1),
    }
}

/// A metadata value for a reader: a number to six significant digits (`1241.95`, not
/// `1241.9460000000001`), anything else as it is.
fn readable(value: &str) -> String {
    match value.parse::<f64>() {
        Ok(x) if x.is_finite() && x != 0.0 => {
            let text = format!("{x:.5e}");
            let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
            let exponent: i32 = exponent.parse().unwrap_or(0);
            if (-3..6).contains(&exponent) {
                // Six significant digits at the exponent the rounding gave.
                let decimals = (5 - exponent).max(0) as usize;
                let fixed = format!("{x:.decimals$}");
                if fixed.contains('.') { fixed.trim_end_matches('0').trim_end_matches('.').to_string() } else { fixed }
            } else {
                format!("{}e{exponent}", mantissa.trim_end_matches('0').trim_end_matches('.'))
            }
        }
        _ => value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(keys: &[(&str, &str)]) -> Metadata {
        let scene = keys.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        [("scene".to_string(), scene)].into_iter().collect()
    }

    #[test]
    fn runs_group_by_scene_and_experiments_are_labelled_by_what_differs() {
        let base = [("projectile.impact_speed_m_per_s", "20"), ("seed", "1"), ("contact.bed_bed.normal_stiffness_n_per_m", "1241.9460000000001")];
        let with = |changes: &[(&'static str, &'static str)]| {
            let mut keys: BTreeMap<&str, &str> = base.iter().copied().collect();
            keys.extend(changes.iter().copied());
            scene(&keys.into_iter().collect::<Vec<_>>())
        };
        let stiff = [("contact.bed_bed.normal_stiffness_n_per_m", "4967.784"), ("contact.bed_bed.normal_damping_n_s_per_m", "0.04")];
        let runs = [
            with(&[]),
            with(&stiff),
            with(&[("seed", "2"), ("projectile.impact_speed_m_per_s", "35")]),
            with(&[stiff[0], stiff[1], ("seed", "2")]),
            with(&[("stop.time_cap_s", "0.02")]),
        ];
        let found = experiments(&runs);
        let names: Vec<&str> = found.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["A", "B", "C"]);
        assert_eq!(found.iter().map(|e| e.runs.clone()).collect::<Vec<_>>(), [vec![0, 2], vec![1, 3], vec![4]]);
        // A, the baseline, has its values of every key another experiment changed; the others
        // their values of the keys they changed.
        let keys = |k: usize| found[k].differs_in.keys().map(String::as_str).collect::<Vec<_>>();
        assert_eq!(keys(0), ["contact.bed_bed.normal_damping_n_s_per_m", "contact.bed_bed.normal_stiffness_n_per_m", "stop.time_cap_s"]);
        assert_eq!(keys(1), ["contact.bed_bed.normal_damping_n_s_per_m", "contact.bed_bed.normal_stiffness_n_per_m"]);
        assert_eq!(keys(2), ["stop.time_cap_s"]);
        assert_eq!(found[1].differs_in["contact.bed_bed.normal_damping_n_s_per_m"], "0.04");
        assert_eq!(found[0].differs_in["contact.bed_bed.normal_damping_n_s_per_m"], "absent");
        assert_eq!(
            found[0].description(),
            "contact.bed_bed.normal_damping_n_s_per_m = absent, contact.bed_bed.normal_stiffness_n_per_m = 1241.95, stop.time_cap_s = absent"
        );
        assert_eq!(found[1].legend_name(), "B\nbed_bed.normal_damping_n_s_per_m = 0.04\nbed_bed.normal_stiffness_n_per_m = 4967.78");
        assert_eq!(found[2].description(), "stop.time_cap_s = 0.02");
        assert_eq!(experiments(&runs[..1])[0].description(), "(the only experiment)");
        // Another projectile size is a group within the experiment, not an experiment.
        let sized = [with(&[]), with(&[("projectile.radius_m", "0.002")]), with(&[("projectile.radius_m", "0.002"), stiff[0]])];
        assert_eq!(experiments(&sized).iter().map(|e| e.runs.clone()).collect::<Vec<_>>(), [vec![0, 1], vec![2]]);
    }

    #[test]
    fn names_and_numbers_read_well() {
        assert_eq!((name(0), name(25), name(26)), ("A".to_string(), "Z".to_string(), "E27".to_string()));
        assert_eq!(readable("1241.9460000000001"), "1241.95");
        assert_eq!(readable("0.02106696596332751"), "0.021067");
        assert_eq!(readable("3.177965796600652e-7"), "3.17797e-7");
        assert_eq!(readable("2500000"), "2.5e6");
        assert_eq!(readable("0.1"), "0.1");
        assert_eq!(readable("0"), "0");
        assert_eq!(readable("pour"), "pour");
        assert_eq!(readable("[0.0,-9.81]"), "[0.0,-9.81]");
    }
}
