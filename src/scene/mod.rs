//! Scenes: the TOML file ([`file::SceneFile`]), the built-in presets, and the validated
//! [`Scene`] with its derived quantities. Nothing downstream sees the raw file.

pub mod derived;
pub mod error;
pub mod file;
pub mod preset;
pub mod settings;
pub mod step_study;
pub mod stiff_limit;
mod cost;
mod validate;

use glam::DVec2;
use serde::Serialize;

pub use derived::{PairDerived, PACKING_STABILITY_FACTOR};
pub use error::SceneError;
pub use file::{SceneFile, WallName};

use crate::physics::{ContactOptions, PairLaws, SleepConfig, Wall};
use plunge_format::descent::StopRule;

/// The bed discs: equal, or with radii spread uniformly around a mean.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BedSpec {
    /// Number of discs.
    pub count: usize,
    /// Radius (m); the mean radius of a polydisperse bed.
    pub radius_m: f64,
    /// Density (kg/m³).
    pub density_kg_per_m3: f64,
    /// Mass of a disc of radius `radius_m`, ρ·π·r²·thickness (kg).
    pub mass_kg: f64,
    /// Diameters (and radii) uniform in [r(1 − s), r(1 + s)] (dimensionless; 0: equal discs).
    pub diameter_spread: f64,
}

impl BedSpec {
    /// The largest radius a bed disc can have (m).
    pub fn largest_radius_m(&self) -> f64 {
        self.radius_m * (1.0 + self.diameter_spread)
    }

    /// The smallest radius a bed disc can have (m).
    pub fn smallest_radius_m(&self) -> f64 {
        self.radius_m * (1.0 - self.diameter_spread)
    }

    /// Mass of a bed disc of radius `radius_m`, from the density (kg): `mass_kg` scaled by the
    /// area, so that equal discs keep exactly `mass_kg`.
    pub fn mass_of_kg(&self, radius_m: f64) -> f64 {
        if radius_m == self.radius_m {
            self.mass_kg
        } else {
            self.mass_kg * (radius_m / self.radius_m).powi(2)
        }
    }
}

/// The projectile and its launch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProjectileSpec {
    /// Radius (m).
    pub radius_m: f64,
    /// Density (kg/m³).
    pub density_kg_per_m3: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Launch speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// Horizontal position of the impact point (m).
    pub impact_x_m: f64,
    /// Angle of the launch velocity from straight down, positive towards +x (rad).
    pub impact_angle_rad: f64,
    /// Gap between the projectile and the highest grain under it at launch (m).
    pub start_gap_m: f64,
}

/// The open-top box.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoxSpec {
    /// Inner width (m).
    pub width_m: f64,
    /// Side-wall height (m).
    pub height_m: f64,
    /// The walls that exist, sorted.
    pub walls: Vec<WallName>,
}

/// How the time step was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepChoice {
    /// Given in the scene as `time.dt_s`.
    Given,
    /// dt = t_c,min / N with N = `time.steps_per_contact`.
    Auto,
}

impl StepChoice {
    /// Its name in scene files and metadata: `given` or `auto`.
    pub fn name(&self) -> &'static str {
        match self {
            StepChoice::Given => "given",
            StepChoice::Auto => "auto",
        }
    }
}

/// A validated time step with its stability check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TimeStep {
    /// The step (s).
    pub dt_s: f64,
    /// How it was chosen.
    pub choice: StepChoice,
    /// N = t_c,min / dt: steps per shortest contact.
    pub steps_per_contact: f64,
    /// Largest stable step over all pair types (s).
    pub stability_limit_s: f64,
    /// True when dt is above the stability limit (only with `allow_unstable_dt`).
    pub unstable: bool,
}

