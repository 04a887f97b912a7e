//! The end-of-run summary of an impact.

use serde::Serialize;

use plunge_format::descent::StopReason;

/// What an impact run reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// Launch speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// Projectile diameter (m).
    pub projectile_diameter_m: f64,
    /// Bed seed.
    pub seed: u64,
    /// Surface height under the impact point (m).
    pub surface_height_m: f64,
    /// Deepest point below the surface (m): of the first descent under stop rule
    /// `first_descent`, of the whole motion under rule `rest`.
    pub max_depth_m: f64,
    /// The same in bed-grain diameters d.
    pub max_depth_over_grain_diameter: f64,
    /// Time of the deepest point, since launch (s).
    pub time_of_max_depth_s: f64,
    /// Deepest point of the first descent below the surface (m; the impact's penetration,
    /// before any slow sinking that follows; = `max_depth_m` under rule `first_descent`).
    pub first_descent_max_depth_m: f64,
    /// Time of that point, since launch (s).
    pub time_of_first_descent_max_depth_s: f64,
    /// The projectile's upward speed when it was found rebounding (m/s; stop reason `rebounded` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exit_speed_m_per_s: Option<f64>,
    /// Time of first contact with the bed, since launch (s).
    pub first_contact_s: Option<f64>,
    /// Depth at the end of the run (m).
    pub final_depth_m: f64,
    /// Why the run ended.
    pub stop_reason: StopReason,
    /// Largest upward acceleration of the projectile (m/s²).
    pub peak_deceleration_m_per_s2: f64,
    /// Largest overlap / smaller radius of its pair over the run.
    pub max_overlap_ratio: f64,
    /// True when the max overlap ratio exceeds `stop.overlap_warning_ratio`.
    pub overlap_beyond_validity: bool,
    /// |E_total(end) − E_total(start)| / launch kinetic energy of the projectile.
    pub energy_balance_error: f64,
    /// Energy dissipated by normal dashpots (J).
    pub dissipated_normal_j: f64,
    /// Energy dissipated by friction (J).
    pub dissipated_friction_j: f64,
    /// Work of pair friction torques beyond the slip's (J; 0 unless `lever_arm = "contact_point"`).
    pub lever_arm_work_j: f64,
    /// Mean fraction of the bed discs asleep over the run's steps (0 without sleeping).
    pub mean_asleep_fraction: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Steps per shortest contact time, t_c / dt.
    pub steps_per_contact: f64,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Wall-clock time of the stepping loop (s).
    pub wall_time_s: f64,
    /// Steps per wall-clock second.
    pub steps_per_s: f64,
}
