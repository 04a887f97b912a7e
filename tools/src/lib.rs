//! Offline analysis of plunge recordings. Depends on `plunge-format` and `plunge-schemas`,
//! never on the simulator: everything here is computed from what a recording holds (read
//! through `plunge_format::recording`).
//!
//! - [`analysis`]: per-run statistics (depth, stop, crater, energy partition, drag-law fit);
//! - [`stats`]: ensembles (mean ± 95 % CI), power-law fits with bootstrap CIs, local slopes;
//! - [`compare`]: experiments side by side, named by the scene keys in which they differ;
//! - [`figure_file`]: SVG/PNG figures rendered in memory and written whole;
//! - [`run_plot`]: the figure of one run (depth, velocity, drag law, energy over time);
//! - [`plot`]: the paper's Figures 2 and 3 as SVG/PNG;
//! - [`provenance`]: what a recording is (complete, failed, resumed, sliced, …);
//! - [`slice`]: `plunge-slice`, filtering and salvaging recordings;
//! - [`replay`]: `plunge-replay`, decoded streams, bed state at a time, pictures.

pub mod analysis;
pub mod compare;
pub mod figure_file;
pub mod plot;
pub mod provenance;
pub mod replay;
pub mod run_plot;
pub mod slice;
pub mod stats;
