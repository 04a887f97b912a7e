//! The scene file as written: TOML mirrored field for field, every field optional.
//!
//! A file names a `preset` (default `paper`) and overrides any of its fields. Unknown fields
//! are an error. Units are SI and part of every field name.

use serde::{Deserialize, Serialize};

use plunge_format::descent::StopRule;

/// A scene file. See `fixtures/scenes/paper.toml` for every field with its default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Name of the preset whose values this file overrides (default "paper").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Seed of the bed's random pour.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The bed's discs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed: Option<BedFile>,
    /// The projectile and how it is shot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projectile: Option<ProjectileFile>,
    /// The container.
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub container: Option<BoxFile>,
    /// Gravity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<GravityFile>,
    /// Mass model and contact conventions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelFile>,
    /// Contact laws per pair type.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactsFile>,
    /// Time step and neighbour skin of impact runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<TimeFile>,
    /// Bed preparation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<SettleFile>,
    /// Stop rules and warnings of impact runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<StopFile>,
    /// Sleeping bed discs in impact runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sleep: Option<SleepFile>,
}

impl SceneFile {
    /// Reads a scene file, or the `paper` preset's empty overlay when `path` is `None`.
    pub fn read(path: Option<&std::path::Path>) -> Result<SceneFile, super::SceneError> {
        let Some(path) = path else {
            return Ok(SceneFile::default());
        };
        let text = std::fs::read_to_string(path)
            .map_err(|source| super::SceneError::Io { path: path.display().to_string(), source })?;
        toml::from_str(&text).map_err(|e| super::SceneError::Parse { path: path.display().to_string(), message: e.to_string() })
    }
}

/// `[bed]`: mono-sized bed discs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedFile {
    /// Number of discs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<i64>,
    /// Disc diameter (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Material density (kg/m³).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_kg_per_m3: Option<f64>,
    /// Polydispersity: diameters drawn uniformly in [d(1 − s), d(1 + s)] around `diameter_m`
    /// (dimensionless, 0 ≤ s < 1; 0: equal discs), masses from the density.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_spread: Option<f64>,
}

/// `[projectile]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectileFile {
    /// Disc diameter (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Material density (kg/m³).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_kg_per_m3: Option<f64>,
    /// Speed at launch (m/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact_speed_m_per_s: Option<f64>,
    /// Horizontal position of the impact point (m); default the box centre.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact_x_m: Option<f64>,
    /// Angle of the launch velocity from straight down, positive towards +x (rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact_angle_rad: Option<f64>,
    /// Gap between the projectile's lowest point and the highest grain under it at launch (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_gap_m: Option<f64>,
    /// Contact law against bed discs; default the bed–bed law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<LawFile>,
}

/// `[box]`: an open-top box with its floor at y = 0 and its left wall at x = 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFile {
    /// Inner width (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
    /// Height of the side walls: the settled bed must fit below it (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Which walls exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walls: Option<Vec<WallName>>,
}

/// The walls a box can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallName {
    /// The floor, y = 0.
    Bottom,
    /// x = 0.
    Left,
    /// x = width.
    Right,
}

impl WallName {
    /// Its name in scene files: `bottom`, `left` or `right`.
    pub fn name(&self) -> &'static str {
        match self {
            WallName::Bottom => "bottom",
            WallName::Left => "left",
            WallName::Right => "right",
        }
    }
}

/// `[gravity]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityFile {
    /// Gravitational acceleration vector [x, y] (m/s²); read as a list so that a list of
    /// another length is refused by name rather than cut to two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration_m_per_s2: Option<Vec<f64>>,
}

/// `[model]`: mass model and contact conventions.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Thickness of every disc: m = ρ·π·r²·thickness (m); default the bed diameter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thickness_m: Option<f64>,
    /// Whether the normal force may pull at the end of a contact (default false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attractive_normal: Option<bool>,
    /// Which normal force caps friction: "total" (spring + dashpot, default; a pulling
    /// contact has no friction), "total_magnitude" (|spring + dashpot|, as LAMMPS) or "elastic".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb_limit: Option<crate::physics::CoulombLimit>,
    /// Lever arm of a pair contact's friction torque: "radius" (default) or "contact_point"
    /// (r − δ/2, as LAMMPS `pair granular`; walls keep r).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_arm: Option<crate::physics::LeverArm>,
}

/// `[contact]`: contact laws.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactsFile {
    /// Bed disc against bed disc.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed_bed: Option<LawFile>,
    /// Any disc against a wall.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall: Option<LawFile>,
    /// Every law's normal and tangential stiffness × f and normal damping × √f, the projectile's
    /// own law included (dimensionless, > 0; default 1): restitution and damping ratio stay, and
    /// contact times scale as f^−½. A stiffness ladder is one key.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_factor: Option<f64>,
}

