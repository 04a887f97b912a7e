//! Beds: pouring discs into the box, settling them under gravity, bed files, and the bounds
//! and overlap checks of a bed from a file.

pub mod agitation;
pub mod bounds;
pub mod csv;
pub mod fit;
pub mod lattice;
pub mod order;
pub mod overlap;
pub mod pour;
pub mod settle;
pub mod sizes;
pub mod square_lattice;

pub use settle::{prepare, BedState, PrepareError, SettledBed};

/// How the discs start before they settle under gravity (`settle.protocol`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Protocol {
    /// At rest at random, non-overlapping positions (`bed::pour`; the default).
    #[default]
    Pour,
    /// At rest on a jittered triangular lattice (`bed::lattice`).
    LatticeDrop,
    /// On a square lattice with random offsets (`bed::square_lattice`): the LAMMPS beds'.
    SquareLatticeDrop,
}

impl Protocol {
    /// Its name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Pour => "pour",
            Protocol::LatticeDrop => "lattice_drop",
            Protocol::SquareLatticeDrop => "square_lattice_drop",
        }
    }
}
