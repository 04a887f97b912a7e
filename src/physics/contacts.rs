//! The contact set: Verlet lists of candidate pairs, each carrying its tangential spring, so
//! contact history survives every neighbour-list rebuild.

use glam::DVec2;

/// What a candidate pair remembers from step to step (`repr(C)`: the AVX2 kernel reads the
/// springs of a pair list as every other f64).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ContactMemory {
    /// Tangential spring (m; zero when not touching).
    pub spring_m: f64,
    /// Largest normal force of the current contact (N); zero when not touching. Kept only
    /// when the sink asks for contact events.
    pub peak_normal_n: f64,
}

/// Whether a contact event opens or closes a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactEventKind {
    /// The bodies started to overlap.
    Begin,
    /// The bodies stopped overlapping.
    End,
}

/// A contact opening or closing during a step. Walls are `second = u32::MAX − wall index`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEvent {
    /// Begin or end.
    pub kind: ContactEventKind,
    /// First body (the smaller disc index, or the disc of a wall contact).
    pub first: u32,
    /// Second body.
    pub second: u32,
    /// Contact point: on the first body's surface along the normal (m).
    pub point_m: DVec2,
    /// Unit normal from the first body to the second (from the wall into the domain for walls).
    pub normal: DVec2,
    /// Overlap at the event (m; ≤ 0 at an end).
    pub overlap_m: f64,
    /// Largest normal force during the contact (N; at a begin, the force of that step).
    pub peak_normal_force_n: f64,
}

/// Encodes wall `index` as the `second` body of a contact.
pub fn wall_body(index: usize) -> u32 {
    u32::MAX - index as u32
}

/// Candidate bed–bed pairs in compressed rows: the partners of disc `i` are
/// `second[first[i]..first[i + 1]]`, all greater than `i` and sorted ascending.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairList {
    /// Row offsets into `second`, one more than the number of bed discs.
    pub first: Vec<u32>,
    /// Partner index of each candidate pair.
    pub second: Vec<u32>,
    /// Memory of each candidate pair.
    pub memory: Vec<ContactMemory>,
}

/// Candidate partners of one body (the projectile or a wall), sorted ascending.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartnerList {
    /// Partner disc indices.
    pub index: Vec<u32>,
    /// Memory of each candidate.
    pub memory: Vec<ContactMemory>,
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

/// A non-zero tangential spring as `(first, second, spring_m)`, for checkpoints; walls use
/// `second = wall_body(wall_index)`.
pub type SpringRecord = (u32, u32, f64);

/// The largest normal force of an open contact as `(first, second, peak_normal_n)`, for
/// checkpoints (walls as in [`SpringRecord`]).
pub type PeakRecord = (u32, u32, f64);

impl ContactSet {
    /// All non-zero springs, sorted by (first, second).
    pub fn springs(&self, projectile: Option<usize>) -> Vec<SpringRecord> {
        self.records(projectile, |m| m.spring_m)
    }

    /// The peak normal force of every open contact, sorted by (first, second); empty unless
    /// contact events are detected (only then are peaks kept).
    pub fn open_contacts(&self, projectile: Option<usize>) -> Vec<PeakRecord> {
        self.records(projectile, |m| m.peak_normal_n)
    }

    /// `(first, second, value)` of every candidate whose `value` is non-zero, sorted.
    fn records(&self, projectile: Option<usize>, value: impl Fn(&ContactMemory) -> f64) -> Vec<(u32, u32, f64)> {
        let mut out = Vec::new();
        for i in 0..self.bed.first.len().saturating_sub(1) {
            for k in self.bed.first[i] as usize..self.bed.first[i + 1] as usize {
                let v = value(&self.bed.memory[k]);
                if v != 0.0 {
                    out.push((i as u32, self.bed.second[k], v));
                }
            }
        }
        if let Some(p) = projectile {
            for (j, m) in self.projectile.index.iter().zip(&self.projectile.memory) {
                if value(m) != 0.0 {
                    out.push(((*j).min(p as u32), (*j).max(p as u32), value(m)));
                }
            }
        }
        for (w, list) in self.walls.iter().enumerate() {
            for (j, m) in list.index.iter().zip(&list.memory) {
                if value(m) != 0.0 {
                    out.push((*j, wall_body(w), value(m)));
                }
            }
        }
        out.sort_by_key(|r| (r.0, r.1));
        out
    }

    /// A contact set holding exactly `springs` (as written by [`ContactSet::springs`]), to be
    /// turned into full candidate lists by the next neighbour rebuild, which keeps them.
    pub fn from_springs(springs: &[SpringRecord], bed_len: usize, projectile: Option<usize>, wall_count: usize) -> Self {
        Self::from_memory(springs, &[], bed_len, projectile, wall_count)
    }

    /// [`from_springs`](Self::from_springs) with the peaks of the open contacts too (as
    /// written by [`ContactSet::open_contacts`]): a run restarted with them reports the
    /// contacts it continues as the uninterrupted run does.
    pub fn from_memory(springs: &[SpringRecord], peaks: &[PeakRecord], bed_len: usize, projectile: Option<usize>, wall_count: usize) -> Self {
        let mut memory: std::collections::BTreeMap<(u32, u32), ContactMemory> = std::collections::BTreeMap::new();
        for &(a, b, spring_m) in springs {
            memory.entry((a, b)).or_default().spring_m = spring_m;
        }
        for &(a, b, peak_normal_n) in peaks {
            memory.entry((a, b)).or_default().peak_normal_n = peak_normal_n;
        }
        let mut set = ContactSet { walls: vec![PartnerList::default(); wall_count], ..ContactSet::default() };
        let mut rows: Vec<Vec<(u32, ContactMemory)>> = vec![Vec::new(); bed_len];
        // In (first, second) order: every list below fills sorted ascending.
        for ((a, b), m) in memory {
            let wall = (u32::MAX - b) as usize;
            if wall < wall_count {
                set.walls[wall].index.push(a);
                set.walls[wall].memory.push(m);
            } else if Some(b as usize) == projectile || Some(a as usize) == projectile {
                set.projectile.index.push(a.min(b));
                set.projectile.memory.push(m);
            } else if (a as usize) < bed_len {
                rows[a as usize].push((b, m));
            }
        }
        set.bed.first.push(0);
        for row in rows {
            for (j, m) in row {
                set.bed.second.push(j);
                set.bed.memory.push(m);
            }
            set.bed.first.push(set.bed.second.len() as u32);
        }
        set
    }
}

/// Copies the memory of partners present in both `old` and `new` (both sorted ascending).
pub(crate) fn carry_memory(old_index: &[u32], old_memory: &[ContactMemory], new_index: &[u32], new_memory: &mut [ContactMemory]) {
    let mut k = 0;
    for (j, memory) in new_index.iter().zip(new_memory.iter_mut()) {
        while k < old_index.len() && old_index[k] < *j {
            k += 1;
        }
        *memory = if k < old_index.len() && old_index[k] == *j { old_memory[k] } else { ContactMemory::default() };
    }
}
