//! Neighbour search: a cell grid over the bed discs feeds Verlet lists with a skin, rebuilt
//! only when some disc has moved more than half the skin since the last build.
//!
//! The grid cell is one bed grain (largest bed diameter + skin) wide. The projectile is not
//! put in the grid, so a big projectile does not blow the cell up: its own candidate list is
//! a direct scan of the bed at each rebuild, which costs about as much as the binning.

use glam::DVec2;
use rayon::prelude::*;

use super::contacts::{carry_memory, ContactMemory, ContactSet, PairList, PartnerList};
use super::particles::Particles;
use super::walls::Wall;

/// Largest number of grid cells; beyond it the cell grows (a scattered, blown-up bed).
const MAX_CELLS: usize = 1 << 22;
/// Rows searched by one job of a parallel rebuild.
const ROWS_PER_JOB: usize = 1024;

/// Scratch memory and reference positions of the neighbour search.
#[derive(Clone, Debug)]
pub struct NeighbourBuilder {
    skin_m: f64,
    reference_m: Vec<DVec2>,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_fill: Vec<u32>,
    old: ContactSet,
    rebuilds: u64,
}

impl NeighbourBuilder {
    /// A builder with the given skin (m): pairs closer than r_i + r_j + skin are candidates.
    pub fn new(skin_m: f64) -> Self {
        Self {
            skin_m,
            reference_m: Vec::new(),
            cell_of: Vec::new(),
            cell_start: Vec::new(),
            cell_items: Vec::new(),
            cell_fill: Vec::new(),
            old: ContactSet::default(),
            rebuilds: 0,
        }
    }

    /// Number of rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Squared half skin (m²): the displacement that forces a rebuild.
    pub fn trigger_m2(&self) -> f64 {
        0.25 * self.skin_m * self.skin_m
    }

    /// Reference positions of the last build (m); empty before the first build.
    pub fn reference_m(&self) -> &[DVec2] {
        &self.reference_m
    }

