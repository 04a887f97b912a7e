//! Built-in presets. `paper` is Table 1 of the reference paper, converted to SI from its
//! dimensionless values with d = 1 mm, ρ = 1000 kg/m³ and g = 9.81 m/s².

use super::file::{
    BedFile, BoxFile, ContactsFile, GravityFile, LawFile, ModelFile, ProjectileFile, SceneFile, SettleFile,
    SleepFile, StopFile, TimeFile, WallName,
};
use crate::physics::{CoulombLimit, LeverArm};
use plunge_format::descent::StopRule;

/// Table 1 of the paper, dimensionless, and the scales that make it SI.
pub mod table1 {
    /// Length scale: the bed particle diameter (m).
    pub const LENGTH_M: f64 = 1.0e-3;
    /// Density scale (kg/m³).
    pub const DENSITY_KG_PER_M3: f64 = 1.0e3;
    /// Gravity scale (m/s²).
    pub const GRAVITY_M_PER_S2: f64 = 9.81;
    /// Number of bed discs.
    pub const BED_COUNT: i64 = 2050;
    /// Projectile diameter / d (the paper's reference projectile is 3 mm; its table's "1" is
    /// a typo contradicted by the text).
    pub const PROJECTILE_DIAMETER: f64 = 3.0;
    /// Projectile density / ρ.
    pub const PROJECTILE_DENSITY: f64 = 2.5;
    /// Box width / d.
    pub const BOX_WIDTH: f64 = 50.0;
    /// k_n,pp / (ρ g d²).
    pub const KN_PP: f64 = 1.266e5;
    /// c_n,pp / (ρ g^½ d^2.5).
    pub const CN_PP: f64 = 2.127e2;
    /// k_t,pp / (ρ g d²).
    pub const KT_PP: f64 = 1.266e5;
    /// μ particle–particle.
    pub const MU_PP: f64 = 0.1;
    /// k_n,pw / (ρ g d²).
    pub const KN_PW: f64 = 1.506e5;
    /// c_n,pw / (ρ g^½ d^2.5).
    pub const CN_PW: f64 = 2.01e2;
    /// k_t,pw / (ρ g d²).
    pub const KT_PW: f64 = 3.006e4;
    /// μ particle–wall.
    pub const MU_PW: f64 = 0.1;
    /// |g_y| / g (the table's 0.8 is read as a misprint for 1).
    pub const GRAVITY_Y: f64 = 1.0;
    /// Δt · sqrt(g / d).
    pub const DT: f64 = 5.17e-6;

    /// Stiffness scale ρ g d² (N/m).
    pub fn stiffness_n_per_m() -> f64 {
        DENSITY_KG_PER_M3 * GRAVITY_M_PER_S2 * LENGTH_M * LENGTH_M
    }
    /// Damping scale ρ g^½ d^2.5 (N·s/m).
    pub fn damping_n_s_per_m() -> f64 {
        DENSITY_KG_PER_M3 * GRAVITY_M_PER_S2.sqrt() * LENGTH_M.powf(2.5)
    }
    /// Time scale sqrt(d / g) (s).
    pub fn time_s() -> f64 {
        (LENGTH_M / GRAVITY_M_PER_S2).sqrt()
    }
    /// Velocity scale sqrt(g d) (m/s).
    pub fn velocity_m_per_s() -> f64 {
        (GRAVITY_M_PER_S2 * LENGTH_M).sqrt()
    }
}

/// Names of the built-in presets.
pub const PRESET_NAMES: [&str; 1] = ["paper"];

/// The preset called `name`, if there is one.
pub fn preset(name: &str) -> Option<SceneFile> {
    (name == "paper").then(paper)
}

/// Table 1 of the paper in SI, with the choices the table leaves open.
pub fn paper() -> SceneFile {
    use table1::*;
    let law = |kn: f64, cn: f64, kt: f64, mu: f64| LawFile {
        normal_stiffness_n_per_m: Some(kn * stiffness_n_per_m()),
        normal_damping_n_s_per_m: Some(cn * damping_n_s_per_m()),
        tangential_stiffness_n_per_m: Some(kt * stiffness_n_per_m()),
        friction_coefficient: Some(mu),
    };
    SceneFile {
        preset: Some("paper".into()),
        seed: Some(1),
        bed: Some(BedFile {
            count: Some(BED_COUNT),
            diameter_m: Some(LENGTH_M),
            density_kg_per_m3: Some(DENSITY_KG_PER_M3),
            diameter_spread: Some(0.0),
        }),
        projectile: Some(ProjectileFile {
            diameter_m: Some(PROJECTILE_DIAMETER * LENGTH_M),
            density_kg_per_m3: Some(PROJECTILE_DENSITY * DENSITY_KG_PER_M3),
            impact_speed_m_per_s: Some(35.0),
            impact_x_m: None,
            impact_angle_rad: Some(0.0),
            start_gap_m: Some(0.05 * LENGTH_M),
            contact: None,
        }),
        container: Some(BoxFile {
            width_m: Some(BOX_WIDTH * LENGTH_M),
            height_m: Some(80.0 * LENGTH_M),
            walls: Some(vec![WallName::Bottom, WallName::Left, WallName::Right]),
        }),
        gravity: Some(GravityFile { acceleration_m_per_s2: Some(vec![0.0, -GRAVITY_Y * GRAVITY_M_PER_S2]) }),
        model: Some(ModelFile {
            thickness_m: None,
            attractive_normal: Some(false),
            coulomb_limit: Some(CoulombLimit::Total),
            lever_arm: Some(LeverArm::Radius),
        }),
        contact: Some(ContactsFile {
            bed_bed: Some(law(KN_PP, CN_PP, KT_PP, MU_PP)),
            wall: Some(law(KN_PW, CN_PW, KT_PW, MU_PW)),
            stiffness_factor: Some(1.0),
        }),
        time: Some(TimeFile {
            dt_s: Some(DT * time_s()),
            steps_per_contact: None,
            allow_unstable_dt: Some(false),
            skin_m: Some(0.2 * LENGTH_M),
        }),
        settle: Some(SettleFile {
            steps_per_contact: Some(20.0),
            kinetic_energy_per_disc_j: Some(1.0e-12),
            quiet_time_s: Some(0.05),
            max_time_s: Some(3.0),
            protocol: Some(crate::bed::Protocol::Pour),
            pour_packing_fraction: Some(0.35),
            lattice_jitter: Some(1.0),
            // The LAMMPS beds' square lattice (issue 25): 1.195 d apart, offsets up to ±0.05 d.
            square_lattice_spacing_m: Some(1.195 * LENGTH_M),
            square_lattice_offset_m: Some(0.05 * LENGTH_M),
            initial_velocity_rms_m_per_s: Some(0.0),
            bed_bed_friction_coefficient: None,
            wall_friction_coefficient: None,
        }),
        stop: Some(StopFile {
            time_cap_s: Some(0.01),
            arrest_velocity_fraction: Some(0.01),
            arrest_window_s: Some(2.0e-4),
            rule: Some(StopRule::FirstDescent),
            rest_speed_m_per_s: Some(1.0e-3),
            rest_window_s: Some(1.0e-3),
            overlap_warning_ratio: Some(0.1),
        }),
        sleep: Some(SleepFile {
            enabled: Some(false),
            speed_m_per_s: Some(1.0e-3),
            force_ratio: Some(0.05),
            calm_time_s: Some(2.0e-4),
        }),
    }
}