/// Bed preparation parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettleSpec {
    /// The settling step.
    pub step: TimeStep,
    /// Settled when the kinetic energy per disc is below this (J).
    pub kinetic_energy_per_disc_j: f64,
    /// … continuously for this long (s).
    pub quiet_time_s: f64,
    /// Give up after this simulated time (s).
    pub max_time_s: f64,
    /// How the discs start.
    pub protocol: crate::bed::Protocol,
    /// Area fraction of the insertion region (random positions, or the lattice's).
    pub pour_packing_fraction: f64,
    /// A lattice disc's largest distance from its site over the free gap (a − 2r)/2.
    pub lattice_jitter: f64,
    /// The square lattice's spacing (m).
    pub square_lattice_spacing_m: f64,
    /// A square-lattice disc's largest offset from its site along each axis (m).
    pub square_lattice_offset_m: f64,
    /// Rms of each initial velocity component (m/s; 0: the discs start at rest).
    pub initial_velocity_rms_m_per_s: f64,
    /// Bed–bed friction coefficient during the preparation.
    pub bed_bed_friction_coefficient: f64,
    /// Disc–wall friction coefficient during the preparation.
    pub wall_friction_coefficient: f64,
}

/// Stop rules and warnings of impact runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StopSpec {
    /// Time cap after launch (s).
    pub time_cap_s: f64,
    /// Arrest when v_y ≥ −fraction × impact speed …
    pub arrest_velocity_fraction: f64,
    /// … for this long (s).
    pub arrest_window_s: f64,
    /// Which rule stops a run.
    pub rule: StopRule,
    /// Rule `rest`: at rest when the projectile's speed stays ≤ this … (m/s)
    pub rest_speed_m_per_s: f64,
    /// … for this long (s).
    pub rest_window_s: f64,
    /// Warn when an overlap exceeds this fraction of the smaller radius.
    pub overlap_warning_ratio: f64,
}

/// Sleeping bed discs in impact runs (see `physics::sleep`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SleepSpec {
    /// Whether bed discs may fall asleep.
    pub enabled: bool,
    /// Calm below this speed and rim speed (m/s).
    pub speed_m_per_s: f64,
    /// Wake above this net force / weight; calm below half of it.
    pub force_ratio: f64,
    /// Calm this long to fall asleep (s).
    pub calm_time_s: f64,
}

/// The contacts of a scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactSpec {
    /// The laws as run: the file's stiffnesses × `stiffness_factor` and its normal dampings ×
    /// √`stiffness_factor` (so restitution and damping ratio stay; contact times scale as f^−½).
    #[serde(flatten)]
    pub laws: PairLaws,
    /// The factor f applied to every law of the file (dimensionless; 1: as written).
    pub stiffness_factor: f64,
}

/// Derived quantities of every pair type.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DerivedPairs {
    /// Bed disc against bed disc.
    pub bed_bed: PairDerived,
    /// Projectile against bed disc.
    pub projectile_bed: PairDerived,
    /// Bed disc against a wall.
    pub bed_wall: PairDerived,
    /// Projectile against a wall.
    pub projectile_wall: PairDerived,
}

impl DerivedPairs {
    /// All pair types with their names, in a fixed order.
    pub fn named(&self) -> [(&'static str, &PairDerived); 4] {
        [
            ("bed_bed", &self.bed_bed),
            ("projectile_bed", &self.projectile_bed),
            ("bed_wall", &self.bed_wall),
            ("projectile_wall", &self.projectile_wall),
        ]
    }

    /// Shortest contact time π/ω over all pair types (s).
    pub fn shortest_contact_time_s(&self) -> f64 {
        self.named().iter().map(|(_, d)| d.contact_time_s).fold(f64::INFINITY, f64::min)
    }

    /// The largest accepted step (s): [`PACKING_STABILITY_FACTOR`] × the smallest critical step
    /// of an isolated pair over all pair types.
    pub fn stability_limit_s(&self) -> f64 {
        PACKING_STABILITY_FACTOR * self.named().iter().map(|(_, d)| d.critical_dt_s).fold(f64::INFINITY, f64::min)
    }
}

/// A validated scene: every parameter in SI plus the quantities derived from them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scene {
    /// The preset the file started from.
    pub preset: String,
    /// Seed of the bed's pour.
    pub seed: u64,
    /// Bed discs.
    pub bed: BedSpec,
    /// Projectile.
    pub projectile: ProjectileSpec,
    /// Box.
    #[serde(rename = "box")]
    pub container: BoxSpec,
    /// Gravity (m/s²).
    pub gravity_m_per_s2: DVec2,
    /// Disc thickness of the mass model (m).
    pub thickness_m: f64,
    /// Contact conventions.
    pub options: ContactOptions,
    /// Contact laws and their stiffness factor (under `contact`, as in the scene file, so that a
    /// recording's `scene` metadata has `contact.bed_bed.normal_stiffness_n_per_m` etc.).
    pub contact: ContactSpec,
    /// Impact-run time step.
    pub time: TimeStep,
    /// Verlet skin (m).
    pub skin_m: f64,
    /// Bed preparation.
    pub settle: SettleSpec,
    /// Stop rules.
    pub stop: StopSpec,
    /// Sleeping discs.
    pub sleep: SleepSpec,
    /// Derived pair quantities.
    pub derived: DerivedPairs,
    /// The file this scene was validated from, overlaid on its preset: every field set.
    /// Attached to recordings, it rebuilds exactly this scene.
    #[serde(skip)]
    pub effective_file: SceneFile,
}

