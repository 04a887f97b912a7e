//! The other way to start a bed (`settle.protocol = "lattice_drop"`): discs at rest on a
//! triangular lattice, each moved by a seeded random jitter, dropped under gravity.
//!
//! The lattice's spacing a gives it the area fraction `settle.pour_packing_fraction`
//! (φ = π r² / (a² √3/2)); each disc is moved from its site to a point drawn uniformly in a
//! circle of radius `settle.lattice_jitter` × (a − 2r)/2, so neighbours never overlap.
//! Rows are centred in the box and start one jitter radius above the floor; the last row's
//! sites are drawn at random. Where random insertion (`bed::pour`) starts the discs with no
//! order, this start has the lattice's, less what the jitter and the fall destroy.

use glam::DVec2;
use rand::seq::index;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::physics::DiscSpec;
use crate::scene::Scene;

/// Spacing of the triangular lattice of discs of radius `radius_m` at area fraction
/// `packing_fraction` (m).
pub fn spacing_m(radius_m: f64, packing_fraction: f64) -> f64 {
    (2.0 * std::f64::consts::PI * radius_m * radius_m / (3f64.sqrt() * packing_fraction)).sqrt()
}

/// Area fraction of the triangular lattice of touching discs, π / (2√3): the densest.
pub const DENSEST_PACKING_FRACTION: f64 = 0.906_899_682_117_108_9;

/// Largest distance of a disc of radius `radius_m` from its site (m): `jitter` (0–1) of the
/// free gap (a − 2r)/2 of the lattice at area fraction `packing_fraction`.
pub fn jitter_radius_m(radius_m: f64, packing_fraction: f64, jitter: f64) -> f64 {
    jitter * (spacing_m(radius_m, packing_fraction) - 2.0 * radius_m) / 2.0
}

/// The lattice of a scene: its spacing, jitter and sites.
struct Lattice {
    /// Spacing (m).
    a: f64,
    /// Largest move from a site (m).
    jitter: f64,
    /// Lowest centre x wherever the jitter moves a disc (m); also the bottom row's y.
    low: f64,
    /// Highest centre x wherever the jitter moves a disc (m).
    high: f64,
    /// Candidate sites of a row (an odd row keeps those not beyond `high`).
    per_even_row: usize,
    /// x of an even row's first site (m).
    first_x: f64,
}

impl Lattice {
    fn new(scene: &Scene) -> Lattice {
        // Spaced for the largest disc, so that no two discs overlap whatever their sizes.
        let r = scene.bed.largest_radius_m();
        let a = spacing_m(r, scene.settle.pour_packing_fraction);
        let jitter = jitter_radius_m(r, scene.settle.pour_packing_fraction, scene.settle.lattice_jitter);
        let (low, high) = (r + jitter, scene.container.width_m - r - jitter);
        let per_even_row = ((high - low) / a).floor() as usize + 1;
        let first_x = low + (high - low - (per_even_row - 1) as f64 * a) / 2.0;
        Lattice { a, jitter, low, high, per_even_row, first_x }
    }

    /// x of the sites of row `row` (odd rows are shifted by half a spacing).
    fn row_sites(&self, row: usize) -> Vec<f64> {
        let start = if row.is_multiple_of(2) { self.first_x } else { self.first_x + self.a / 2.0 };
        (0..self.per_even_row).map(|k| start + k as f64 * self.a).filter(|&x| x <= self.high).collect()
    }

    /// y of row `row`'s sites (m).
    fn row_y(&self, row: usize) -> f64 {
        self.low + row as f64 * self.a * 3f64.sqrt() / 2.0
    }

    /// Rows needed for `count` discs (every even row holds as many sites, every odd row too).
    fn rows(&self, count: usize) -> usize {
        let (even, odd) = (self.row_sites(0).len(), self.row_sites(1).len());
        assert!(even > 0 && odd > 0, "scene validation lets only lattices whose rows hold two sites through");
        let (pairs, rest) = (count / (even + odd), count % (even + odd));
        2 * pairs + usize::from(rest > 0) + usize::from(rest > even)
    }
}

/// Height of the lattice column of `scene`: the highest a disc's top can start (m).
pub fn column_height_m(scene: &Scene) -> f64 {
    let lattice = Lattice::new(scene);
    lattice.row_y(lattice.rows(scene.bed.count).saturating_sub(1)) + lattice.jitter + scene.bed.largest_radius_m()
}

/// The lattice sites of `scene`'s discs, row by row from the floor up and by x within a row;
/// the last row's sites are drawn with the seed (as [`lattice_drop`] draws them).
pub fn sites(scene: &Scene) -> Vec<DVec2> {
    draw_sites(scene, &Lattice::new(scene), &mut ChaCha8Rng::seed_from_u64(scene.seed))
}

fn draw_sites(scene: &Scene, lattice: &Lattice, rng: &mut ChaCha8Rng) -> Vec<DVec2> {
    let mut sites: Vec<DVec2> = Vec::with_capacity(scene.bed.count);
    let mut row = 0;
    while sites.len() < scene.bed.count {
        let (xs, y) = (lattice.row_sites(row), lattice.row_y(row));
        let wanted = scene.bed.count - sites.len();
        if xs.len() <= wanted {
            sites.extend(xs.iter().map(|&x| DVec2::new(x, y)));
        } else {
            let mut chosen = index::sample(rng, xs.len(), wanted).into_vec();
            chosen.sort_unstable();
            sites.extend(chosen.into_iter().map(|k| DVec2::new(xs[k], y)));
        }
        row += 1;
    }
    sites
}

/// Places `scene.bed.count` discs of the given `radii` (m, one a disc, `bed::sizes`) at rest
/// on the jittered lattice, in the order of [`sites`] (neighbours in space are neighbours in
/// memory). The same scene and seed give the same discs, bit for bit. Scene validation
/// guarantees that a row holds at least two sites (`scene::validate`).
pub fn lattice_drop(scene: &Scene, radii: &[f64]) -> Vec<DiscSpec> {
    let lattice = Lattice::new(scene);
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    draw_sites(scene, &lattice, &mut rng)
        .into_iter()
        .zip(radii)
        .map(|(site, &radius_m)| {
            // Uniform in the circle: the radius goes as √u.
            let (u, turn): (f64, f64) = (rng.random(), rng.random());
            let offset = lattice.jitter * u.sqrt() * DVec2::from_angle(std::f64::consts::TAU * turn);
            DiscSpec::at_rest(site + offset, radius_m, scene.bed.mass_of_kg(radius_m))
        })
        .collect()
}
