//! plunge: a 2D discrete-element simulator of projectiles penetrating granular beds.
//!
//! - [`physics`]: discs, walls, contact laws, neighbour lists, the stepper (no I/O);
//! - [`scene`]: scene files → validated [`scene::Scene`] with derived quantities;
//! - [`bed`]: pouring and settling a bed, bed files;
//! - [`run`]: impact runs, stop rules and summaries;
//! - [`record`]: the MCAP recorder (a step sink) and checkpoint reading;
//! - [`output`]: output files written whole under a temporary name, never onto an input.

pub mod bed;
pub mod physics;
pub mod run;
pub mod record;
pub mod scene;
