//! Scene-file fields set by their dotted names: `--set KEY=VALUE` on the command line and the
//! `[vary]` table of a sweep file. A setting is applied to the scene file before validation,
//! so its value is read as the file would read it, checked the same way, and carried by the
//! recorded effective scene.

use serde::{Deserialize, Serialize};

use super::error::SceneError;
use super::file::SceneFile;

/// Pairs of keys of which a scene sets one: setting either drops the other (as a scene file
/// that sets one of them replaces both of its preset's).
const EXCLUSIVE: [(&str, &str); 1] = [("time.dt_s", "time.steps_per_contact")];

/// One field of the scene file set by its dotted name, e.g. `contact.bed_bed.friction_coefficient`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Setting {
    /// Dotted name of the field, as in the scene file and the recorded `scene` metadata.
    pub key: String,
    /// Its value, as a scene file would write it.
    pub value: toml::Value,
}

impl Setting {
    /// Reads `KEY=VALUE`. VALUE is TOML (`0.3`, `true`, `"pour"`, `[0.0, -9.81]`); a word that is
    /// not TOML is taken as a string, so `settle.protocol=pour` works unquoted.
    pub fn parse(text: &str) -> Result<Setting, SceneError> {
        let (key, value) = text.split_once('=').ok_or_else(|| SceneError::Invalid {
            field: text.to_string(),
            reason: "--set takes KEY=VALUE (e.g. contact.bed_bed.friction_coefficient=0.3)".into(),
        })?;
        let key = key.trim();
        Self::check_key(key)?;
        Ok(Setting { key: key.to_string(), value: value_from_text(value.trim()) })
    }

    /// A setting of `key` to `value` (a `[vary]` entry).
    pub fn new(key: &str, value: toml::Value) -> Result<Setting, SceneError> {
        Self::check_key(key)?;
        Ok(Setting { key: key.to_string(), value })
    }

    /// Refuses a key that is not a dotted name of word parts (`contact.bed_bed.friction_coefficient`).
    pub fn check_key(key: &str) -> Result<(), SceneError> {
        let well_formed = !key.is_empty()
            && key.split('.').all(|part| !part.is_empty() && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
        if well_formed {
            Ok(())
        } else {
            Err(SceneError::Invalid { field: key.to_string(), reason: "not a dotted scene key (e.g. contact.bed_bed.friction_coefficient)".into() })
        }
    }

    /// The value as a scene file writes it (`0.3`, `"pour"`), for names and labels.
    pub fn value_text(&self) -> String {
        self.value.to_string()
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.key, self.value_text())
    }
}

/// TOML text as a value; text that is not a TOML value is a string.
fn value_from_text(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("value = {text}"))
        .ok()
        .and_then(|mut table| table.remove("value"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// `file` with `settings` applied in order (a later setting of a key wins). An unknown key or a
/// value of the wrong type is refused naming the key; the values themselves are checked when
/// the scene is validated, which names the field as well.
pub fn apply(file: SceneFile, settings: &[Setting]) -> Result<SceneFile, SceneError> {
    if settings.is_empty() {
        return Ok(file);
    }
    let internal = |e: &dyn std::fmt::Display| SceneError::Parse { path: "(scene with --set)".into(), message: e.to_string() };
    let mut root = toml::Table::try_from(&file).map_err(|e| internal(&e))?;
    for setting in settings {
        for (a, b) in EXCLUSIVE {
            let other = if setting.key == a { Some(b) } else if setting.key == b { Some(a) } else { None };
            if let Some(other) = other {
                remove(&mut root, other);
            }
        }
        insert(&mut root, setting)?;
        // Each setting is checked on its own, so the error names the key that made it.
        let refused = |e: toml::de::Error| SceneError::Invalid { field: setting.key.clone(), reason: e.message().to_string() };
        root.clone().try_into::<SceneFile>().map_err(refused)?;
    }
    root.try_into::<SceneFile>().map_err(|e| internal(&e))
}

/// Sets the dotted `setting.key` in `root`, creating the tables on its way.
fn insert(root: &mut toml::Table, setting: &Setting) -> Result<(), SceneError> {
    let parts: Vec<&str> = setting.key.split('.').collect();
    let (last, path) = parts.split_last().expect("a checked key has a part");
    let mut table = root;
    for (depth, part) in path.iter().enumerate() {
        let slot = table.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = slot.as_table_mut().ok_or_else(|| SceneError::Invalid {
            field: setting.key.clone(),
            reason: format!("`{}` is a value, not a table of fields", parts[..=depth].join(".")),
        })?;
    }
    table.insert(last.to_string(), setting.value.clone());
    Ok(())
}

/// Removes the dotted `key` from `root` if it is there.
fn remove(root: &mut toml::Table, key: &str) {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().expect("a constant key has a part");
    let mut table = root;
    for part in path {
        match table.get_mut(*part).and_then(|v| v.as_table_mut()) {
            Some(t) => table = t,
            None => return,
        }
    }
    table.remove(*last);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(texts: &[&str]) -> Result<SceneFile, SceneError> {
        let settings: Vec<Setting> = texts.iter().map(|t| Setting::parse(t)).collect::<Result<_, _>>()?;
        apply(SceneFile::default(), &settings)
    }

    #[test]
    fn values_are_read_as_a_scene_file_reads_them() {
        let file = set(&["contact.bed_bed.friction_coefficient=0.3", "settle.protocol=pour", "bed.count=100", "sleep.enabled=true"]).unwrap();
        assert_eq!(file.contact.unwrap().bed_bed.unwrap().friction_coefficient, Some(0.3));
        assert_eq!(file.settle.unwrap().protocol, Some(crate::bed::Protocol::Pour));
        assert_eq!(file.bed.unwrap().count, Some(100));
        assert_eq!(file.sleep.unwrap().enabled, Some(true));
        let quoted = set(&["settle.protocol=\"lattice_drop\"", "gravity.acceleration_m_per_s2=[0.0, -1.62]"]).unwrap();
        assert_eq!(quoted.settle.unwrap().protocol, Some(crate::bed::Protocol::LatticeDrop));
        assert_eq!(quoted.gravity.unwrap().acceleration_m_per_s2, Some(vec![0.0, -1.62]));
    }

    #[test]
    fn an_unknown_key_or_a_wrong_type_is_refused_naming_the_key() {
        for (text, key) in [
            ("contact.bed_bed.frction_coefficient=0.3", "contact.bed_bed.frction_coefficient"),
            ("bed.count=many", "bed.count"),
            ("projectile.radius_m=0.001", "projectile.radius_m"),
            ("seed.x=1", "seed.x"),
            ("contact..wall=1", "contact..wall"),
            ("no_equals_sign", "no_equals_sign"),
        ] {
            match set(&[text]) {
                Err(SceneError::Invalid { field, .. }) => assert_eq!(field, key, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn a_later_setting_wins_and_a_step_replaces_the_other_kind() {
        let file = set(&["stop.time_cap_s=0.02", "stop.time_cap_s=0.03"]).unwrap();
        assert_eq!(file.stop.unwrap().time_cap_s, Some(0.03));
        let given = SceneFile {
            time: Some(super::super::file::TimeFile { dt_s: Some(1e-8), ..Default::default() }),
            ..SceneFile::default()
        };
        let auto = apply(given, &[Setting::parse("time.steps_per_contact=100").unwrap()]).unwrap();
        let time = auto.time.unwrap();
        assert_eq!((time.dt_s, time.steps_per_contact), (None, Some(100.0)));
    }
}
