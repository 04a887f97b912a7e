//! Scene selection and overrides shared by every subcommand.

use std::path::PathBuf;

use anyhow::Context;
use plunge::scene::file::{ProjectileFile, SceneFile, StopFile};
use plunge::scene::{Scene, SceneError};

/// Which scene to use: a file (or the `paper` preset) and the seed of its bed.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneChoice {
    /// Scene TOML file; its fields override its preset's. Default: the `paper` preset. (No
    /// short form: in the offline tools, as in `mcap filter`, `-s` is a start time.)
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Bed seed (overrides `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Flags that override the impact's fields of the scene.
#[derive(clap::Args, Debug, Clone)]
pub struct ImpactOverrides {
    /// Impact speed in m/s (overrides `projectile.impact_speed_m_per_s`; paper default 35).
    #[arg(long = "impact-speed-m-per-s", short = 'v')]
    pub impact_speed_m_per_s: Option<f64>,
    /// Time cap of an impact run in s (overrides `stop.time_cap_s`; default 0.01).
    #[arg(long = "time-cap-s")]
    pub time_cap_s: Option<f64>,
}

/// The scene of a command that runs impacts: its choice and the impact overrides.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    #[command(flatten)]
    pub choice: SceneChoice,
    #[command(flatten)]
    pub impact: ImpactOverrides,
}

impl SceneArgs {
    /// The validated scene with the flags applied.
    pub fn load(&self) -> anyhow::Result<Scene> {
        self.choice.load_with(Some(&self.impact))
    }
}

impl SceneChoice {
    /// The validated scene with the seed applied.
    pub fn load(&self) -> anyhow::Result<Scene> {
        self.load_with(None)
    }

    fn load_with(&self, impact: Option<&ImpactOverrides>) -> anyhow::Result<Scene> {
        let mut file: SceneFile = match &self.scene {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read scene file {}", path.display()))?;
                toml::from_str(&text)
                    .map_err(|e| SceneError::Parse { path: path.display().to_string(), message: e.to_string() })?
            }
            None => SceneFile::default(),
        };
        if let Some(seed) = self.seed {
            file.seed = Some(seed);
        }
        if let Some(v) = impact.and_then(|i| i.impact_speed_m_per_s) {
            file.projectile.get_or_insert_with(ProjectileFile::default).impact_speed_m_per_s = Some(v);
        }
        if let Some(t) = impact.and_then(|i| i.time_cap_s) {
            file.stop.get_or_insert_with(StopFile::default).time_cap_s = Some(t);
        }
        Ok(Scene::try_from(file)?)
    }
}

/// The time-step choice and stability check, one line (`plunge scene` prints it on stdout,
/// commands that run it on stderr, beside their results).
pub fn step_line(label: &str, step: &plunge::scene::TimeStep) -> String {
    format!(
        "{label}: dt = {:.4e} s ({}), N = t_c/dt = {:.1}, stability limit {:.4e} s ({:.0}× dt){}",
        step.dt_s,
        step.choice.name(),
        step.steps_per_contact,
        step.stability_limit_s,
        step.stability_limit_s / step.dt_s,
        if step.unstable { " — ABOVE THE LIMIT (forced)" } else { "" }
    )
}
