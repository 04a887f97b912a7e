//! Offline analysis of plunge recordings (filled by the tools issue); depends on `plunge-schemas`, never on the simulator.
