//! Recording flags and the recordings' metadata, shared by `prepare` and `run`.

use std::collections::BTreeMap;
use std::path::Path;

use plunge::record::metadata::flatten;
use plunge::record::{ProjectileContext, Recorder, RecorderOptions, ViewerGeometry};
use plunge::scene::{Scene, TimeStep, WallName};

/// What to record and how often (simulated seconds; 0 = every step).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RecordArgs {
    /// `/particles/state` interval in s [impact default 1e-5, prepare 2e-2].
    #[arg(long)]
    pub frame_interval_s: Option<f64>,
    /// `/particles/scene` (viewer) interval in s [impact default 2e-5, prepare 2e-2; set with
    /// --frame-interval-s to the same value unless given].
    #[arg(long)]
    pub viewer_interval_s: Option<f64>,
    /// `/projectile/state` and `/energy` interval in s [impact default 5e-7, prepare 5e-4].
    #[arg(long)]
    pub sample_interval_s: Option<f64>,
    /// Extra `/checkpoint` interval in s [impact default 1e-3 (a killed run resumes at most
    /// 1 ms back), prepare: none; `inf`: only at the start and the end].
    #[arg(long)]
    pub checkpoint_interval_s: Option<f64>,
    /// Stretch log times by this factor to watch the run at a human pace in a viewer
    /// (1000: a 2 ms impact plays in 2 s); payloads keep the exact simulated time [default 1].
    #[arg(long)]
    pub viewer_time_scale: Option<f64>,
    /// Record contact begins and ends on `/contacts` [impact default true, prepare false].
    #[arg(long)]
    pub contact_events: Option<bool>,
    /// Record the force of every touching contact (pair indices, normal, overlap in m, normal
    /// and tangential force in N; contacts held by sleeping discs left out) on
    /// `/contacts/forces` at each particle-frame step after the first, for force-chain studies
    /// [default false; ≈ 48 bytes per contact per frame].
    #[arg(long)]
    pub contact_forces: Option<bool>,
}

impl RecordArgs {
    /// The options on top of `defaults`.
    pub fn options(&self, defaults: RecorderOptions) -> anyhow::Result<RecorderOptions> {
        let mut o = defaults;
        let check = |name: &str, v: f64, positive: bool| {
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                anyhow::bail!("--{name}: must be a finite number {} (got {v})", if positive { "> 0" } else { "≥ 0" });
            }
            Ok(v)
        };
        if let Some(v) = self.frame_interval_s {
            o.frame_interval_s = check("frame-interval-s", v, false)?;
            o.viewer_interval_s = v;
        }
        if let Some(v) = self.viewer_interval_s {
            o.viewer_interval_s = check("viewer-interval-s", v, false)?;
        }
        if let Some(v) = self.sample_interval_s {
            o.sample_interval_s = check("sample-interval-s", v, false)?;
        }
        if let Some(v) = self.checkpoint_interval_s {
            o.checkpoint_interval_s = if v == f64::INFINITY { None } else { Some(check("checkpoint-interval-s", v, false)?) };
        }
        if let Some(v) = self.contact_events {
            o.contact_events = v;
        }
        if let Some(v) = self.contact_forces {
            o.contact_forces = v;
        }
        if let Some(v) = self.viewer_time_scale {
            o.viewer_time_scale = check("viewer-time-scale", v, true)?;
            anyhow::ensure!(
                o.viewer_time_scale <= MAX_VIEWER_TIME_SCALE,
                "--viewer-time-scale {v}: at most {MAX_VIEWER_TIME_SCALE:e} (log times are u64 nanoseconds; beyond it a long settling's would saturate)"
            );
        }
        Ok(o)
    }
}

/// The largest `--viewer-time-scale`: a 1 ms impact then plays in 1000 s, and the log time of
/// a settling at its longest (hours of simulated time) still fits in u64 nanoseconds.
const MAX_VIEWER_TIME_SCALE: f64 = 1e6;