/// One contact law.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawFile {
    /// Normal spring stiffness k_n (N/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_stiffness_n_per_m: Option<f64>,
    /// Normal dashpot coefficient c_n (N·s/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_damping_n_s_per_m: Option<f64>,
    /// Tangential spring stiffness k_t (N/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tangential_stiffness_n_per_m: Option<f64>,
    /// Coulomb friction coefficient μ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_coefficient: Option<f64>,
}

/// `[time]`: the impact run's step. Give `dt_s`, or `steps_per_contact` for dt = t_c,min / N.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeFile {
    /// A fixed time step (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_s: Option<f64>,
    /// N of the automatic step dt = t_c,min / N (t_c,min: shortest damped contact time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_contact: Option<f64>,
    /// Accept a step above the stability limit (for blow-up studies).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub allow_unstable_dt: Option<bool>,
    /// Verlet-list skin (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skin_m: Option<f64>,
}

/// `[settle]`: pouring and settling the bed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleFile {
    /// N of the settling step dt = t_c,min / N.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_contact: Option<f64>,
    /// The bed is settled when its kinetic energy per disc is below this (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kinetic_energy_per_disc_j: Option<f64>,
    /// … at every check for this long (s): a bed can be still for a moment and then
    /// rearrange.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quiet_time_s: Option<f64>,
    /// Give up settling after this much simulated time (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_time_s: Option<f64>,
    /// How the discs start: `pour` (random positions), `lattice_drop` (a jittered
    /// triangular lattice) or `square_lattice_drop` (an offset square lattice).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub protocol: Option<crate::bed::Protocol>,
    /// Area fraction of the discs in the region they are inserted into before falling.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pour_packing_fraction: Option<f64>,
    /// `lattice_drop` only: a disc's largest distance from its lattice site as a fraction of
    /// the free gap (a − 2r)/2 between neighbours (dimensionless, 0–1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lattice_jitter: Option<f64>,
    /// `square_lattice_drop` only: spacing of the square lattice (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub square_lattice_spacing_m: Option<f64>,
    /// `square_lattice_drop` only: largest random offset of a disc from its site along x and
    /// along y, each drawn uniformly in [−offset, +offset] (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub square_lattice_offset_m: Option<f64>,
    /// Random initial velocities before the drop (any protocol): the rms of each velocity
    /// component, √T with T the granular temperature ⟨v_x²⟩ = ⟨v_y²⟩, after the mean
    /// momentum is removed (m/s; 0: at rest).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_velocity_rms_m_per_s: Option<f64>,
    /// Bed–bed friction coefficient μ during the pour and settling only (the impact keeps
    /// `contact.bed_bed`'s); absent: `contact.bed_bed.friction_coefficient`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed_bed_friction_coefficient: Option<f64>,
    /// Disc–wall friction coefficient μ during the pour and settling only; absent:
    /// `contact.wall.friction_coefficient`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_friction_coefficient: Option<f64>,
}

/// `[sleep]`: bed discs at rest stop being integrated until the force on them changes
/// (impact runs only; see `physics::sleep`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleepFile {
    /// Whether bed discs may fall asleep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// A disc is calm while its speed and its rim's speed ω·r are below this (m/s) …
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_m_per_s: Option<f64>,
    /// … and its net force below half this fraction of its weight; a sleeping disc wakes when
    /// its net force exceeds this fraction of its weight (dimensionless).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_ratio: Option<f64>,
    /// A disc calm for this long falls asleep (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calm_time_s: Option<f64>,
}

/// `[stop]`: stop rules and warnings of impact runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopFile {
    /// Stop after this much simulated time after launch: "not arrested" (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_cap_s: Option<f64>,
    /// The first descent ends when v_y ≥ −fraction × impact speed …
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arrest_velocity_fraction: Option<f64>,
    /// … and stays there for this long (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arrest_window_s: Option<f64>,
    /// Which rule stops a run: `first_descent` (where the first descent ends, the default) or
    /// `rest` (at rest, out of the bed, at the floor or the cap; plunge_format::descent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rule: Option<StopRule>,
    /// Rule `rest`: at rest when the projectile's speed stays ≤ this … (m/s)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_speed_m_per_s: Option<f64>,
    /// … for this long (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_window_s: Option<f64>,
    /// Warn when an overlap exceeds this fraction of the smaller radius (model validity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub overlap_warning_ratio: Option<f64>,
}
