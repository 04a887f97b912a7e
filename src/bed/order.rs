//! The numbering of bed discs: row by row from the floor up, each row by x, so that discs
//! near in space are near in memory and the contact kernel's gathers stay in cache.
//!
//! The pour numbers its discs so (`bed::pour`), but settling compacts the column about 2.5-fold
//! and interleaves two or three pour rows in each row of the bed; an impact therefore numbers
//! its bed afresh from the settled positions (`run::Impact::launch`). On a 100 000-disc bed
//! of 2000-disc rows this made the stepper about 1.3× faster (BENCHMARKS.md); on the 50-disc
//! rows of the paper's bed it changes nothing measurable.

use std::cmp::Ordering;

use glam::DVec2;

use super::BedState;

/// Row-by-row order of two positions (m): rows `row_height_m` high from y = 0 up, by x within
/// a row.
pub fn row_major(a: DVec2, b: DVec2, row_height_m: f64) -> Ordering {
    (a.y / row_height_m).floor().total_cmp(&(b.y / row_height_m).floor()).then(a.x.total_cmp(&b.x))
}

impl BedState {
    /// The same bed with its discs numbered row by row (rows one largest diameter high), each
    /// spring following its two discs. Discs in the same place keep their relative order (a
    /// stable sort), so a bed already in this order comes back unchanged.
    pub fn numbered_by_rows(&self) -> BedState {
        let row_height_m = 2.0 * self.discs.iter().map(|d| d.radius_m).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..self.discs.len()).collect();
        order.sort_by(|&a, &b| row_major(self.discs[a].position_m, self.discs[b].position_m, row_height_m));
        let mut new_index = vec![0u32; order.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new as u32;
        }
        // A spring's second body is a bed disc or a wall (`wall_body`, an index past the bed).
        let renumber = |k: u32| new_index.get(k as usize).copied().unwrap_or(k);
        let springs = self
            .springs
            .iter()
            .map(|&(first, second, spring_m)| {
                let (a, b) = (renumber(first), renumber(second));
                if (second as usize) < new_index.len() {
                    (a.min(b), a.max(b), spring_m)
                } else {
                    (a, b, spring_m)
                }
            })
            .collect();
        BedState { discs: order.iter().map(|&old| self.discs[old]).collect(), springs }
    }
}