/// The `run` metadata record: identity of the run.
pub fn run_metadata(kind: &str, scene: &Scene, step: &TimeStep, bed: Option<&Path>, options: &RecorderOptions) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("kind", kind.into());
    put("plunge_version", env!("CARGO_PKG_VERSION").into());
    put("seed", scene.seed.to_string());
    put(plunge_schemas::metadata::SCENE_SHA256, plunge::record::metadata::scene_sha256(&flatten(scene)));
    put("impact_speed_m_per_s", scene.projectile.impact_speed_m_per_s.to_string());
    put("projectile_diameter_m", (2.0 * scene.projectile.radius_m).to_string());
    put("projectile_density_kg_per_m3", scene.projectile.density_kg_per_m3.to_string());
    put("dt_s", step.dt_s.to_string());
    put("dt_choice", step.choice.name().into());
    put("steps_per_contact", step.steps_per_contact.to_string());
    put("stability_limit_s", step.stability_limit_s.to_string());
    put("dt_above_stability_limit", step.unstable.to_string());
    for (key, value) in recording_options(options) {
        put(key, value);
    }
    if let Some(path) = bed {
        put("bed_file", path.display().to_string());
        if let Ok(hash) = plunge::record::metadata::file_sha256(path) {
            put("bed_sha256", hash);
        }
    }
    m
}

/// The `run` metadata keys of what a recording holds and how often: with them a resumed run
/// records its continuation as its parent recorded the first part.
fn recording_options(o: &RecorderOptions) -> [(&'static str, String); 7] {
    [
        ("viewer_time_scale", o.viewer_time_scale.to_string()),
        ("frame_interval_s", o.frame_interval_s.to_string()),
        ("viewer_interval_s", o.viewer_interval_s.to_string()),
        ("sample_interval_s", o.sample_interval_s.to_string()),
        ("checkpoint_interval_s", o.checkpoint_interval_s.unwrap_or(f64::INFINITY).to_string()),
        ("contact_events", o.contact_events.to_string()),
        ("contact_forces", o.contact_forces.to_string()),
    ]
}

/// The recording options a recording's `run` metadata names ([`run_metadata`]); the file's
/// compression settings are the impact defaults (they change no message).
pub fn recorded_options(run: &BTreeMap<String, String>) -> anyhow::Result<RecorderOptions> {
    let get = |key: &str| {
        run.get(key).ok_or_else(|| anyhow::anyhow!("its run metadata has no {key} (recorded before plunge recorded its recording options)"))
    };
    let number = |key: &str| -> anyhow::Result<f64> { get(key)?.parse().map_err(|e| anyhow::anyhow!("run.{key}: {e}")) };
    let flag = |key: &str| -> anyhow::Result<bool> { get(key)?.parse().map_err(|e| anyhow::anyhow!("run.{key}: {e}")) };
    let checkpoint = number("checkpoint_interval_s")?;
    Ok(RecorderOptions {
        viewer_time_scale: number("viewer_time_scale")?,
        frame_interval_s: number("frame_interval_s")?,
        viewer_interval_s: number("viewer_interval_s")?,
        sample_interval_s: number("sample_interval_s")?,
        checkpoint_interval_s: (checkpoint != f64::INFINITY).then_some(checkpoint),
        contact_events: flag("contact_events")?,
        contact_forces: flag("contact_forces")?,
        ..RecorderOptions::impact()
    })
}

/// Starts a recording of `scene` at `path`.
pub fn create_recorder(
    path: &Path,
    scene: &Scene,
    options: RecorderOptions,
    dt_s: f64,
    projectile: Option<ProjectileContext>,
    run: BTreeMap<String, String>,
) -> anyhow::Result<Recorder> {
    create_recorder_with(path, scene, options, dt_s, projectile, vec![("scene".into(), flatten(scene)), ("run".into(), run)])
}

/// [`create_recorder`] with the given metadata records.
pub fn create_recorder_with(
    path: &Path,
    scene: &Scene,
    options: RecorderOptions,
    dt_s: f64,
    projectile: Option<ProjectileContext>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
) -> anyhow::Result<Recorder> {
    let walls = &scene.container.walls;
    let geometry = ViewerGeometry {
        width_m: scene.container.width_m,
        height_m: scene.container.height_m,
        walls: (walls.contains(&WallName::Bottom), walls.contains(&WallName::Left), walls.contains(&WallName::Right)),
        projectile: projectile.map(|p| p.index),
        hot_speed_m_per_s: scene.projectile.impact_speed_m_per_s.max(1.0),
    };
    let scene_toml = toml::to_string(&scene.effective_file)?;
    Ok(Recorder::create(
        path,
        options,
        dt_s,
        geometry,
        projectile,
        metadata,
        vec![("scene.toml".into(), "application/toml".into(), scene_toml.into_bytes())],
    )?)
}
