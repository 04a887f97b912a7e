//! Projectile samples taken during an impact run.

use glam::DVec2;
use serde::Serialize;

use crate::physics::StepView;

/// The projectile's state at one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProjectileSample {
    /// Step index.
    pub step: u64,
    /// Time since launch (s).
    pub time_s: f64,
    /// Centre position (m).
    pub position_m: DVec2,
    /// Velocity (m/s).
    pub velocity_m_per_s: DVec2,
    /// Orientation (rad).
    pub angle_rad: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_per_s: f64,
    /// Net contact force on the projectile (N).
    pub contact_force_n: DVec2,
    /// Net contact torque (N·m).
    pub contact_torque_n_m: f64,
    /// Bed discs touching it.
    pub contact_count: u32,
    /// Depth of its lowest point below the surface (m).
    pub depth_m: f64,
}

impl ProjectileSample {
    /// The sample of projectile `index` in `view`, with depth measured from `surface_m`.
    pub fn from_view(view: &StepView<'_>, index: usize, surface_m: f64) -> Self {
        let p = view.particles;
        Self {
            step: view.step,
            time_s: view.time_s,
            position_m: p.position_m[index],
            velocity_m_per_s: p.velocity_m_per_s[index],
            angle_rad: p.angle_rad[index],
            omega_rad_per_s: p.omega_rad_per_s[index],
            contact_force_n: p.contact_force_n[index],
            contact_torque_n_m: p.contact_torque_n_m[index],
            contact_count: view.tally.projectile_contact_count,
            depth_m: surface_m - (p.position_m[index].y - p.radius_m[index]),
        }
    }

    /// CSV header matching [`ProjectileSample::csv_row`].
    pub const CSV_HEADER: &'static str = "step,time_s,x_m,y_m,vx_m_per_s,vy_m_per_s,angle_rad,omega_rad_per_s,fx_n,fy_n,torque_n_m,contact_count,depth_m";

    /// One CSV row, numbers in round-trip form.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.step,
            self.time_s,
            self.position_m.x,
            self.position_m.y,
            self.velocity_m_per_s.x,
            self.velocity_m_per_s.y,
            self.angle_rad,
            self.omega_rad_per_s,
            self.contact_force_n.x,
            self.contact_force_n.y,
            self.contact_torque_n_m,
            self.contact_count,
            self.depth_m
        )
    }
}
