//! Sweeps: a grid of impact speeds × projectile diameters × densities × bed seeds, times the
//! product of any scene keys' values (`[vary]`), expanded into a manifest of self-contained
//! jobs (one per line), so any job can run alone — on a local pool or as one task of a batch
//! array.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::names::{bed_file_name, combination_folder_name, impact_file_name};
use crate::scene::settings::Setting;

/// A sweep file (TOML). Paths are relative to the sweep file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Base scene file; default the `paper` preset.
    pub scene: Option<PathBuf>,
    /// Impact speeds (m/s).
    pub impact_speeds_m_per_s: Vec<f64>,
    /// Projectile diameters (m); default the scene's.
    #[serde(default)]
    pub projectile_diameters_m: Vec<f64>,
    /// Projectile densities (kg/m³); default the scene's.
    #[serde(default)]
    pub projectile_densities_kg_per_m3: Vec<f64>,
    /// Bed seeds: one bed is prepared per seed and shared by every impact on it.
    pub seeds: Vec<u64>,
    /// What each run records: `"analysis"` (the default) or `"full"`.
    #[serde(default)]
    pub recording: SweepRecording,
    /// Scene keys to vary, each with its values (`"contact.stiffness_factor" = [1, 4, 16]`): the
    /// sweep runs every combination with its other axes, each combination in its own folder
    /// named by its values (its own experiment), keys in name order.
    #[serde(default)]
    pub vary: BTreeMap<String, Vec<toml::Value>>,
}

/// What each run of a sweep records.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepRecording {
    /// What `plunge-stats` reads, and checkpoints to resume from: the projectile and energy
    /// samples, the particles at the start and the end; no particle frames or viewer scenes
    /// between, no contact events. `plunge-stats` gives the same statistics as from `Full`.
    #[default]
    Analysis,
    /// Everything a single `plunge run` records (frames, viewer scenes, contact events).
    Full,
}

impl SweepRecording {
    /// The recorder settings of the choice.
    pub fn options(self) -> crate::record::RecorderOptions {
        match self {
            SweepRecording::Analysis => crate::record::RecorderOptions::analysis(),
            SweepRecording::Full => crate::record::RecorderOptions::impact(),
        }
    }

    /// What a manifest line without the field meant: it was written before sweeps had a
    /// choice, when every run recorded in full.
    fn before_the_choice() -> Self {
        Self::Full
    }
}

/// One job of a sweep: everything needed to run it alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepJob {
    /// Line number in the manifest (0-based).
    pub task: usize,
    /// Base scene file (absolute), or none for the `paper` preset.
    pub scene: Option<PathBuf>,
    /// Bed seed.
    pub seed: u64,
    /// Impact speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// Projectile diameter (m), if the sweep sets it.
    pub projectile_diameter_m: Option<f64>,
    /// Projectile density (kg/m³), if the sweep sets it.
    pub projectile_density_kg_per_m3: Option<f64>,
    /// What the run records.
    #[serde(default = "SweepRecording::before_the_choice")]
    pub recording: SweepRecording,
    /// Scene fields set on top of the scene file, in order: the sweep's `--set`, then the
    /// job's `[vary]` combination.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settings: Vec<Setting>,
    /// The job's `[vary]` combination (the keys that vary and their values here); empty
    /// without `[vary]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub combination: Vec<Setting>,
    /// The bed recording this job uses (shared by the jobs of its seed).
    pub bed: PathBuf,
    /// The job's recording.
    pub output: PathBuf,
}

/// Why a sweep file is unusable.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Unreadable file.
    #[error("sweep file {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// An unreadable or malformed manifest line.
    #[error("manifest {path}, line {line}: {message}")]
    Manifest {
        /// The manifest file.
        path: String,
        /// Line number (1-based).
        line: usize,
        /// What went wrong.
        message: String,
    },
    /// An empty or invalid list.
    #[error("sweep field `{field}`: {reason}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

