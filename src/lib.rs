//! plunge: a 2D discrete-element simulator of projectiles penetrating granular beds.
//!
//! - [`physics`]: discs, walls, contact laws, neighbour lists, the stepper (no I/O);
//! - [`scene`]: scene files → validated [`scene::Scene`] with derived quantities;
//! - [`bed`]: pouring and settling a bed, bed files;
//! - [`run`]: impact runs, stop rules and summaries.

pub mod bed;
pub mod physics;
pub mod run;
pub mod scene;
