//! The bed–bed force loop on the rayon pool, bit for bit equal to the serial loop.
//!
//! Blocks of [`ROWS_PER_BLOCK`] rows evaluate their pairs in parallel, writing each pair's
//! force into its own slot (and their tallies and events into their own block); then every
//! disc gathers its pair forces in ascending pair order — first the pairs where it is the
//! second disc (rows before its own), then its own row — which is the order in which the serial
//! loop adds them. Blocks' tallies and events are merged in block order, as the serial loop
//! does. So the sums, hence the run, do not depend on the number of threads.

use glam::DVec2;
use rayon::prelude::*;

use super::contacts::{ContactEvent, ContactMemory, PairList};
use super::forces::{disc_pair_force, pair_force, ForceContext, ROWS_PER_BLOCK};
use super::law::ContactTally;
use super::particles::Particles;

/// One bed pair's result: the force on its second disc and the tangential component, or
/// nothing when the discs do not touch.
#[derive(Clone, Copy, Debug, Default)]
struct PairResult {
    force_n: DVec2,
    tangential_n: f64,
    touching: bool,
}

/// Scratch memory of the parallel loop: per-pair results and, per disc, the pairs where it
/// is the second disc (the transpose of the pair list, rebuilt with the list).
#[derive(Clone, Debug, Default)]
pub struct ParallelForces {
    results: Vec<PairResult>,
    incoming_first: Vec<u32>,
    incoming_pair: Vec<u32>,
}

/// Discs per chunk of the gather.
const DISCS_PER_CHUNK: usize = 512;

impl ParallelForces {
    /// Indexes a freshly built pair list (call after every neighbour rebuild).
    pub fn index(&mut self, list: &PairList) {
        let rows = list.first.len().saturating_sub(1);
        let mut counts = vec![0u32; rows + 1];
        for &j in &list.second {
            counts[j as usize + 1] += 1;
        }
        for i in 0..rows {
            counts[i + 1] += counts[i];
        }
        let mut next = counts.clone();
        self.incoming_pair.resize(list.second.len(), 0);
        // Rows in ascending order, so each disc's incoming pairs come out ascending.
        for i in 0..rows {
            for k in list.first[i] as usize..list.first[i + 1] as usize {
                let j = list.second[k] as usize;
                self.incoming_pair[next[j] as usize] = k as u32;
                next[j] += 1;
            }
        }
        self.incoming_first = counts;
        self.results.resize(list.second.len(), PairResult::default());
    }

    /// Evaluates every bed–bed pair into the discs' force and torque accumulators (which must
    /// hold zeros), merging into `tally` and `events` in the serial order.
    pub fn bed_pairs<const EVENTS: bool, const FRICTION: bool>(
        &mut self,
        p: &mut Particles,
        list: &mut PairList,
        ctx: &ForceContext<'_>,
        tally: &mut ContactTally,
        events: &mut Vec<ContactEvent>,
    ) {
        let rows = list.first.len() - 1;
        debug_assert_eq!(self.results.len(), list.second.len(), "index() after each rebuild");
        debug_assert_eq!(self.incoming_first.len(), rows + 1, "index() after each rebuild");
        let law = &ctx.laws.bed_bed;
        // Split the per-pair memory and results at block boundaries.
        let mut blocks: Vec<(usize, usize, &mut [ContactMemory], &mut [PairResult])> = Vec::new();
        let (mut memory, mut results) = (&mut list.memory[..], &mut self.results[..]);
        for start in (0..rows).step_by(ROWS_PER_BLOCK) {
            let end = (start + ROWS_PER_BLOCK).min(rows);
            let len = (list.first[end] - list.first[start]) as usize;
            let (m, m_rest) = memory.split_at_mut(len);
            let (r, r_rest) = results.split_at_mut(len);
            blocks.push((start, end, m, r));
            memory = m_rest;
            results = r_rest;
        }
        let (first, second) = (&list.first, &list.second);
        let discs: &Particles = p;
        let merged: Vec<(ContactTally, Vec<ContactEvent>)> = blocks
            .into_par_iter()
            .map(|(start, end, memory, results)| {
                let mut block = ContactTally::default();
                let mut block_events = Vec::new();
                let base = first[start] as usize;
                for i in start..end {
                    for k in first[i] as usize..first[i + 1] as usize {
                        let j = second[k] as usize;
                        let slot = k - base;
                        results[slot] = match disc_pair_force::<EVENTS, FRICTION>(discs, i, j, &mut memory[slot], law, ctx, &mut block, &mut block_events) {
                            Some((normal, f)) => PairResult {
                                force_n: pair_force(normal, f.normal_n, f.tangential_n),
                                tangential_n: f.tangential_n,
                                touching: true,
                            },
                            None => PairResult::default(),
                        };
                    }
                }
                (block, block_events)
            })
            .collect();
        for (block, block_events) in &merged {
            tally.merge(block);
            events.extend_from_slice(block_events);
        }
        // Gather, disc by disc, in ascending pair order.
        let (results, incoming_first, incoming_pair) = (&self.results, &self.incoming_first, &self.incoming_pair);
        let radius = &p.radius_m;
        p.contact_force_n[..rows]
            .par_chunks_mut(DISCS_PER_CHUNK)
            .zip(p.contact_torque_n_m[..rows].par_chunks_mut(DISCS_PER_CHUNK))
            .enumerate()
            .for_each(|(c, (force, torque))| {
                for (offset, (f, t)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
                    let i = c * DISCS_PER_CHUNK + offset;
                    for &k in &incoming_pair[incoming_first[i] as usize..incoming_first[i + 1] as usize] {
                        let r = results[k as usize];
                        if r.touching {
                            *f += r.force_n;
                            if FRICTION {
                                *t -= r.tangential_n * radius[i];
                            }
                        }
                    }
                    for r in &results[first[i] as usize..first[i + 1] as usize] {
                        if r.touching {
                            *f -= r.force_n;
                            if FRICTION {
                                *t -= r.tangential_n * radius[i];
                            }
                        }
                    }
                }
            });
    }
}
