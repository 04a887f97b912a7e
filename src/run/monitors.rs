//! What an impact has observed since its launch, as a checkpoint carries it.

use plunge_format::descent::DescentState;

/// An impact's running monitors after a step's observation: the stop rule's state and the
/// extremes and sums its summary reports. A run resumed from a checkpoint that carries them
/// stops and reports as the uninterrupted run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactMonitors {
    /// The first-descent stop rule.
    pub descent: DescentState,
    /// The extremes and sums of the summary.
    pub since_launch: SinceLaunch,
}

/// What an impact keeps since its launch for its summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinceLaunch {
    /// Largest upward acceleration of the projectile so far (m/s²).
    pub peak_deceleration_m_per_s2: f64,
    /// Largest overlap / smaller radius of its pair so far.
    pub max_overlap_ratio: f64,
    /// Total energy of the ledger at launch (J).
    pub launch_total_energy_j: f64,
    /// Σ over the observed steps of the bed discs asleep (disc-steps).
    pub asleep_disc_steps: u64,
}
