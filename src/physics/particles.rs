//! Structure-of-arrays store of the discs: state, constants and the force accumulators.

use glam::DVec2;

/// One disc's initial state and constants, used to build a [`Particles`] store.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscSpec {
    /// Centre position (m).
    pub position_m: DVec2,
    /// Centre velocity (m/s).
    pub velocity_m_per_s: DVec2,
    /// Orientation (rad, counter-clockwise).
    pub angle_rad: f64,
    /// Angular velocity (rad/s, counter-clockwise).
    pub omega_rad_per_s: f64,
    /// Radius (m).
    pub radius_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
}

impl DiscSpec {
    /// A disc at rest at `position_m` (no spin, angle 0).
    pub fn at_rest(position_m: DVec2, radius_m: f64, mass_kg: f64) -> Self {
        Self { position_m, velocity_m_per_s: DVec2::ZERO, angle_rad: 0.0, omega_rad_per_s: 0.0, radius_m, mass_kg }
    }

    /// Moment of inertia of a uniform disc about its centre, I = m r² / 2 (kg·m²).
    pub fn inertia_kg_m2(&self) -> f64 {
        0.5 * self.mass_kg * self.radius_m * self.radius_m
    }
}

/// All discs of a simulation, one vector per quantity, indexed by particle index.
///
/// The bed's discs come first; a projectile, if present, is the last disc
/// ([`Particles::projectile`]). Invariant: every vector has the same length, set in
/// [`Particles::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct Particles {
    /// Centre positions (m).
    pub position_m: Vec<DVec2>,
    /// Centre velocities (m/s).
    pub velocity_m_per_s: Vec<DVec2>,
    /// Orientations (rad).
    pub angle_rad: Vec<f64>,
    /// Angular velocities (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// Radii (m).
    pub radius_m: Vec<f64>,
    /// Masses (kg).
    pub mass_kg: Vec<f64>,
    /// 1 / mass (1/kg).
    pub inv_mass_per_kg: Vec<f64>,
    /// 1 / moment of inertia (1/(kg·m²)).
    pub inv_inertia: Vec<f64>,
    /// 1 / radius (1/m), used by the overlap monitor (exactly `1.0 / radius_m`: the AVX2
    /// kernel computes the same numbers from the radii).
    pub inv_radius_per_m: Vec<f64>,
    /// Net contact force of the last force evaluation (N); gravity is not included.
    pub contact_force_n: Vec<DVec2>,
    /// Net contact torque of the last force evaluation (N·m).
    pub contact_torque_n_m: Vec<f64>,
    /// Whether each disc is asleep: at rest, not integrated (see [`super::sleep`]).
    pub asleep: Vec<bool>,
    projectile: Option<usize>,
}

impl Particles {
    /// Builds the store from the bed's discs and an optional projectile (placed last).
    pub fn new(bed: &[DiscSpec], projectile: Option<DiscSpec>) -> Self {
        let all: Vec<DiscSpec> = bed.iter().copied().chain(projectile).collect();
        Self {
            position_m: all.iter().map(|d| d.position_m).collect(),
            velocity_m_per_s: all.iter().map(|d| d.velocity_m_per_s).collect(),
            angle_rad: all.iter().map(|d| d.angle_rad).collect(),
            omega_rad_per_s: all.iter().map(|d| d.omega_rad_per_s).collect(),
            radius_m: all.iter().map(|d| d.radius_m).collect(),
            mass_kg: all.iter().map(|d| d.mass_kg).collect(),
            inv_mass_per_kg: all.iter().map(|d| 1.0 / d.mass_kg).collect(),
            inv_inertia: all.iter().map(|d| 1.0 / d.inertia_kg_m2()).collect(),
            inv_radius_per_m: all.iter().map(|d| 1.0 / d.radius_m).collect(),
            contact_force_n: vec![DVec2::ZERO; all.len()],
            contact_torque_n_m: vec![0.0; all.len()],
            asleep: vec![false; all.len()],
            projectile: projectile.map(|_| bed.len()),
        }
    }

    /// Number of discs, projectile included.
    pub fn len(&self) -> usize {
        self.position_m.len()
    }

    /// True when there are no discs.
    pub fn is_empty(&self) -> bool {
        self.position_m.is_empty()
    }

    /// Number of bed discs (every disc but the projectile).
    pub fn bed_len(&self) -> usize {
        self.projectile.unwrap_or(self.len())
    }

    /// Index of the projectile, if the scene has one.
    pub fn projectile(&self) -> Option<usize> {
        self.projectile
    }

    /// The state of disc `index` as a [`DiscSpec`].
    pub fn disc(&self, index: usize) -> DiscSpec {
        DiscSpec {
            position_m: self.position_m[index],
            velocity_m_per_s: self.velocity_m_per_s[index],
            angle_rad: self.angle_rad[index],
            omega_rad_per_s: self.omega_rad_per_s[index],
            radius_m: self.radius_m[index],
            mass_kg: self.mass_kg[index],
        }
    }

    /// Moment of inertia of disc `index` (kg·m²).
    pub fn inertia_kg_m2(&self, index: usize) -> f64 {
        1.0 / self.inv_inertia[index]
    }
}

/// The read-only kinematics of the discs that a contact kernel reads.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<'a> {
    /// Centre positions (m).
    pub position_m: &'a [DVec2],
    /// Centre velocities (m/s).
    pub velocity_m_per_s: &'a [DVec2],
    /// Angular velocities (rad/s).
    pub omega_rad_per_s: &'a [f64],
    /// Radii (m).
    pub radius_m: &'a [f64],
    /// 1 / radius (1/m).
    pub inv_radius_per_m: &'a [f64],
}

/// Force and torque accumulators of the discs `first..first + force_n.len()`, which a
/// contact kernel writes (a part of them, so that several kernels can run side by side).
#[derive(Debug)]
pub struct Accumulators<'a> {
    /// Index of the first disc.
    pub first: usize,
    /// Contact forces (N).
    pub force_n: &'a mut [DVec2],
    /// Contact torques (N·m).
    pub torque_n_m: &'a mut [f64],
}

/// The [`Kinematics`] of a [`Particles`] expression, borrowing its fields one by one (so that
/// its accumulators can be borrowed mutably beside).
macro_rules! kinematics_of {
    ($p:expr) => {
        Kinematics {
            position_m: &$p.position_m,
            velocity_m_per_s: &$p.velocity_m_per_s,
            omega_rad_per_s: &$p.omega_rad_per_s,
            radius_m: &$p.radius_m,
            inv_radius_per_m: &$p.inv_radius_per_m,
        }
    };
}

impl Particles {
    /// The kinematics and sleep flags to read and every disc's accumulators to write,
    /// borrowed side by side.
    pub fn kernel_views(&mut self) -> (Kinematics<'_>, &[bool], Accumulators<'_>) {
        (
            kinematics_of!(self),
            &self.asleep,
            Accumulators { first: 0, force_n: &mut self.contact_force_n, torque_n_m: &mut self.contact_torque_n_m },
        )
    }

    /// The kinematics alone.
    pub fn kinematics(&self) -> Kinematics<'_> {
        kinematics_of!(self)
    }
}