impl Scene {
    /// Height of the region the bed starts in (m). A pour: the bed's disc area spread at
    /// `settle.pour_packing_fraction` over the box's width less one diameter, plus a diameter;
    /// a lattice (triangular or square): the top of its highest row.
    pub fn pour_height_m(&self) -> f64 {
        match self.settle.protocol {
            crate::bed::Protocol::LatticeDrop => return crate::bed::lattice::column_height_m(self),
            crate::bed::Protocol::SquareLatticeDrop => return crate::bed::square_lattice::column_height_m(self),
            crate::bed::Protocol::Pour => {}
        }
        let (r, s) = (self.bed.radius_m, self.bed.diameter_spread);
        // A radius uniform in [r(1 − s), r(1 + s)] has a mean square r²(1 + s²/3).
        let area = self.bed.count as f64 * std::f64::consts::PI * r * r * (1.0 + s * s / 3.0);
        let r_max = self.bed.largest_radius_m();
        area / (self.settle.pour_packing_fraction * (self.container.width_m - 2.0 * r_max)) + 2.0 * r_max
    }

    /// Reads and validates a scene file.
    pub fn from_path(path: &std::path::Path) -> Result<Scene, SceneError> {
        Self::try_from(SceneFile::read(Some(path))?)
    }

    /// Parses and validates scene TOML; `origin` names the source in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scene, SceneError> {
        let file: SceneFile =
            toml::from_str(text).map_err(|e| SceneError::Parse { path: origin.to_string(), message: e.to_string() })?;
        Self::try_from(file)
    }

    /// The built-in preset `name`, validated.
    pub fn preset(name: &str) -> Result<Scene, SceneError> {
        Self::try_from(SceneFile { preset: Some(name.to_string()), ..SceneFile::default() })
    }

    /// The sleeping rule of impact runs at the impact step, if the scene enables it.
    pub fn sleep_config(&self) -> Option<SleepConfig> {
        self.sleep.enabled.then(|| SleepConfig {
            speed_m_per_s: self.sleep.speed_m_per_s,
            force_ratio: self.sleep.force_ratio,
            calm_steps: (self.sleep.calm_time_s / self.time.dt_s).ceil().max(1.0) as u32,
        })
    }

    /// The walls of the box, in the order of [`Scene::container`]'s `walls`.
    pub fn walls(&self) -> Vec<Wall> {
        let [bottom, left, right] = Wall::open_box(self.container.width_m);
        self.container
            .walls
            .iter()
            .map(|w| match w {
                WallName::Bottom => bottom,
                WallName::Left => left,
                WallName::Right => right,
            })
            .collect()
    }
}

impl TryFrom<SceneFile> for Scene {
    type Error = SceneError;

    fn try_from(file: SceneFile) -> Result<Scene, SceneError> {
        validate::validate(file)
    }
}
