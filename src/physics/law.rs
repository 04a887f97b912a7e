//! The Cundall–Strack contact law: a damped linear normal spring and a tangential spring
//! in series with a Coulomb slider, evaluated for one contact at a time.
//!
//! Conventions that change results (all documented in `docs/physics.md`):
//! - The normal force is `F_n = k_n·δ − c_n·v_n` with a constant dashpot `c_n` and `v_n` the
//!   normal relative velocity (positive when separating). By default it is clamped at zero, so a
//!   contact never pulls ([`ContactOptions::attractive_normal`] lifts the clamp). The clamp
//!   raises the restitution above `exp(−ζπ/√(1−ζ²))`; both cases have exact formulas
//!   (see `scene::derived`).
//! - In 2D the tangent is one direction, `t = ẑ × n`, so the tangential spring is a signed
//!   scalar length along `t`: it turns rigidly with the contact normal, which is what the 3D
//!   "project onto the new tangent plane and rescale" rule does.
//! - The spring grows by the contact point's slip velocity × dt, then `F_t = −k_t·ξ`. If
//!   `|F_t| > μ·F_cap` the force is set to `μ·F_cap` and the spring to `−F_t/k_t`, where
//!   `F_cap` is the total normal force (spring + dashpot) by default, as LAMMPS does, or the
//!   elastic part only ([`CoulombLimit::Elastic`]).
//! - The spring resets to zero when the discs separate (δ ≤ 0); the energy it held is booked as
//!   friction loss.
//! - The lever arm of a pair's friction torque is the radius by default, as in LAMMPS's
//!   `gran/*` pair styles and `fix wall/gran` ([`LeverArm::Radius`]); LAMMPS's `pair granular`
//!   uses r − δ/2 ([`LeverArm::ContactPoint`]; walls keep r). The slip velocity uses the radii
//!   either way. The radii stay meaningful under the paper's very large overlaps, where
//!   r − δ/2 of a bed grain can turn negative.
//! - With an attractive normal force allowed, the Coulomb cap of a pulling contact is zero by
//!   default; [`CoulombLimit::TotalMagnitude`] uses |F_n| as LAMMPS does.

use glam::DVec2;

/// Constants of one kind of contact (bed–bed, projectile–bed or disc–wall).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// Normal spring stiffness k_n (N/m).
    pub normal_stiffness_n_per_m: f64,
    /// Normal dashpot coefficient c_n (N·s/m), constant for the pair type.
    pub normal_damping_n_s_per_m: f64,
    /// Tangential spring stiffness k_t (N/m).
    pub tangential_stiffness_n_per_m: f64,
    /// Coulomb friction coefficient μ (dimensionless).
    pub friction_coefficient: f64,
}

/// Which normal force caps the tangential force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoulombLimit {
    /// |F_t| ≤ μ·(k_n δ − c_n v_n), the total normal force (LAMMPS's choice; the default).
    Total,
    /// |F_t| ≤ μ·k_n δ, the elastic part only.
    Elastic,
    /// |F_t| ≤ μ·|k_n δ − c_n v_n|: as `Total`, but a pulling contact (possible only with
    /// an attractive normal force) keeps a cap, as in LAMMPS `pair granular`.
    TotalMagnitude,
}

/// Where a pair contact's tangential force acts for the torque it exerts on each disc.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeverArm {
    /// At the radius r (LAMMPS `gran/*` and `fix wall/gran`; the default).
    #[default]
    Radius,
    /// At the middle of the overlap, r − δ/2 from each centre (LAMMPS `pair granular`).
    /// Walls keep r. The slip velocity still uses r, so the torques do more (or less) work
    /// than the slip: [`ContactTally::lever_arm_work_j`] books the difference.
    ContactPoint,
}

impl LeverArm {
    /// Distance from a disc's centre to where a pair contact's tangential force acts (m).
    #[inline(always)]
    pub fn pair_arm_m(self, radius_m: f64, overlap_m: f64) -> f64 {
        match self {
            LeverArm::Radius => radius_m,
            LeverArm::ContactPoint => radius_m - 0.5 * overlap_m,
        }
    }
}

/// Model conventions shared by every contact.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactOptions {
    /// Whether the normal force may become attractive at the end of a contact (default false).
    pub attractive_normal: bool,
    /// Which normal force caps the tangential force.
    pub coulomb_limit: CoulombLimit,
    /// Lever arm of the friction torque of pair contacts.
    pub lever_arm: LeverArm,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self { attractive_normal: false, coulomb_limit: CoulombLimit::Total, lever_arm: LeverArm::Radius }
    }
}

/// Energy booked by the contact kernel during one force evaluation (J; the dissipation is
/// already multiplied by dt).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactTally {
    /// Energy stored in normal and tangential springs (J).
    pub elastic_j: f64,
    /// Energy dissipated by the normal dashpots during this step (J).
    pub dissipated_normal_j: f64,
    /// Energy dissipated by Coulomb sliding and springs released at separation (J).
    pub dissipated_friction_j: f64,
    /// Work done on the discs by pair friction torques beyond the work the slip accounts for
    /// (J; nonzero only with [`LeverArm::ContactPoint`]).
    pub lever_arm_work_j: f64,
    /// Largest overlap divided by the smaller radius of its pair.
    pub max_overlap_ratio: f64,
    /// Number of touching pairs (walls included).
    pub contact_count: u32,
    /// Number of bed discs touching the projectile.
    pub projectile_contact_count: u32,
}

