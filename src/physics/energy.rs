//! The energy ledger: where the energy of the system is at the end of a step, and how much
//! the contacts have dissipated so far.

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
}
