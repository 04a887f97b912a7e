//! Beds: pouring discs into the box, settling them under gravity, bed files, and the bounds
//! and overlap checks of a bed from a file.

pub mod bounds;
pub mod csv;
pub mod overlap;
pub mod pour;
pub mod settle;

pub use settle::{prepare, BedState, PrepareError, SettledBed};