impl ContactTally {
    /// Adds another tally into this one.
    pub fn merge(&mut self, other: &ContactTally) {
        self.elastic_j += other.elastic_j;
        self.dissipated_normal_j += other.dissipated_normal_j;
        self.dissipated_friction_j += other.dissipated_friction_j;
        self.lever_arm_work_j += other.lever_arm_work_j;
        self.max_overlap_ratio = self.max_overlap_ratio.max(other.max_overlap_ratio);
        self.contact_count += other.contact_count;
        self.projectile_contact_count += other.projectile_contact_count;
    }
}

/// Geometry and kinematics of one touching contact, as the kernel needs them.
#[derive(Clone, Copy, Debug)]
pub struct ContactState {
    /// Unit normal, pointing from the first body to the second.
    pub normal: DVec2,
    /// Overlap δ > 0 (m).
    pub overlap_m: f64,
    /// Normal relative velocity of the second body w.r.t. the first (m/s, positive separating).
    pub normal_velocity_m_per_s: f64,
    /// Tangential slip velocity of the second body's contact point w.r.t. the first's, along
    /// `ẑ × normal` (m/s).
    pub slip_velocity_m_per_s: f64,
    /// 1 / (smaller radius) of the pair (1/m), for the overlap monitor.
    pub inv_smaller_radius_per_m: f64,
}

/// Force of one contact on its second body: normal and tangential components along
/// `normal` and `ẑ × normal` (N). The first body gets the opposite force.
#[derive(Clone, Copy, Debug)]
pub struct ContactForce {
    /// Normal component (N, positive = repulsive).
    pub normal_n: f64,
    /// Tangential component along `ẑ × normal` (N).
    pub tangential_n: f64,
}

impl ContactLaw {
    /// Whether the law has a tangential force (μ > 0 and k_t > 0). Without one, the kernel is
    /// compiled without the tangential spring ([`ContactLaw::force`] with `FRICTION = false`).
    pub fn has_friction(&self) -> bool {
        self.friction_coefficient > 0.0 && self.tangential_stiffness_n_per_m > 0.0
    }

    /// Evaluates the law for a touching contact, advancing the tangential `spring_m` by one
    /// step of `dt_s` and booking energy into `tally`. With `FRICTION = false` (for a law
    /// without [`ContactLaw::has_friction`]) there is no tangential force and the spring stays 0.
    #[inline(always)]
    pub fn force<const FRICTION: bool>(
        &self,
        options: ContactOptions,
        contact: &ContactState,
        spring_m: &mut f64,
        dt_s: f64,
        tally: &mut ContactTally,
    ) -> ContactForce {
        let elastic_normal_n = self.normal_stiffness_n_per_m * contact.overlap_m;
        let mut normal_n =
            elastic_normal_n - self.normal_damping_n_s_per_m * contact.normal_velocity_m_per_s;
        if !options.attractive_normal {
            normal_n = normal_n.max(0.0);
        }
        // Work of the non-elastic part of the normal force: (F_n − k_n δ)·dδ/dt·dt.
        tally.dissipated_normal_j -=
            (normal_n - elastic_normal_n) * contact.normal_velocity_m_per_s * dt_s;

        if !FRICTION {
            tally.elastic_j += 0.5 * elastic_normal_n * contact.overlap_m;
            tally.max_overlap_ratio =
                tally.max_overlap_ratio.max(contact.overlap_m * contact.inv_smaller_radius_per_m);
            tally.contact_count += 1;
            return ContactForce { normal_n, tangential_n: 0.0 };
        }
        let kt = self.tangential_stiffness_n_per_m;
        let mut spring = *spring_m + contact.slip_velocity_m_per_s * dt_s;
        let mut tangential_n = -kt * spring;
        let cap_normal_n = match options.coulomb_limit {
            CoulombLimit::Total => normal_n,
            CoulombLimit::Elastic => elastic_normal_n,
            CoulombLimit::TotalMagnitude => normal_n.abs(),
        };
        let cap_n = self.friction_coefficient * cap_normal_n.max(0.0);
        if tangential_n.abs() > cap_n {
            let capped_n = cap_n.copysign(tangential_n);
            // The spring energy above the cap is lost in the slider.
            tally.dissipated_friction_j += 0.5 * (kt * spring * spring - capped_n * capped_n / kt);
            tangential_n = capped_n;
            spring = if kt > 0.0 { -capped_n / kt } else { 0.0 };
        }
        *spring_m = spring;

        tally.elastic_j +=
            0.5 * (elastic_normal_n * contact.overlap_m + kt * spring * spring);
        tally.max_overlap_ratio =
            tally.max_overlap_ratio.max(contact.overlap_m * contact.inv_smaller_radius_per_m);
        tally.contact_count += 1;
        ContactForce { normal_n, tangential_n }
    }

    /// [`ContactLaw::force`] on a copy of the spring (which is returned unchanged to its
    /// owner), for a force that must not advance the contact's history: a sleeping disc's
    /// held load, a recorded contact force.
    pub fn force_on_copy(
        &self,
        options: ContactOptions,
        contact: &ContactState,
        mut spring_m: f64,
        dt_s: f64,
        tally: &mut ContactTally,
    ) -> ContactForce {
        if self.has_friction() {
            self.force::<true>(options, contact, &mut spring_m, dt_s, tally)
        } else {
            self.force::<false>(options, contact, &mut spring_m, dt_s, tally)
        }
    }

    /// Books the energy of a spring released when its contact opens and resets it.
    #[inline(always)]
    pub fn release(&self, spring_m: &mut f64, tally: &mut ContactTally) {
        if *spring_m != 0.0 {
            tally.dissipated_friction_j +=
                0.5 * self.tangential_stiffness_n_per_m * *spring_m * *spring_m;
            *spring_m = 0.0;
        }
    }
}
