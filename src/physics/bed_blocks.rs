//! The canonical order of the bed–bed force loop, the same serial or parallel, so that a run
//! is bit for bit the same on any number of threads.
//!
//! Bed discs are indexed roughly row by row (`bed::order`), so a pair (i, j > i) spans
//! few indices. The rows are cut into blocks of B rows, B at least the span of nearly every
//! pair; a block's pairs then only touch the discs of that block and the next. So all even
//! blocks can add their forces side by side, then all odd blocks; the few pairs that span more
//! than B go last, one by one. Each disc thus receives its contributions in one fixed order
//! (its even block, its odd block, the far pairs), energy tallies are summed per block and the
//! blocks in that order, and events are listed in it — whether the blocks of a phase run on one
//! thread or several.

use glam::DVec2;
use rayon::prelude::*;

use super::contacts::{ContactEvent, ContactMemory, PairList};
use super::forces::{disc_pair, ForceContext};
use super::kernel::{simd_available, Checked, Kernel, Lookup, Unchecked};
use super::law::{ContactLaw, ContactTally};
use super::particles::{Accumulators, Kinematics, Particles};

/// Fewest rows per block.
const MIN_ROWS_PER_BLOCK: usize = 256;
/// Fraction of the pairs whose span sets the block size; the rest are far pairs.
const SPAN_QUANTILE: f64 = 0.999;

/// The block layout of the current pair list (rebuilt with it by [`BedBlocks::index`]).
#[derive(Clone, Debug, Default)]
pub struct BedBlocks {
    rows: usize,
    pairs: usize,
    rows_per_block: usize,
    /// Pairs spanning more than a block, as (row, pair index), ascending.
    far: Vec<(u32, u32)>,
    /// The row (first disc) of every pair, for the AVX2 kernel's lanes.
    row: Vec<u32>,
    /// Whether the indexed list holds the unchecked kernel's invariant ([`super::kernel`]).
    validated: bool,
}

impl BedBlocks {
    /// Whether the indexed pair list holds the unchecked kernel's invariant (it always should:
    /// the neighbour search builds it so).
    pub fn validated(&self) -> bool {
        self.validated
    }

    /// The code that [`BedBlocks::bed_pairs`] runs for `kernel`, with or without sleeping
    /// discs: the unchecked kernels only on a validated list, AVX2 only where the CPU has it
    /// and no disc sleeps.
    pub fn kernel_in_use(&self, kernel: Kernel, sleeping: bool) -> Kernel {
        match kernel {
            _ if !self.validated => Kernel::Checked,
            Kernel::Simd if sleeping || !simd_available() => Kernel::Unchecked,
            other => other,
        }
    }

    /// Lays out the blocks of a freshly built pair list (call after every neighbour rebuild).
    pub fn index(&mut self, list: &PairList) {
        let rows = list.first.len().saturating_sub(1);
        let span = |i: usize, k: usize| list.second[k] as usize - i;
        let mut spans: Vec<usize> = (0..rows).flat_map(|i| (list.first[i] as usize..list.first[i + 1] as usize).map(move |k| (i, k))).map(|(i, k)| span(i, k)).collect();
        let typical = if spans.is_empty() {
            0
        } else {
            let q = ((spans.len() - 1) as f64 * SPAN_QUANTILE) as usize;
            *spans.select_nth_unstable(q).1
        };
        let b = typical.max(MIN_ROWS_PER_BLOCK);
        self.far.clear();
        self.row.clear();
        for i in 0..rows {
            for k in list.first[i] as usize..list.first[i + 1] as usize {
                if span(i, k) > b {
                    self.far.push((i as u32, k as u32));
                }
                self.row.push(i as u32);
            }
        }
        self.rows = rows;
        self.pairs = list.second.len();
        self.rows_per_block = b;
        self.validated = valid_pair_list(list);
    }

