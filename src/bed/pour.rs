//! Seeded random insertion of non-overlapping discs into the box and above it.

use std::collections::HashMap;

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::physics::DiscSpec;
use crate::scene::Scene;

use super::order::row_major;

/// Insertion attempts allowed per disc before the pour gives up.
const ATTEMPTS_PER_DISC: usize = 10_000;

/// Why a pour failed.
#[derive(Debug, thiserror::Error)]
#[error("could not insert disc {placed} of {count} without overlap after {attempts} attempts; lower settle.pour_packing_fraction")]
pub struct PourError {
    /// Discs placed before giving up.
    pub placed: usize,
    /// Discs wanted.
    pub count: usize,
    /// Attempts made.
    pub attempts: usize,
}

/// Places `scene.bed.count` discs of the given `radii` (m, one a disc, `bed::sizes`) at rest,
/// uniformly at random without overlap, in a column over the box floor whose height gives the
/// area fraction `settle.pour_packing_fraction`. The same scene and seed give the same discs,
/// bit for bit (ChaCha8 is portable).
pub fn pour(scene: &Scene, radii: &[f64]) -> Result<Vec<DiscSpec>, PourError> {
    let r_max = scene.bed.largest_radius_m();
    let count = scene.bed.count;
    let width = scene.container.width_m;
    let height = scene.pour_height_m();
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);

    // A grid of cells one diameter wide, each holding at most a few disc indices; only the
    // cells that hold a disc are stored, so a wide box or a tall pour costs no memory.
    let cell = 2.0 * r_max;
    let nx = (width / cell).ceil() as usize + 1;
    let ny = (height / cell).ceil() as usize + 1;
    let mut grid: HashMap<(usize, usize), Vec<u32>> = HashMap::new();
    let mut placed: Vec<(DVec2, f64)> = Vec::with_capacity(count);
    let mut attempts = 0;
    while placed.len() < count {
        if attempts >= ATTEMPTS_PER_DISC * count {
            return Err(PourError { placed: placed.len(), count, attempts });
        }
        attempts += 1;
        let r = radii[placed.len()];
        let p = DVec2::new(rng.random_range(r..width - r), rng.random_range(r..height - r));
        let (cx, cy) = ((p.x / cell) as usize, (p.y / cell) as usize);
        let apart = |&j: &u32| {
            let (q, rj) = placed[j as usize];
            (q - p).length_squared() >= (r + rj) * (r + rj)
        };
        let free = (cy.saturating_sub(1)..=(cy + 1).min(ny - 1))
            .all(|y| (cx.saturating_sub(1)..=(cx + 1).min(nx - 1)).all(|x| grid.get(&(x, y)).is_none_or(|cell| cell.iter().all(apart))));
        if free {
            grid.entry((cx, cy)).or_default().push(placed.len() as u32);
            placed.push((p, r));
        }
    }
    // Rows one diameter high, bottom to top, each by x: neighbours in space become
    // neighbours in memory, which keeps the contact kernel's accesses local (the discs fall
    // mostly straight down, so the order roughly survives settling; an impact numbers its
    // bed afresh: bed::order).
    placed.sort_by(|a, b| row_major(a.0, b.0, cell));
    Ok(placed.into_iter().map(|(position_m, radius_m)| DiscSpec::at_rest(position_m, radius_m, scene.bed.mass_of_kg(radius_m))).collect())
}
