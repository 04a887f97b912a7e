//! Scene selection and overrides shared by every subcommand.

use std::path::PathBuf;

use anyhow::Context;
use plunge::scene::file::{ProjectileFile, SceneFile, SettleFile, StopFile};
use plunge::scene::settings::{self, Setting};
use plunge::scene::Scene;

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
    /// Set any scene field by its dotted name, as the scene file and the recorded `scene`
    /// metadata spell it (units in the name): `--set contact.bed_bed.friction_coefficient=0.3`,
    /// `--set contact.stiffness_factor=16`, `--set settle.protocol=lattice_drop`. Repeatable;
    /// applied after the scene file, in order; VALUE is read and validated as the file's would be.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Flags that override the impact's fields of the scene.
#[derive(clap::Args, Debug, Clone)]
pub struct ImpactOverrides {
    /// Impact speed in m/s, > 0 (overrides `projectile.impact_speed_m_per_s`; paper default 35).
    #[arg(long = "impact-speed-m-per-s", short = 'v', allow_hyphen_values = true, value_parser = positive_speed)]
    pub impact_speed_m_per_s: Option<f64>,
    /// Time cap of an impact run in s (overrides `stop.time_cap_s`; default 0.01).
    #[arg(long = "time-cap-s")]
    pub time_cap_s: Option<f64>,
}

/// The `--set KEY=VALUE` texts of a command line, parsed (an error names the flag's text).
pub(super) fn parse_settings(texts: &[String]) -> anyhow::Result<Vec<Setting>> {
    texts.iter().map(|text| Setting::parse(text).with_context(|| format!("--set {text}"))).collect()
}

/// A launch speed: a finite number > 0 (m/s). A value starting with `-` is taken as the value (a negative number), refused
/// by this rule, not read as flags.
pub(super) fn positive_speed(text: &str) -> Result<f64, String> {
    let v: f64 = text.parse().map_err(|e| format!("{text:?} is not a number: {e}"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("the impact speed must be a finite number > 0 m/s (got {text})"))
    }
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
        self.choice.load_with(Some(&self.impact), None)
    }

    /// The validated scene with the flags applied and the preparation (`[settle]`) of a bed's
    /// scene file in place of its own: a run takes its bed's preparation as it takes its seed.
    pub fn load_on_preparation(&self, settle: Option<SettleFile>) -> anyhow::Result<Scene> {
        self.choice.load_with(Some(&self.impact), Some(settle))
    }
}

impl SceneChoice {
    /// The validated scene with the seed applied.
    pub fn load(&self) -> anyhow::Result<Scene> {
        self.load_with(None, None)
    }

    fn load_with(&self, impact: Option<&ImpactOverrides>, preparation: Option<Option<SettleFile>>) -> anyhow::Result<Scene> {
        let settings = parse_settings(&self.set)?;
        let mut file = settings::apply(SceneFile::read(self.scene.as_deref())?, &settings)?;
        if let Some(settle) = preparation {
            file.settle = settle;
        }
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
