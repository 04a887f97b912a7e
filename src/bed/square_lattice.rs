//! The third way to start a bed (`settle.protocol = "square_lattice_drop"`): discs on a square
//! lattice, each moved by a seeded random offset along x and along y, dropped under gravity.
//!
//! This is the preparation of the LAMMPS beds the project compares with (issue 25): a square
//! lattice of spacing `settle.square_lattice_spacing_m` (1.195 d there: area fraction
//! π r² / a² ≈ 0.55), every disc moved by offsets drawn uniformly in
//! [−`settle.square_lattice_offset_m`, +`settle.square_lattice_offset_m`] along each axis
//! (±0.05 d there), started with random velocities (`bed::agitation`) and dropped. Scene
//! validation keeps a − 2 × offset ≥ the largest diameter, so no two discs overlap, and makes a
//! row hold at least two sites.
//!
//! Rows are centred in the box, the bottom row one offset above the floor; a row holds
//! ⌊(W − 2(r + offset)) / a⌋ + 1 sites; the last row's sites are drawn with the seed. Discs are
//! numbered row by row from the floor up and by x within a row.

use glam::DVec2;
use rand::seq::index;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::physics::DiscSpec;
use crate::scene::Scene;

/// The lattice of a scene.
struct SquareLattice {
    /// Spacing (m).
    a: f64,
    /// Largest offset along each axis (m).
    offset: f64,
    /// x of a row's first site (m).
    first_x: f64,
    /// y of the bottom row (m).
    first_y: f64,
    /// Sites of a row.
    per_row: usize,
}

impl SquareLattice {
    fn new(scene: &Scene) -> Self {
        let (a, offset) = (scene.settle.square_lattice_spacing_m, scene.settle.square_lattice_offset_m);
        let reach = scene.bed.largest_radius_m() + offset;
        let per_row = sites_per_row(scene.container.width_m, reach, a);
        let first_x = (scene.container.width_m - (per_row.max(1) - 1) as f64 * a) / 2.0;
        Self { a, offset, first_x, first_y: reach, per_row }
    }

    fn rows(&self, count: usize) -> usize {
        count.div_ceil(self.per_row.max(1))
    }
}

/// Sites in a row of the box of width `width_m` at spacing `spacing_m`, with every centre at
/// least `reach_m` (largest radius plus offset) from the side walls.
pub fn sites_per_row(width_m: f64, reach_m: f64, spacing_m: f64) -> usize {
    let span = width_m - 2.0 * reach_m;
    if span < 0.0 || !(spacing_m > 0.0) {
        return 0;
    }
    // Bounded by the caller's validation (two sites at least, a finite box).
    (span / spacing_m).floor() as usize + 1
}

/// Height of the square-lattice column of `scene`: the highest a disc's top can start (m).
pub fn column_height_m(scene: &Scene) -> f64 {
    let lattice = SquareLattice::new(scene);
    lattice.first_y + lattice.rows(scene.bed.count).saturating_sub(1) as f64 * lattice.a + lattice.offset + scene.bed.largest_radius_m()
}

/// Places `scene.bed.count` discs of the given `radii` (m, one a disc, `bed::sizes`) at rest on
/// the offset square lattice, in the order described in the module docs. The same scene and
/// seed give the same discs, bit for bit.
pub fn square_lattice_drop(scene: &Scene, radii: &[f64]) -> Vec<DiscSpec> {
    let lattice = SquareLattice::new(scene);
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let count = scene.bed.count;
    let mut sites = Vec::with_capacity(count);
    for row in 0..lattice.rows(count) {
        let y = lattice.first_y + row as f64 * lattice.a;
        let wanted = (count - sites.len()).min(lattice.per_row);
        let columns: Vec<usize> = if wanted == lattice.per_row {
            (0..wanted).collect()
        } else {
            let mut chosen = index::sample(&mut rng, lattice.per_row, wanted).into_vec();
            chosen.sort_unstable();
            chosen
        };
        sites.extend(columns.into_iter().map(|k| DVec2::new(lattice.first_x + k as f64 * lattice.a, y)));
    }
    let offset = lattice.offset;
    sites
        .into_iter()
        .zip(radii)
        .map(|(site, &radius_m)| {
            let moved = if offset == 0.0 {
                site
            } else {
                site + DVec2::new(rng.random_range(-offset..=offset), rng.random_range(-offset..=offset))
            };
            DiscSpec::at_rest(moved, radius_m, scene.bed.mass_of_kg(radius_m))
        })
        .collect()
}
