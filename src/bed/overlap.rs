//! Overlap check of a bed from outside plunge (a bed CSV). The discs of a bed at rest touch
//! with the small overlaps their weight makes; an overlap of a sizeable fraction of a radius
//! is a broken file (a line given twice, a diameter in the radius column, other units, a
//! generator that did not check for overlaps) and would throw the discs apart at the first
//! step. [`find`] lists the overlaps beyond a tolerance with a cell grid, in O(N) for discs
//! of similar sizes and a few large ones, and stops at a bounded count.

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
    /// The overlaps beyond the tolerance, as [`find`] orders them.
    pub overlaps: Vec<Overlap>,
    /// Whether `overlaps` are all of them (false: the search stopped at [`FIND_AT_MOST`]).
    pub complete: bool,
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
            "{}{} overlap{} deeper than {} × the smaller radius (a bed at rest overlaps far less; \
             it would fly apart): {}{}",
            if self.complete { "" } else { "at least " },
            self.overlaps.len(),
            if self.overlaps.len() == 1 { "" } else { "s" },
            self.max_ratio,
            listed.join("; "),
            if more > 0 { format!("; and {more} more") } else { String::new() }
        )
    }
}

/// The disc–disc and disc–wall overlaps of `discs` deeper than `max_ratio` × the smaller
/// radius, ordered by disc, then by partner (discs by index, then walls in `walls` order);
/// the search stops once it has found `limit` (and says so), so a file of piled-up discs
/// costs neither the memory nor the time of all its pairs.
///
/// The grid's cells are as wide as the median diameter, and each pair is looked for from its
/// larger disc, within two of its radii (r_i + r_j ≤ 2 r_i): a few large discs among many
/// small ones search a wider neighbourhood each, and the small ones stay cheap, so the cost
/// is O(N) plus the large discs' neighbourhoods, not O(N²).
pub fn find(discs: &[DiscSpec], walls: &[Wall], max_ratio: f64, limit: usize) -> FoundOverlaps {
    let mut overlaps = Vec::new();
    let mut radii: Vec<f64> = discs.iter().map(|d| d.radius_m).filter(|r| r.is_finite() && *r > 0.0).collect();
    if radii.is_empty() || limit == 0 {
        return FoundOverlaps { overlaps, complete: discs.is_empty() };
    }
    radii.sort_by(f64::total_cmp);
    let cell_m = 2.0 * radii[radii.len() / 2];
    let cell_of = |p: glam::DVec2| ((p.x / cell_m).floor() as i64, (p.y / cell_m).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, d) in discs.iter().enumerate() {
        grid.entry(cell_of(d.position_m)).or_default().push(i);
    }
    // Whether disc `j` is looked for from disc `i`: the larger radius searches, the smaller
    // index breaks ties.
    let searches = |i: usize, j: usize| {
        let (ri, rj) = (discs[i].radius_m, discs[j].radius_m);
        rj < ri || (rj == ri && j > i)
    };
    let mut complete = true;
    'discs: for (i, a) in discs.iter().enumerate() {
        let reach = 2.0 * a.radius_m;
        let (lo, hi) = (cell_of(a.position_m - glam::DVec2::splat(reach)), cell_of(a.position_m + glam::DVec2::splat(reach)));
        // A disc far larger than the median reaches more cells than hold discs: it looks at
        // the occupied cells instead, so no disc costs more than the grid itself.
        let reached = (hi.0 as f64 - lo.0 as f64 + 1.0) * (hi.1 as f64 - lo.1 as f64 + 1.0);
        let cells: Vec<(i64, i64)> = if reached <= grid.len() as f64 {
            (lo.0..=hi.0).flat_map(|x| (lo.1..=hi.1).map(move |y| (x, y))).collect()
        } else {
            let mut occupied: Vec<(i64, i64)> =
                grid.keys().copied().filter(|&(x, y)| (lo.0..=hi.0).contains(&x) && (lo.1..=hi.1).contains(&y)).collect();
            occupied.sort_unstable();
            occupied
        };
        for cell in cells {
            for &j in grid.get(&cell).into_iter().flatten() {
                if j == i || !searches(i, j) {
                    continue;
                }
                let b = &discs[j];
                let overlap_m = a.radius_m + b.radius_m - (b.position_m - a.position_m).length();
                let ratio = overlap_m / a.radius_m.min(b.radius_m);
                if ratio > max_ratio {
                    overlaps.push(Overlap { disc: i.min(j), partner: Partner::Disc(i.max(j)), overlap_m, ratio });
                    if overlaps.len() >= limit {
                        complete = false;
                        break 'discs;
                    }
                }
            }
        }
        for wall in walls {
            let overlap_m = a.radius_m - wall.distance_m(a.position_m);
            let ratio = overlap_m / a.radius_m;
            if ratio > max_ratio {
                overlaps.push(Overlap { disc: i, partner: Partner::Wall(wall.name), overlap_m, ratio });
                if overlaps.len() >= limit {
                    complete = false;
                    break 'discs;
                }
            }
        }
    }
    let wall_rank = |name: &str| walls.iter().position(|w| w.name == name).unwrap_or(usize::MAX);
    overlaps.sort_by_key(|o| match o.partner {
        Partner::Disc(j) => (o.disc, 0, j),
        Partner::Wall(name) => (o.disc, 1, wall_rank(name)),
    });
    FoundOverlaps { overlaps, complete }
}

/// What [`find`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct FoundOverlaps {
    /// The overlaps found, ordered by disc, then partner.
    pub overlaps: Vec<Overlap>,
    /// Whether these are all of them (false: the search stopped at its limit).
    pub complete: bool,
}

/// Overlaps [`check`] looks for before it stops: enough to tell a broken file, bounded so a
/// pile of a million discs on one point is refused at once.
pub const FIND_AT_MOST: usize = 1000;

/// Refuses `discs` if any overlap is deeper than [`MAX_OVERLAP_RATIO`]; `lines` (the line of
/// each disc in its file, if any) make the message point into the file.
pub fn check(discs: &[DiscSpec], walls: &[Wall], lines: Option<&[usize]>) -> Result<(), OverlapError> {
    let found = find(discs, walls, MAX_OVERLAP_RATIO, FIND_AT_MOST);
    if found.overlaps.is_empty() {
        Ok(())
    } else {
        Err(OverlapError { overlaps: found.overlaps, complete: found.complete, max_ratio: MAX_OVERLAP_RATIO, lines: lines.map(<[usize]>::to_vec) })
    }
}
