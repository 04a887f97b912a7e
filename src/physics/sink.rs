//! The observer between the stepper and whatever records or watches a run.
//!
//! The stepper is generic over its sink, so `()` (no sink) compiles to nothing.

use super::contact_forces::ContactForceRecord;
use super::contacts::{ContactEvent, ContactSet};
use super::energy::EnergyLedger;
use super::law::ContactTally;
use super::particles::Particles;

/// What a sink sees at the end of every step.
#[derive(Clone, Copy, Debug)]
pub struct StepView<'a> {
    /// Index of the step just completed (the initial state is step 0).
    pub step: u64,
    /// Simulated time at the end of the step, `step × dt` (s).
    pub time_s: f64,
    /// The time step (s).
    pub dt_s: f64,
    /// Particle state at `time_s`.
    pub particles: &'a Particles,
    /// Candidate contacts with their springs at `time_s`.
    pub contacts: &'a ContactSet,
    /// Energy ledger at `time_s`.
    pub ledger: &'a EnergyLedger,
    /// Contact monitors of the step's force evaluation.
    pub tally: &'a ContactTally,
    /// Contacts that opened or closed during the step (empty unless the sink asks for them).
    pub contact_events: &'a [ContactEvent],
    /// The force of every touching contact of the step (empty unless the sink asked for
    /// them with [`StepSink::wants_contact_forces`]).
    pub contact_forces: &'a [ContactForceRecord],
    /// Calm steps in a row of each disc towards sleeping (empty without sleeping).
    pub calm_steps: &'a [u32],
}

/// Receives every step of a simulation.
pub trait StepSink {
    /// Error the sink can fail with; it stops the run.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Whether the stepper should detect contact begins and ends for this sink (asked at
    /// every step; a sink answers the same for a whole run, since a contact's peak force is
    /// kept only while events are detected).
    fn wants_contact_events(&self) -> bool {
        false
    }

    /// Whether the step that ends at step index `step` should hand this sink the force of
    /// every touching contact ([`StepView::contact_forces`]); asked before the step's force
    /// evaluation. They cost a second pass over the contacts on those steps only.
    fn wants_contact_forces(&self, _step: u64) -> bool {
        false
    }

    /// Called once per step after the state has advanced.
    fn end_step(&mut self, view: &StepView<'_>) -> Result<(), Self::Error>;
}

impl StepSink for () {
    type Error = std::convert::Infallible;

    #[inline(always)]
    fn end_step(&mut self, _view: &StepView<'_>) -> Result<(), Self::Error> {
        Ok(())
    }
}