    /// Clears the bed discs' accumulators and evaluates every bed–bed pair into them, tallies
    /// and events in the canonical order (each even block clears the discs it writes, which
    /// together are the whole bed, so no separate pass over memory is needed); with
    /// `parallel`, each phase's blocks run on the rayon pool. With `SLEEP`, pairs of two
    /// sleeping discs are skipped.
    #[allow(clippy::too_many_arguments)]
    pub fn bed_pairs<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool, const SLEEP: bool>(
        &self,
        particles: &mut Particles,
        list: &mut PairList,
        ctx: &ForceContext<'_>,
        tally: &mut ContactTally,
        events: &mut Vec<ContactEvent>,
        parallel: bool,
    ) {
        let rows = list.first.len() - 1;
        assert!(rows == self.rows && list.second.len() == self.pairs, "BedBlocks::index after every rebuild");
        let b = self.rows_per_block;
        let blocks = rows.div_ceil(b);
        let law = &ctx.laws.bed_bed;
        let (kinematics, asleep, mut acc) = particles.kernel_views();
        let (first, second) = (&list.first, &list.second);
        // The unchecked kernel only on a list `index` validated, with arrays as long as its rows
        // (the invariant of `super::kernel`); otherwise the checked reference.
        let arrays_cover_rows = kinematics.position_m.len().min(kinematics.velocity_m_per_s.len()).min(kinematics.omega_rad_per_s.len()) >= rows
            && kinematics.radius_m.len().min(kinematics.inv_radius_per_m.len()) >= rows
            && acc.force_n.len() >= rows
            && acc.torque_n_m.len() >= rows
            && acc.first == 0
            && self.row.len() == self.pairs;
        let kernel = if arrays_cover_rows { self.kernel_in_use(ctx.kernel, SLEEP) } else { Kernel::Checked };
        let run = |index: usize, memory: &mut [ContactMemory], acc: &mut Accumulators<'_>, tally: &mut ContactTally, events: &mut Vec<ContactEvent>| {
            let rows_of_block = index * b..((index + 1) * b).min(rows);
            #[cfg(target_arch = "x86_64")]
            if kernel == Kernel::Simd {
                let pairs = first[rows_of_block.start] as usize..first[rows_of_block.end] as usize;
                let block = super::kernel::simd::Block { kinematics: &kinematics, row: &self.row, second, pairs, span: b, law, ctx };
                super::kernel::simd::near_pairs::<EVENTS, FRICTION, CONTACT_POINT>(Unchecked::for_validated_pair_list(), &block, acc, memory, tally, events);
                return;
            }
            if kernel != Kernel::Checked {
                let l = Unchecked::for_validated_pair_list();
                near_pairs::<EVENTS, FRICTION, CONTACT_POINT, SLEEP, _>(l, kinematics, asleep, acc, rows_of_block, first, second, b, memory, *law, *ctx, tally, events);
            } else {
                near_pairs::<EVENTS, FRICTION, CONTACT_POINT, SLEEP, _>(Checked, kinematics, asleep, acc, rows_of_block, first, second, b, memory, *law, *ctx, tally, events);
            }
        };
        let mut memories: Vec<&mut [ContactMemory]> = Vec::with_capacity(blocks);
        let mut rest = &mut list.memory[..];
        for index in 0..blocks {
            let len = (first[((index + 1) * b).min(rows)] - first[index * b]) as usize;
            let (m, tail) = rest.split_at_mut(len);
            memories.push(m);
            rest = tail;
        }
        for parity in [0, 1] {
            let phase = memories.iter_mut().enumerate().skip(parity).step_by(2).map(|(index, m)| (index, &mut **m));
            if parallel {
                // Block `index` of this phase writes discs [index·b, (index + 2)·b): disjoint.
                let start = (parity * b).min(rows);
                let force = acc.force_n[start..rows].par_chunks_mut(2 * b);
                let torque = acc.torque_n_m[start..rows].par_chunks_mut(2 * b);
                let phase: Vec<(usize, &mut [ContactMemory])> = phase.collect();
                let results: Vec<(ContactTally, Vec<ContactEvent>)> = phase
                    .into_par_iter()
                    .zip(force.zip(torque))
                    .map(|((index, memory), (force_n, torque_n_m))| {
                        if parity == 0 {
                            force_n.fill(DVec2::ZERO);
                            torque_n_m.fill(0.0);
                        }
                        let mut acc = Accumulators { first: index * b, force_n, torque_n_m };
                        let (mut t, mut e) = (ContactTally::default(), Vec::new());
                        run(index, memory, &mut acc, &mut t, &mut e);
                        (t, e)
                    })
                    .collect();
                for (t, e) in &results {
                    tally.merge(t);
                    events.extend_from_slice(e);
                }
            } else {
                for (index, memory) in phase {
                    if parity == 0 {
                        let discs = index * b..((index + 2) * b).min(rows);
                        acc.force_n[discs.clone()].fill(DVec2::ZERO);
                        acc.torque_n_m[discs].fill(0.0);
                    }
                    let mut t = ContactTally::default();
                    run(index, memory, &mut acc, &mut t, events);
                    tally.merge(&t);
                }
            }
        }
        drop(memories);
        let mut t = ContactTally::default();
        for &(i, k) in &self.far {
            let j = list.second[k as usize] as usize;
            if SLEEP && asleep[i as usize] && asleep[j] {
                continue;
            }
            disc_pair::<EVENTS, FRICTION, CONTACT_POINT, _>(Checked, &kinematics, &mut acc, i as usize, j, &mut list.memory[k as usize], law, ctx, &mut t, events);
        }
        tally.merge(&t);
    }
}

/// Whether `list` holds the invariant of the unchecked kernel ([`super::kernel`]): row starts
/// non-decreasing from 0 to the number of pairs, every partner after its row and in the bed.
fn valid_pair_list(list: &PairList) -> bool {
    let rows = list.first.len().saturating_sub(1);
    list.first.first() == Some(&0)
        && list.first.last().is_some_and(|&end| end as usize == list.second.len())
        && list.memory.len() == list.second.len()
        && (0..rows).all(|i| {
            let (a, b) = (list.first[i] as usize, list.first[i + 1] as usize);
            a <= b && b <= list.second.len() && list.second[a..b].iter().all(|&j| (j as usize) > i && (j as usize) < rows)
        })
}

/// The pairs of the bed rows `rows` that span at most `b` discs (with `SLEEP`, but for those
/// of two sleeping discs), with `memory` the rows' pair memory. Everything it reads comes by
/// value, so that the stores into `acc` cannot make the compiler reload it.
#[allow(clippy::too_many_arguments)]
fn near_pairs<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool, const SLEEP: bool, L: Lookup>(
    l: L,
    kinematics: Kinematics<'_>,
    asleep: &[bool],
    acc: &mut Accumulators<'_>,
    rows: std::ops::Range<usize>,
    first: &[u32],
    second: &[u32],
    b: usize,
    memory: &mut [ContactMemory],
    law: ContactLaw,
    ctx: ForceContext<'_>,
    tally: &mut ContactTally,
    events: &mut Vec<ContactEvent>,
) {
    let base = first[rows.start] as usize;
    for i in rows {
        for k in l.at(first, i) as usize..l.at(first, i + 1) as usize {
            let j = l.at(second, k) as usize;
            if j - i <= b && !(SLEEP && asleep[i] && asleep[j]) {
                disc_pair::<EVENTS, FRICTION, CONTACT_POINT, L>(l, &kinematics, acc, i, j, l.at_mut(memory, k - base), &law, &ctx, tally, events);
            }
        }
    }
}
