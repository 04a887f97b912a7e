//! Why a step can fail.

/// A step that could not complete; the state it names is the state after the failed step.
#[derive(Debug, thiserror::Error)]
pub enum StepError<E: std::error::Error + 'static> {
    /// A position or velocity became NaN or infinite.
    #[error("non-finite state at step {step} (t = {time_s:e} s): disc {particle} has position {position_m:?} m, velocity {velocity_m_per_s:?} m/s")]
    NonFinite {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// Index of the first non-finite disc.
        particle: usize,
        /// Its position (m).
        position_m: [f64; 2],
        /// Its velocity (m/s).
        velocity_m_per_s: [f64; 2],
    },
    /// The energy ledger gained more than half of the largest active energy seen: the
    /// integration is unstable (usually dt too large for the stiffness).
    #[error("blow-up at step {step} (t = {time_s:e} s): the system gained {gain_j:e} J of energy from nowhere; fastest disc {particle} moves at {speed_m_per_s:e} m/s — the time step is too large for the contact stiffness")]
    BlowUp {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// Spurious energy gain (J).
        gain_j: f64,
        /// The fastest disc.
        particle: usize,
        /// Its speed (m/s).
        speed_m_per_s: f64,
    },
    /// A disc moved more than its radius in one step: it would pass through what it meets.
    #[error("too fast at step {step} (t = {time_s:e} s): disc {particle} moved {displacement_m:e} m in one step, more than its radius {radius_m:e} m (speed {speed_m_per_s:e} m/s) — the time step is too large for this motion")]
    TooFast {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// The disc.
        particle: usize,
        /// Its displacement in the step (m).
        displacement_m: f64,
        /// Its radius (m).
        radius_m: f64,
        /// Its speed (m/s).
        speed_m_per_s: f64,
    },
    /// A disc is wholly beyond a wall: it left the box through it.
    #[error("left the box at step {step} (t = {time_s:e} s): disc {particle} at {position_m:?} m is wholly beyond the {wall} wall")]
    LeftTheBox {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// The disc.
        particle: usize,
        /// The wall's name.
        wall: &'static str,
        /// Its position (m).
        position_m: [f64; 2],
    },
    /// The sink failed.
    #[error("step sink failed: {0}")]
    Sink(E),
}
