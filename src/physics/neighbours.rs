//! Neighbour search: a cell grid over the bed discs feeds Verlet lists with a skin, rebuilt
//! only when some disc has moved more than half the skin since the last build.
//!
//! The grid cell is one bed grain (largest bed diameter + skin) wide. The projectile is not
//! put in the grid, so a big projectile does not blow the cell up: its own candidate list is
//! a direct scan of the bed at each rebuild, which costs about as much as the binning.

use glam::DVec2;

use super::contacts::{carry_memory, ContactMemory, ContactSet, PairList, PartnerList};
use super::particles::Particles;
use super::walls::Wall;

/// Largest number of grid cells; beyond it the cell grows (a scattered, blown-up bed).
const MAX_CELLS: usize = 1 << 22;

/// Scratch memory and reference positions of the neighbour search.
#[derive(Clone, Debug)]
pub struct NeighbourBuilder {
    skin_m: f64,
    reference_m: Vec<DVec2>,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_fill: Vec<u32>,
    row: Vec<u32>,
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
            row: Vec::new(),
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

    /// Rebuilds every candidate list of `contacts`, carrying the springs of pairs that stay.
    pub fn rebuild(&mut self, particles: &Particles, walls: &[Wall], contacts: &mut ContactSet) {
        self.rebuilds += 1;
        std::mem::swap(&mut self.old, contacts);
        self.reference_m.clear();
        self.reference_m.extend_from_slice(&particles.position_m);
        self.build_bed_pairs(particles, &mut contacts.bed);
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

    fn build_bed_pairs(&mut self, particles: &Particles, out: &mut PairList) {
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
        while ((extent.x / cell) as usize + 1) * ((extent.y / cell) as usize + 1) > MAX_CELLS {
            cell *= 2.0;
        }
        let nx = (extent.x / cell) as usize + 1;
        let ny = (extent.y / cell) as usize + 1;
        let cell_xy = |p: DVec2| {
            let c = (p - lo) / cell;
            ((c.x as usize).min(nx - 1), (c.y as usize).min(ny - 1))
        };

        // Counting sort of the discs into cells, keeping index order inside each cell.
        self.cell_start.clear();
        self.cell_start.resize(nx * ny + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let (cx, cy) = cell_xy(*p);
            let c = cy * nx + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        self.cell_fill.clear();
        self.cell_fill.extend_from_slice(&self.cell_start[..nx * ny]);
        for (i, c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_fill[*c as usize];
            self.cell_items[*slot as usize] = i as u32;
            *slot += 1;
        }

        for i in 0..n {
            let (cx, cy) = cell_xy(pos[i]);
            self.row.clear();
            for yy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for xx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let c = yy * nx + xx;
                    for &j in &self.cell_items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize] {
                        let ju = j as usize;
                        if ju > i {
                            let reach = radius[i] + radius[ju] + self.skin_m;
                            if (pos[ju] - pos[i]).length_squared() < reach * reach {
                                self.row.push(j);
                            }
                        }
                    }
                }
            }
            self.row.sort_unstable();
            let start = out.second.len();
            out.second.extend_from_slice(&self.row);
            out.memory.resize(out.second.len(), ContactMemory::default());
            if i + 1 < self.old.bed.first.len() {
                let (a, b) = (self.old.bed.first[i] as usize, self.old.bed.first[i + 1] as usize);
                carry_memory(
                    &self.old.bed.second[a..b],
                    &self.old.bed.memory[a..b],
                    &out.second[start..],
                    &mut out.memory[start..],
                );
            }
            out.first.push(out.second.len() as u32);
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
