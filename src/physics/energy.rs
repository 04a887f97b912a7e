//! The energy ledger: where the energy of the system is at the end of a step, how much the
//! contacts have dissipated so far, and the work the forces did as the integrator applied it.
//!
//! Velocity Verlet kicks each disc twice with each force F_k (evaluated at x_k): half after
//! step k, half before step k + 1, from v_{k−½} to v_{k+½}, and v_k is the middle of the two.
//! So ½m(v_{k+½}² − v_{k−½}²) = F_k·v_k·dt exactly: the force's work over its impulse is its
//! value times the full-step velocity times dt (and T_k·ω_k·dt for a torque). Summed, the
//! booked works equal the change of the half-step kinetic energy, which is the full-step one
//! plus what the next half kick adds ([`EnergyLedger::half_kick_j`]): a balance that closes
//! to round-off whatever the step, against which the contacts' discrete loss (their work
//! less what their springs hold) and the laws' own dissipation can be compared.

use glam::DVec2;

/// Energy bookkeeping of the whole system (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnergyLedger {
    /// Translational kinetic energy Σ ½ m v² (J).
    pub kinetic_j: f64,
    /// Rotational kinetic energy Σ ½ I ω² (J).
    pub rotational_j: f64,
    /// Gravitational potential energy −Σ m g·x, zero at the origin (J).
    pub gravitational_j: f64,
    /// Energy stored in the contact springs, normal and tangential (J).
    pub elastic_j: f64,
    /// Energy dissipated by normal dashpots since the start (J).
    pub dissipated_normal_j: f64,
    /// Energy dissipated by Coulomb sliding (and springs released at separation) so far (J).
    pub dissipated_friction_j: f64,
    /// Kinetic energy taken from discs as they fell asleep, so far (J; zero without sleeping).
    pub slept_j: f64,
    /// Work done on the discs by pair friction torques beyond the work of the slip, so far
    /// (J; zero unless `model.lever_arm = "contact_point"`, where the torques act at r − δ/2
    /// but the slip is measured at r). An energy source of the model, not of the integration.
    pub lever_arm_work_j: f64,
    /// Work done on the discs by the contact forces and torques so far, as the integrator
    /// applied them: Σ over steps of F·v·dt + T·ω·dt at the full-step velocities (J).
    pub contact_work_j: f64,
    /// Work done by gravity so far, as the integrator applied it: Σ m g·v·dt (J).
    pub gravity_work_j: f64,
    /// What the next half kick adds to the kinetic and rotational energy with this step's
    /// forces (J): kinetic + rotational + this is the energy at the half step.
    pub half_kick_j: f64,
}

/// Sums over discs from which the booked works and the half kick follow ([`DiscWork::add`],
/// then [`DiscWork::works`]): five per-disc sums instead of three work terms each.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscWork {
    /// Σ F·v + T·ω of the contact forces and torques (W).
    power_w: f64,
    /// Σ m v (kg·m/s).
    momentum: DVec2,
    /// Σ F (N).
    force_n: DVec2,
    /// Σ |F|²/m + T²/I (N²/kg).
    force_squared_per_mass: f64,
    /// Σ m (kg).
    mass_kg: f64,
}

/// What [`DiscWork`] sums to for a step of dt (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Works {
    /// Work of the contact forces and torques over the step: Σ (F·v + T·ω)·dt (J).
    pub contact_j: f64,
    /// Work of gravity: Σ m g·v·dt (J).
    pub gravity_j: f64,
    /// What the next half kick adds to ½mv² + ½Iω² (J).
    pub half_kick_j: f64,
}

impl DiscWork {
    /// Adds a disc of mass `mass_kg` (1 / `inv_mass_per_kg`), inverse moment of inertia
    /// `inv_inertia`, at velocity `v` and spin `w` under contact force `f` and torque `t`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn add(&mut self, f: DVec2, t: f64, v: DVec2, w: f64, mass_kg: f64, inv_mass_per_kg: f64, inv_inertia: f64) {
        self.power_w += f.dot(v) + t * w;
        self.momentum += v * mass_kg;
        self.force_n += f;
        self.force_squared_per_mass += f.length_squared() * inv_mass_per_kg + t * t * inv_inertia;
        self.mass_kg += mass_kg;
    }

    /// The sums of two sets of discs.
    pub fn plus(self, o: DiscWork) -> DiscWork {
        DiscWork {
            power_w: self.power_w + o.power_w,
            momentum: self.momentum + o.momentum,
            force_n: self.force_n + o.force_n,
            force_squared_per_mass: self.force_squared_per_mass + o.force_squared_per_mass,
            mass_kg: self.mass_kg + o.mass_kg,
        }
    }

    /// The works over a step of `dt_s` under gravity `g`, and the next half kick:
    /// ½m|v + a dt/2|² − ½m|v|² = (F + mg)·v dt/2 + |F + mg|² dt²/(8m), and so for spin, with
    /// Σ|F + mg|²/m = Σ|F|²/m + 2 g·ΣF + |g|² Σm.
    pub fn works(&self, g: DVec2, dt_s: f64) -> Works {
        let gravity_power_w = g.dot(self.momentum);
        let squared = self.force_squared_per_mass + 2.0 * g.dot(self.force_n) + g.length_squared() * self.mass_kg;
        Works {
            contact_j: self.power_w * dt_s,
            gravity_j: gravity_power_w * dt_s,
            half_kick_j: 0.5 * dt_s * (self.power_w + gravity_power_w) + 0.125 * dt_s * dt_s * squared,
        }
    }
}

impl EnergyLedger {
    /// Mechanical energy: kinetic + rotational + gravitational + elastic (J).
    pub fn mechanical_j(&self) -> f64 {
        self.kinetic_j + self.rotational_j + self.gravitational_j + self.elastic_j
    }

    /// Mechanical energy plus everything dissipated, less the lever-arm work: constant for an
    /// exact integration (J).
    pub fn total_j(&self) -> f64 {
        self.mechanical_j() + self.dissipated_normal_j + self.dissipated_friction_j + self.slept_j
            - self.lever_arm_work_j
    }

    /// Energy that can move things: kinetic + rotational + elastic (J).
    pub fn active_j(&self) -> f64 {
        self.kinetic_j + self.rotational_j + self.elastic_j
    }

    /// The half-step kinetic energy (with the energy taken by sleeping) less the booked
    /// works: constant to round-off, whatever the step (J).
    pub fn work_balance_j(&self) -> f64 {
        self.kinetic_j + self.rotational_j + self.half_kick_j + self.slept_j - self.contact_work_j - self.gravity_work_j
    }
}
