//! 2D discrete-element physics: discs, walls, the Cundall–Strack contact law, neighbour
//! lists and the velocity-Verlet stepper. Knows nothing of scene files or recordings.

pub mod bed_blocks;
pub mod contact_forces;
pub mod contacts;
pub mod energy;
pub mod error;
pub mod forces;
// The one module allowed `unsafe` (unchecked indexing of the contact kernel; see its docs).
#[allow(unsafe_code)]
pub mod kernel;
pub mod law;
pub mod neighbours;
pub mod particles;
pub mod sink;
pub mod sleep;
pub mod stepper;
pub mod walls;

pub use contact_forces::ContactForceRecord;
pub use contacts::{ContactEvent, ContactEventKind, ContactMemory, ContactSet, PeakRecord, SpringRecord};
pub use energy::EnergyLedger;
pub use error::StepError;
pub use forces::{ForceContext, PairLaws};
pub use law::{ContactForce, ContactLaw, ContactOptions, ContactState, ContactTally, CoulombLimit, LeverArm};
pub use particles::{DiscSpec, Particles};
pub use sink::{StepSink, StepView};
pub use sleep::SleepConfig;
pub use stepper::{Stepper, StepperConfig, World};
pub use walls::Wall;