impl SweepFile {
    /// Reads a sweep file.
    pub fn from_path(path: &Path) -> Result<Self, SweepError> {
        let read = |message: String| SweepError::Read { path: path.display().to_string(), message };
        let text = std::fs::read_to_string(path).map_err(|e| read(e.to_string()))?;
        let mut file: SweepFile = toml::from_str(&text).map_err(|e| read(e.to_string()))?;
        if let Some(scene) = &file.scene {
            let base = path.parent().unwrap_or(Path::new("."));
            let joined = base.join(scene);
            file.scene = Some(joined.canonicalize().map_err(|e| read(format!("scene {}: {e}", joined.display())))?);
        }
        let positive = |field: &'static str, values: &[f64], required: bool| {
            if required && values.is_empty() {
                return Err(SweepError::Invalid { field, reason: "must list at least one value".into() });
            }
            match values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                Some(v) => Err(SweepError::Invalid { field, reason: format!("{v} is not a finite number > 0") }),
                None => Ok(()),
            }
        };
        positive("impact_speeds_m_per_s", &file.impact_speeds_m_per_s, true)?;
        positive("projectile_diameters_m", &file.projectile_diameters_m, false)?;
        positive("projectile_densities_kg_per_m3", &file.projectile_densities_kg_per_m3, false)?;
        if file.seeds.is_empty() {
            return Err(SweepError::Invalid { field: "seeds", reason: "must list at least one seed".into() });
        }
        // A repeated value would make two jobs write one recording.
        distinct("impact_speeds_m_per_s", &file.impact_speeds_m_per_s)?;
        distinct("projectile_diameters_m", &file.projectile_diameters_m)?;
        distinct("projectile_densities_kg_per_m3", &file.projectile_densities_kg_per_m3)?;
        distinct("seeds", &file.seeds)?;
        for (key, values) in &file.vary {
            let invalid = |reason: String| SweepError::Invalid { field: "vary", reason: format!("`{key}`: {reason}") };
            Setting::check_key(key).map_err(|e| invalid(e.to_string()))?;
            if values.is_empty() {
                return Err(invalid("must list at least one value".into()));
            }
            distinct_values(key, values)?;
        }
        Ok(file)
    }

    /// Every combination of the `[vary]` values, keys in name order, the last key fastest; one
    /// empty combination without `[vary]`.
    pub fn combinations(&self) -> Vec<Vec<Setting>> {
        let mut combinations: Vec<Vec<Setting>> = vec![Vec::new()];
        for (key, values) in &self.vary {
            combinations = combinations
                .into_iter()
                .flat_map(|base| {
                    values.iter().map(move |value| {
                        let mut next = base.clone();
                        next.push(Setting { key: key.clone(), value: value.clone() });
                        next
                    })
                })
                .collect();
        }
        combinations
    }

    /// The jobs, combination-major then seed-major (every impact on one bed together), with
    /// outputs under `out` (under `out/<combination>/` with `[vary]`); `settings` (the
    /// command line's `--set`) apply to every job, before its combination.
    pub fn jobs(&self, out: &Path, settings: &[Setting]) -> Vec<SweepJob> {
        let optional = |v: &[f64]| if v.is_empty() { vec![None] } else { v.iter().map(|x| Some(*x)).collect() };
        let mut jobs = Vec::new();
        for combination in self.combinations() {
            let folder = if combination.is_empty() { out.to_path_buf() } else { out.join(combination_folder_name(&combination)) };
            let job_settings: Vec<Setting> = settings.iter().chain(&combination).cloned().collect();
            for &seed in &self.seeds {
                for diameter in optional(&self.projectile_diameters_m) {
                    for density in optional(&self.projectile_densities_kg_per_m3) {
                        for &speed in &self.impact_speeds_m_per_s {
                            jobs.push(SweepJob {
                                task: jobs.len(),
                                scene: self.scene.clone(),
                                seed,
                                impact_speed_m_per_s: speed,
                                projectile_diameter_m: diameter,
                                projectile_density_kg_per_m3: density,
                                recording: self.recording,
                                settings: job_settings.clone(),
                                combination: combination.clone(),
                                bed: folder.join("beds").join(bed_file_name(seed)),
                                output: folder.join("runs").join(impact_file_name(seed, diameter, density, speed)),
                            });
                        }
                    }
                }
            }
        }
        jobs
    }
}

