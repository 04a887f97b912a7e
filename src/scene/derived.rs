//! Quantities derived from a contact law and the two masses it joins: the damped-oscillator
//! view of a binary contact, used for the time step and for validation.
//!
//! A head-on contact obeys m_eff·δ'' = −k_n δ − c_n δ' with m_eff = m_i m_j / (m_i + m_j)
//! (m_eff = m against a wall). With ω₀ = √(k_n/m_eff), β = c_n / (2 m_eff), ζ = β/ω₀ and
//! ω = ω₀√(1−ζ²): δ(t) = (v₀/ω) e^(−βt) sin ωt.
//! - Attractive normal force allowed: the contact ends at δ = 0, t_c = π/ω, e = exp(−βπ/ω).
//! - Non-attractive (default): it ends earlier, when k_n δ + c_n δ' = 0, at
//!   ω t* = π − atan2(2βω, ω² − β²), with e = e^(−βt*)·|cos ωt* − (β/ω) sin ωt*|
//!   (Schwager & Pöschel, Granular Matter 2007).

use serde::Serialize;

use crate::physics::ContactLaw;

/// Fraction of the isolated pair's critical step that a packing takes without gaining energy.
/// A disc of a dense packing has several contacts, so its fastest mode is faster than a lone
/// pair's (√3 for the top mode of a triangular lattice of central springs). Measured on the
/// small bed at rest (tests/hard_cases.rs): 0.5 × the pair limit stays quiet for 40 ms, 0.55 ×
/// already gains energy. 0.4 leaves a margin; the paper's dt is 0.006 × the pair limit.
pub const PACKING_STABILITY_FACTOR: f64 = 0.4;

/// Damped-oscillator quantities of one pair type.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PairDerived {
    /// Effective mass of the pair (kg).
    pub effective_mass_kg: f64,
    /// Undamped natural frequency ω₀ = √(k_n / m_eff) (rad/s).
    pub natural_frequency_rad_per_s: f64,
    /// Damping ratio ζ = c_n / (2 √(k_n m_eff)).
    pub damping_ratio: f64,
    /// Damped half period π/ω: the contact time with an attractive force allowed (s).
    pub contact_time_s: f64,
    /// Duration of a head-on contact under the scene's convention (s).
    pub contact_duration_s: f64,
    /// Coefficient of normal restitution under the scene's convention.
    pub restitution: f64,
    /// Frequency of the tangential (sliding–rolling) mode √(k_t Σ(1/m + r²/I)) (rad/s).
    pub tangential_frequency_rad_per_s: f64,
    /// Largest stable velocity-Verlet step for this pair: the smaller of the damped normal
    /// limit (2/ω₀)(√(1+ζ²) − ζ) and the tangential limit 2/ω_t (s).
    pub critical_dt_s: f64,
}

/// A body of a pair: mass (kg) and radius (m); `None` stands for a wall.
pub type Body = Option<(f64, f64)>;

impl PairDerived {
    /// Quantities of `law` between disc `a` and body `b` (a disc, or a wall when `None`),
    /// for uniform discs (I = m r²/2) under the given attractive-force convention.
    pub fn new(law: &ContactLaw, a: (f64, f64), b: Body, attractive_normal: bool) -> Self {
        let (ma, _) = a;
        let effective_mass_kg = match b {
            Some((mb, _)) => ma * mb / (ma + mb),
            None => ma,
        };
        let kn = law.normal_stiffness_n_per_m;
        let omega0 = (kn / effective_mass_kg).sqrt();
        let beta = law.normal_damping_n_s_per_m / (2.0 * effective_mass_kg);
        let zeta = beta / omega0;
        let omega = omega0 * (1.0 - zeta * zeta).max(0.0).sqrt();
        let contact_time_s = std::f64::consts::PI / omega;
        let (contact_duration_s, restitution) = if attractive_normal {
            (contact_time_s, (-beta * contact_time_s).exp())
        } else {
            let phase = std::f64::consts::PI - (2.0 * beta * omega).atan2(omega * omega - beta * beta);
            let t = phase / omega;
            (t, (-beta * t).exp() * (phase.cos() - beta / omega * phase.sin()).abs())
        };
        // Tangential mode of a uniform disc: 1/m + r²/I = 3/m per body.
        let compliance = 3.0 / ma + b.map_or(0.0, |(mb, _)| 3.0 / mb);
        let tangential = (law.tangential_stiffness_n_per_m * compliance).sqrt();
        let normal_limit = 2.0 / omega0 * ((1.0 + zeta * zeta).sqrt() - zeta);
        let tangential_limit = if tangential > 0.0 { 2.0 / tangential } else { f64::INFINITY };
        Self {
            effective_mass_kg,
            natural_frequency_rad_per_s: omega0,
            damping_ratio: zeta,
            contact_time_s,
            contact_duration_s,
            restitution,
            tangential_frequency_rad_per_s: tangential,
            critical_dt_s: normal_limit.min(tangential_limit),
        }
    }

    /// Largest overlap of a head-on impact at `speed_m_per_s`, undamped estimate v·√(m_eff/k_n) (m).
    pub fn impact_overlap_m(&self, speed_m_per_s: f64) -> f64 {
        speed_m_per_s / self.natural_frequency_rad_per_s
    }
}