    /// Rebuilds every candidate list of `contacts`, carrying the springs of pairs that stay;
    /// with `parallel`, the bed rows are searched on the rayon pool (same lists either way).
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall], contacts: &mut ContactSet, parallel: bool) {
        self.rebuilds += 1;
        std::mem::swap(&mut self.old, contacts);
        self.reference_m.clear();
        self.reference_m.extend_from_slice(&particles.position_m);
        self.build_bed_pairs(particles, &mut contacts.bed, parallel);
        build_partners(
            &self.old.projectile,
            &mut contacts.projectile,
            particles.projectile().map(|p| {
                let (x, r) = (particles.position_m[p], particles.radius_m[p] + self.skin_m);
                (0..particles.bed_len()).filter(move |&j| {
                    let reach = r + particles.radius_m[j];
                    (particles.position_m[j] - x).length_squared() < reach * reach
                })
            }),
        );
        contacts.walls.resize_with(walls.len(), PartnerList::default);
        self.old.walls.resize_with(walls.len(), PartnerList::default);
        for (w, wall) in walls.iter().enumerate() {
            let skin = self.skin_m;
            build_partners(
                &self.old.walls[w],
                &mut contacts.walls[w],
                Some((0..particles.len()).filter(move |&j| {
                    wall.distance_m(particles.position_m[j]) < particles.radius_m[j] + skin
                })),
            );
        }
    }

    fn build_bed_pairs(&mut self, particles: &Particles, out: &mut PairList, parallel: bool) {
        let n = particles.bed_len();
        let pos = &particles.position_m[..n];
        let radius = &particles.radius_m[..n];
        out.first.clear();
        out.second.clear();
        out.memory.clear();
        out.first.push(0);
        if n == 0 {
            return;
        }
        let (lo, hi) = pos.iter().fold((pos[0], pos[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let max_radius = radius.iter().copied().fold(0.0, f64::max);
        let mut cell = 2.0 * max_radius + self.skin_m;
        let extent = hi - lo;
        // Counted in f64, so that no extent (a disc flung far, or non-finite) overflows the
        // count; the loop ends at the latest when `cell` reaches infinity.
        while (extent.x / cell + 1.0) * (extent.y / cell + 1.0) > MAX_CELLS as f64 {
            cell *= 2.0;
        }
        let grid = Grid { lo, cell, nx: (extent.x / cell) as usize + 1, ny: (extent.y / cell) as usize + 1 };

        // Counting sort of the discs into cells, keeping index order inside each cell.
        let cells = grid.nx * grid.ny;
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let c = grid.cell_of(*p);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        self.cell_fill.clear();
        self.cell_fill.extend_from_slice(&self.cell_start[..cells]);
        for (i, c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_fill[*c as usize];
            self.cell_items[*slot as usize] = i as u32;
            *slot += 1;
        }

        let search = RowSearch { grid, pos, radius, skin_m: self.skin_m, cell_start: &self.cell_start, cell_items: &self.cell_items, old: &self.old.bed };
        // The rows are listed in jobs (on the pool with `parallel`, else one job), each into its
        // own vectors, joined in row order: the same lists either way.
        let list = |rows: std::ops::Range<usize>| {
            let mut lists = RowLists::default();
            search.rows(rows, &mut lists);
            lists
        };
        let jobs: Vec<RowLists> = if parallel {
            (0..n.div_ceil(ROWS_PER_JOB)).into_par_iter().map(|job| list(job * ROWS_PER_JOB..((job + 1) * ROWS_PER_JOB).min(n))).collect()
        } else {
            vec![list(0..n)]
        };
        for lists in jobs {
            let offset = out.second.len() as u32;
            out.first.extend(lists.ends.iter().map(|e| e + offset));
            out.second.extend_from_slice(&lists.second);
            out.memory.extend_from_slice(&lists.memory);
        }
    }
}

/// The cell grid of one rebuild.
#[derive(Clone, Copy)]
struct Grid {
    lo: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
}

impl Grid {
    fn xy(&self, p: DVec2) -> (usize, usize) {
        let c = (p - self.lo) / self.cell;
        ((c.x as usize).min(self.nx - 1), (c.y as usize).min(self.ny - 1))
    }

    fn cell_of(&self, p: DVec2) -> usize {
        let (cx, cy) = self.xy(p);
        cy * self.nx + cx
    }
}

/// Candidate rows being listed: the end of each row in `second`, partners and memories.
#[derive(Default)]
struct RowLists {
    ends: Vec<u32>,
    second: Vec<u32>,
    memory: Vec<ContactMemory>,
}

/// What the search of a row reads: the binned bed and the previous lists.
struct RowSearch<'a> {
    grid: Grid,
    pos: &'a [DVec2],
    radius: &'a [f64],
    skin_m: f64,
    cell_start: &'a [u32],
    cell_items: &'a [u32],
    old: &'a PairList,
}

impl RowSearch<'_> {
    /// Appends the candidate rows `rows` (partners j > i within reach, ascending) to `out`,
    /// with the memory of pairs already listed in `old`; row ends are relative to `out`.
    fn rows(&self, rows: std::ops::Range<usize>, out: &mut RowLists) {
        let (grid, pos, radius) = (self.grid, self.pos, self.radius);
        for i in rows {
            let (cx, cy) = grid.xy(pos[i]);
            let start = out.second.len();
            for yy in cy.saturating_sub(1)..=(cy + 1).min(grid.ny - 1) {
                for xx in cx.saturating_sub(1)..=(cx + 1).min(grid.nx - 1) {
                    let c = yy * grid.nx + xx;
                    for &j in &self.cell_items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize] {
                        let ju = j as usize;
                        if ju > i {
                            let reach = radius[i] + radius[ju] + self.skin_m;
                            if (pos[ju] - pos[i]).length_squared() < reach * reach {
                                out.second.push(j);
                            }
                        }
                    }
                }
            }
            out.second[start..].sort_unstable();
            out.memory.resize(out.second.len(), ContactMemory::default());
            if i + 1 < self.old.first.len() {
                let (a, b) = (self.old.first[i] as usize, self.old.first[i + 1] as usize);
                carry_memory(&self.old.second[a..b], &self.old.memory[a..b], &out.second[start..], &mut out.memory[start..]);
            }
            out.ends.push(out.second.len() as u32);
        }
    }
}

/// Fills `out` with the (ascending) candidates, carrying memory from `old`.
fn build_partners(old: &PartnerList, out: &mut PartnerList, candidates: Option<impl Iterator<Item = usize>>) {
    out.index.clear();
    out.index.extend(candidates.into_iter().flatten().map(|j| j as u32));
    out.memory.clear();
    out.memory.resize(out.index.len(), ContactMemory::default());
    carry_memory(&old.index, &old.memory, &out.index, &mut out.memory);
}