/// Refuses a `[vary]` list with a value twice.
fn distinct_values(key: &str, values: &[toml::Value]) -> Result<(), SweepError> {
    for (k, v) in values.iter().enumerate() {
        if values[..k].contains(v) {
            return Err(SweepError::Invalid { field: "vary", reason: format!("`{key}`: {v} is listed twice (two combinations would write one folder)") });
        }
    }
    Ok(())
}

/// Refuses a list with a value twice.
fn distinct<T: PartialEq + std::fmt::Display>(field: &'static str, values: &[T]) -> Result<(), SweepError> {
    for (k, v) in values.iter().enumerate() {
        if values[..k].contains(v) {
            return Err(SweepError::Invalid { field, reason: format!("{v} is listed twice (two jobs would write one recording)") });
        }
    }
    Ok(())
}

/// Refuses jobs of which two would write one recording (from a sweep file whose values print
/// alike, or an edited manifest).
pub fn check_distinct_outputs(jobs: &[SweepJob]) -> Result<(), SweepError> {
    let mut outputs: Vec<(&Path, usize)> = jobs.iter().map(|j| (j.output.as_path(), j.task)).collect();
    outputs.sort();
    match outputs.windows(2).find(|w| w[0].0 == w[1].0) {
        Some(w) => Err(SweepError::Invalid {
            field: "output",
            reason: format!("tasks {} and {} both write {}", w[0].1.min(w[1].1), w[0].1.max(w[1].1), w[0].0.display()),
        }),
        None => Ok(()),
    }
}

/// The manifest of a sweep: one [`SweepJob`] per line (JSON), line `k` being task `k`. It is the
/// source of truth of a sweep folder: tasks, status and batch arrays read it, and it may be edited.
pub struct Manifest;

impl Manifest {
    /// The manifest's place in a sweep folder.
    pub fn path(out: &Path) -> PathBuf {
        out.join("manifest.jsonl")
    }

    /// Writes the manifest atomically (a temporary file renamed into place), so that concurrent
    /// writers of the same sweep never leave a half-written manifest.
    pub fn write(out: &Path, jobs: &[SweepJob]) -> std::io::Result<()> {
        let mut text = String::new();
        for job in jobs {
            text += &serde_json::to_string(job).map_err(std::io::Error::other)?;
            text.push('\n');
        }
        plunge_format::output::PartialFile::write(&Self::path(out), text.as_bytes())
    }

    /// Reads the manifest of the sweep folder `out`; a bad line is named, and line `k` must be task `k`.
    pub fn read(out: &Path) -> Result<Vec<SweepJob>, SweepError> {
        let path = Self::path(out);
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| SweepError::Read { path: shown.clone(), message: e.to_string() })?;
        let mut jobs = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let bad = |message: String| SweepError::Manifest { path: shown.clone(), line: k + 1, message };
            let job: SweepJob = serde_json::from_str(line).map_err(|e| bad(e.to_string()))?;
            if job.task != k {
                return Err(bad(format!("task is {}, expected {k} (line k is task k, counted from 0)", job.task)));
            }
            jobs.push(job);
        }
        Ok(jobs)
    }
}

/// The distinct beds of a sweep, in manifest order, each as the first job that uses it: bed task `k`
/// prepares the `k`-th of these.
pub fn distinct_beds(jobs: &[SweepJob]) -> Vec<&SweepJob> {
    let mut beds: Vec<&SweepJob> = Vec::new();
    for job in jobs {
        if !beds.iter().any(|b| b.bed == job.bed) {
            beds.push(job);
        }
    }
    beds
}

/// Where a failed job leaves its error message, beside the recording it did not finish.
pub fn failure_note(job: &SweepJob) -> PathBuf {
    let mut name = job.output.file_name().unwrap_or_default().to_os_string();
    name.push(".failed");
    job.output.with_file_name(name)
}
