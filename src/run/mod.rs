//! Impact runs: place and launch the projectile over a settled bed, step until a stop rule
//! fires, and summarise.

pub mod impact;
pub mod stop;
pub mod summary;
pub mod surface;

pub use impact::{Impact, ImpactError};
pub use stop::StopReason;
pub use summary::RunSummary;
