//! Random initial velocities of a bed before it falls (`settle.initial_velocity_rms_m_per_s`),
//! as LAMMPS's `velocity all create T seed mom yes` gives them: each component drawn uniformly,
//! the mean momentum removed, then every velocity scaled by one factor so that the granular
//! temperature Σ m |v|² / (m̄ · 2(N − 1)) — for equal discs the mean square of a component over
//! the 2N − 2 degrees of freedom left — is exactly the rms asked for, squared.
//!
//! Drawn on a random stream of their own, after the positions, so a bed at rest (rms 0)
//! draws nothing and keeps its bits.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::physics::DiscSpec;

/// The ChaCha8 stream the velocities are drawn from (positions use stream 0, sizes stream 2).
const VELOCITY_STREAM: u64 = 1;

/// Gives `discs` random velocities of component rms `rms_m_per_s` with zero total momentum,
/// drawn with `seed`; nothing when `rms_m_per_s` is 0 or there are fewer than two discs.
pub fn agitate(discs: &mut [DiscSpec], rms_m_per_s: f64, seed: u64) {
    if rms_m_per_s == 0.0 || discs.len() < 2 {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(VELOCITY_STREAM);
    for d in discs.iter_mut() {
        d.velocity_m_per_s = DVec2::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
    }
    let drift = centre_of_mass_velocity(discs);
    let scale = rms_m_per_s / temperature_m2_per_s2(discs).sqrt();
    for d in discs.iter_mut() {
        d.velocity_m_per_s = (d.velocity_m_per_s - drift) * scale;
    }
}

/// The velocity of the centre of mass of `discs` (m/s).
pub fn centre_of_mass_velocity(discs: &[DiscSpec]) -> DVec2 {
    let total_mass: f64 = discs.iter().map(|d| d.mass_kg).sum();
    discs.iter().map(|d| d.mass_kg * d.velocity_m_per_s).sum::<DVec2>() / total_mass
}

/// The granular temperature of `discs` as [`agitate`] sets it: Σ m |v − v̄|² / (m̄ · 2(N − 1))
/// with v̄ the velocity of the centre of mass and m̄ the mean mass (m²/s²).
pub fn temperature_m2_per_s2(discs: &[DiscSpec]) -> f64 {
    let drift = centre_of_mass_velocity(discs);
    let total_mass: f64 = discs.iter().map(|d| d.mass_kg).sum();
    let mean_mass = total_mass / discs.len() as f64;
    let twice_kinetic: f64 = discs.iter().map(|d| d.mass_kg * (d.velocity_m_per_s - drift).length_squared()).sum();
    twice_kinetic / (mean_mass * 2.0 * discs.len().saturating_sub(1) as f64)
}
