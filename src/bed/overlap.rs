//! Overlap check of a bed from outside plunge (a bed CSV). The discs of a bed at rest touch
//! with the small overlaps their weight makes; an overlap of a sizeable fraction of a radius
//! is a broken file (a line given twice, a diameter in the radius column, other units, a
//! generator that did not check for overlaps) and would throw the discs apart at the first
//! step. [`find`] lists the overlaps beyond a tolerance with a cell grid, in O(N) for discs
//! of similar sizes.

use std::collections::HashMap;

use crate::physics::{DiscSpec, Wall};

/// Largest overlap accepted in a bed, as a fraction of the smaller radius of the pair (the
/// disc's radius against a wall): 0.02.
///
/// Settled beds rest far below it: the largest overlap measured in `plunge prepare` beds is
/// 3.9e-3 (the paper bed, 2050 discs, 38 mm deep; disc–wall 2.0e-3) and 1.1e-4–1.9e-4 (the
/// small scene, 60 discs, seeds 1–5). Resting overlaps grow with the bed's depth, so the
/// margin of 5× over the deepest bed leaves room for deeper beds and for beds settled under
/// somewhat softer contacts. It is a fifth of the model's validity threshold (the default
/// `stop.overlap_warning_ratio`, 0.1), and far below the overlaps of a broken file (of the
/// order of a radius).
pub const MAX_OVERLAP_RATIO: f64 = 0.02;

/// Overlaps listed in an [`OverlapError`] message; the rest are counted.
const LISTED_IN_MESSAGE: usize = 5;

/// What a disc overlaps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Partner {
    /// Another disc, by index (greater than the first disc's).
    Disc(usize),
    /// A wall, by name.
    Wall(&'static str),
}

/// An overlap beyond the tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Index of the disc (the smaller index of a pair of discs).
    pub disc: usize,
    /// What it overlaps.
    pub partner: Partner,
    /// Overlap depth (m): r_i + r_j − distance, or r − distance from the wall.
    pub overlap_m: f64,
    /// The overlap over the smaller radius (the disc's radius against a wall).
    pub ratio: f64,
}

/// A bed refused because some of its discs overlap more than a bed at rest can.
#[derive(Debug, thiserror::Error)]
#[error("{}", self.describe())]
pub struct OverlapError {
    /// Every overlap beyond the tolerance, as [`find`] orders them.
    pub overlaps: Vec<Overlap>,
    /// The tolerance (fraction of the smaller radius).
    pub max_ratio: f64,
    /// The 1-based line of each disc in its file, when the discs come from a file.
    pub lines: Option<Vec<usize>>,
}

impl OverlapError {
    fn describe(&self) -> String {
        let disc = |i: usize| match self.lines.as_ref().and_then(|l| l.get(i)) {
            Some(line) => format!("disc {i} (line {line})"),
            None => format!("disc {i}"),
        };
        let listed: Vec<String> = self
            .overlaps
            .iter()
            .take(LISTED_IN_MESSAGE)
            .map(|o| {
                let partner = match o.partner {
                    Partner::Disc(j) => disc(j),
                    Partner::Wall(name) => format!("the {name} wall"),
                };
                format!("{} and {partner} by {:.3e} m ({:.3} × the smaller radius)", disc(o.disc), o.overlap_m, o.ratio)
            })
            .collect();
        let more = self.overlaps.len().saturating_sub(LISTED_IN_MESSAGE);
        format!(
            "{} overlap{} deeper than {} × the smaller radius (a bed at rest overlaps far less; \
             it would fly apart): {}{}",
            self.overlaps.len(),
            if self.overlaps.len() == 1 { "" } else { "s" },
            self.max_ratio,
            listed.join("; "),
            if more > 0 { format!("; and {more} more") } else { String::new() }
        )
    }
}

/// Every disc–disc and disc–wall overlap of `discs` deeper than `max_ratio` × the smaller
/// radius, ordered by disc, then by partner (discs by index, then walls in `walls` order).
pub fn find(discs: &[DiscSpec], walls: &[Wall], max_ratio: f64) -> Vec<Overlap> {
    let mut out = Vec::new();
    let Some(largest_radius_m) = discs.iter().map(|d| d.radius_m).reduce(f64::max) else {
        return out;
    };
    // Cells as wide as the largest diameter: a disc can only touch discs of its own and the
    // eight neighbouring cells.
    let cell_m = 2.0 * largest_radius_m;
    let cell_of = |d: &DiscSpec| ((d.position_m.x / cell_m).floor() as i64, (d.position_m.y / cell_m).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, d) in discs.iter().enumerate() {
        grid.entry(cell_of(d)).or_default().push(i);
    }
    let mut partners = Vec::new();
    for (i, a) in discs.iter().enumerate() {
        let (cx, cy) = cell_of(a);
        partners.clear();
        for x in cx.saturating_sub(1)..=cx.saturating_add(1) {
            for y in cy.saturating_sub(1)..=cy.saturating_add(1) {
                partners.extend(grid.get(&(x, y)).into_iter().flatten().copied().filter(|&j| j > i));
            }
        }
        partners.sort_unstable();
        for &j in &partners {
            let b = &discs[j];
            let overlap_m = a.radius_m + b.radius_m - (b.position_m - a.position_m).length();
            let ratio = overlap_m / a.radius_m.min(b.radius_m);
            if ratio > max_ratio {
                out.push(Overlap { disc: i, partner: Partner::Disc(j), overlap_m, ratio });
            }
        }
        for wall in walls {
            let overlap_m = a.radius_m - wall.distance_m(a.position_m);
            let ratio = overlap_m / a.radius_m;
            if ratio > max_ratio {
                out.push(Overlap { disc: i, partner: Partner::Wall(wall.name), overlap_m, ratio });
            }
        }
    }
    out
}

/// Refuses `discs` if any overlap is deeper than [`MAX_OVERLAP_RATIO`]; `lines` (the line of
/// each disc in its file, if any) make the message point into the file.
pub fn check(discs: &[DiscSpec], walls: &[Wall], lines: Option<&[usize]>) -> Result<(), OverlapError> {
    let overlaps = find(discs, walls, MAX_OVERLAP_RATIO);
    if overlaps.is_empty() {
        Ok(())
    } else {
        Err(OverlapError { overlaps, max_ratio: MAX_OVERLAP_RATIO, lines: lines.map(<[usize]>::to_vec) })
    }
}
