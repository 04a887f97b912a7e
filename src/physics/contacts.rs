//! The contact set: Verlet lists of candidate pairs, each carrying its tangential spring, so
//! contact history survives every neighbour-list rebuild.

/// Candidate bed–bed pairs in compressed rows: the partners of disc `i` are
/// `second[first[i]..first[i + 1]]`, all greater than `i` and sorted ascending.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairList {
    /// Row offsets into `second`, one more than the number of bed discs.
    pub first: Vec<u32>,
    /// Partner index of each candidate pair.
    pub second: Vec<u32>,
    /// Tangential spring of each candidate pair (m; zero when not touching).
    pub spring_m: Vec<f64>,
}

/// Candidate partners of one body (the projectile or a wall), sorted ascending.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartnerList {
    /// Partner disc indices.
    pub index: Vec<u32>,
    /// Tangential spring of each candidate (m; zero when not touching).
    pub spring_m: Vec<f64>,
}

/// Every candidate contact of a simulation with its history: the persistent contact state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactSet {
    /// Bed–bed candidates.
    pub bed: PairList,
    /// Projectile–bed candidates (empty without a projectile).
    pub projectile: PartnerList,
    /// Disc–wall candidates, one list per wall in the stepper's wall order.
    pub walls: Vec<PartnerList>,
}

/// Non-zero tangential springs as `(first, second, spring_m)`, for checkpoints; walls use
/// `second = u32::MAX - wall_index`.
pub type SpringRecord = (u32, u32, f64);

impl ContactSet {
    /// All non-zero springs, sorted by pair (the order of the lists).
    pub fn springs(&self, projectile: Option<usize>) -> Vec<SpringRecord> {
        let mut out = Vec::new();
        for i in 0..self.bed.first.len().saturating_sub(1) {
            for k in self.bed.first[i] as usize..self.bed.first[i + 1] as usize {
                if self.bed.spring_m[k] != 0.0 {
                    out.push((i as u32, self.bed.second[k], self.bed.spring_m[k]));
                }
            }
        }
        if let Some(p) = projectile {
            for (j, s) in self.projectile.index.iter().zip(&self.projectile.spring_m) {
                if *s != 0.0 {
                    out.push((p as u32, *j, *s));
                }
            }
        }
        for (w, list) in self.walls.iter().enumerate() {
            for (j, s) in list.index.iter().zip(&list.spring_m) {
                if *s != 0.0 {
                    out.push((*j, u32::MAX - w as u32, *s));
                }
            }
        }
        out
    }
}

/// Copies springs from `old` into `new` for partners present in both (both sorted).
pub(crate) fn carry_springs(old_index: &[u32], old_spring: &[f64], new_index: &[u32], new_spring: &mut [f64]) {
    let mut k = 0;
    for (j, spring) in new_index.iter().zip(new_spring.iter_mut()) {
        while k < old_index.len() && old_index[k] < *j {
            k += 1;
        }
        *spring = if k < old_index.len() && old_index[k] == *j { old_spring[k] } else { 0.0 };
    }
}
