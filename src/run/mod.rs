//! Impact runs: place and launch the projectile over a settled bed, step until a stop rule
//! fires, and summarise.

pub mod identity;
pub mod impact;
pub mod monitors;
pub mod names;
pub mod summary;
pub mod sweep;
pub mod surface;

pub use impact::{Impact, ImpactError, ImpactProgress, ImpactSink};
pub use monitors::ImpactMonitors;
pub use plunge_format::descent::StopReason;
pub use summary::RunSummary;
