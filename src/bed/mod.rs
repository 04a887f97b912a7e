//! Beds: pouring discs into the box, settling them under gravity, and bed files.

pub mod csv;
pub mod pour;
pub mod settle;

pub use settle::{prepare, BedState, PrepareError, SettledBed};
