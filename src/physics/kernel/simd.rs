//! The bed–bed contact arithmetic of four pairs at a time, in AVX2, giving the scalar kernel's
//! bits.
//!
//! A block's near pairs are taken in chunks of [`CHUNK`]. Pass A computes each pair's result
//! in 4-wide lanes — geometry, the contact law with its clamp, Coulomb cap and spring release
//! as blends, force components, torques, every energy term and the contact events' peaks —
//! into a chunk of scratch on the stack, stores the springs and peaks four pairs at a time and
//! emits the few contact events, in pair order. Pass B then walks the chunk's pairs in their
//! canonical order and adds the results into the discs' accumulators and the tally exactly
//! where and in the order the scalar loop does. Each lane performs
//! the scalar code's IEEE operations in its order (`law.rs`, `forces.rs`: no fused
//! multiply–add, the same association), so every lane's numbers are the scalar ones; pass B's
//! sums are the scalar sums. Where the scalar code skips an addition (a pair not touching), pass B adds +0, which
//! leaves every accumulator as it was: they start at +0 and a sum of floats reaches −0 only
//! from −0, so x + 0 and x − 0 are x. tests/kernel.rs holds the two paths to the same bits.
//!
//! Every load is in bounds by the kernel's invariant (the module docs of [`super`]): a pair
//! list that `BedBlocks::index` validated, `row[k]` the row of pair k, and arrays as long as
//! the bed's rows. Each helper that reads or writes through a pointer checks its indices first
//! (a `debug_assert!` of the invariant, or a bound it tests itself).

use std::arch::x86_64::*;
use std::ops::Range;

use glam::DVec2;

use super::{Lookup, Unchecked};
use crate::physics::contacts::{ContactEvent, ContactEventKind, ContactMemory};
use crate::physics::forces::{disc_event, ForceContext};
use crate::physics::law::{ContactLaw, ContactTally, CoulombLimit};
use crate::physics::particles::{Accumulators, Kinematics};

/// Pairs per chunk of scratch (a multiple of the 4 lanes).
const CHUNK: usize = 64;

/// Whether this CPU runs the AVX2 kernel.
pub(crate) fn available() -> bool {
    is_x86_feature_detected!("avx2")
}

/// Pass A's result for each pair of a chunk (zero where a pair does not touch).
struct Scratch {
    force_x_n: [f64; CHUNK],
    force_y_n: [f64; CHUNK],
    torque_i_n_m: [f64; CHUNK],
    torque_j_n_m: [f64; CHUNK],
    elastic_j: [f64; CHUNK],
    dissipated_normal_j: [f64; CHUNK],
    dissipated_friction_j: [f64; CHUNK],
    lever_arm_work_j: [f64; CHUNK],
}

/// The read-only inputs of one block.
pub(crate) struct Block<'a> {
    /// The discs' kinematics.
    pub kinematics: &'a Kinematics<'a>,
    /// Row (first disc) of every pair of the list.
    pub row: &'a [u32],
    /// Partner (second disc) of every pair of the list.
    pub second: &'a [u32],
    /// Pairs of this block, indices into `row` and `second`.
    pub pairs: Range<usize>,
    /// Largest span j − i of a near pair (longer ones are the far pairs, not done here).
    pub span: usize,
    /// The bed–bed law.
    pub law: &'a ContactLaw,
    /// Conventions and step.
    pub ctx: &'a ForceContext<'a>,
}

/// The near pairs of `block` (memory: the block's pair memory, from its first pair), as
/// `BedBlocks`'s scalar loop evaluates them with the same token, to the same bits.
pub(crate) fn near_pairs<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool>(
    token: Unchecked,
    block: &Block<'_>,
    acc: &mut Accumulators<'_>,
    memory: &mut [ContactMemory],
    tally: &mut ContactTally,
    events: &mut Vec<ContactEvent>,
) {
    assert!(available(), "the AVX2 kernel runs only where the CPU has AVX2");
    assert!(block.pairs.end <= block.row.len().min(block.second.len()) && memory.len() == block.pairs.len());
    let mut scratch = Scratch {
        force_x_n: [0.0; CHUNK],
        force_y_n: [0.0; CHUNK],
        torque_i_n_m: [0.0; CHUNK],
        torque_j_n_m: [0.0; CHUNK],
        elastic_j: [0.0; CHUNK],
        dissipated_normal_j: [0.0; CHUNK],
        dissipated_friction_j: [0.0; CHUNK],
        lever_arm_work_j: [0.0; CHUNK],
    };
    let base = block.pairs.start;
    let mut start = base;
    while start < block.pairs.end {
        let chunk = start..(start + CHUNK).min(block.pairs.end);
        // SAFETY: AVX2 is present (asserted above).
        let (count, max_ratio) = unsafe { compute::<EVENTS, FRICTION, CONTACT_POINT>(block, chunk.clone(), &mut memory[chunk.start - base..chunk.end - base], &mut scratch, events) };
        tally.contact_count += count;
        tally.max_overlap_ratio = tally.max_overlap_ratio.max(max_ratio);
        accumulate::<FRICTION, CONTACT_POINT>(token, block, acc, chunk.clone(), &scratch, tally);
        start = chunk.end;
    }
}

/// Pass B: the results of `chunk` into the accumulators and tally, pair by pair in the
/// canonical order (the far pairs skipped, as the scalar loop skips them).
#[inline(always)]
fn accumulate<const FRICTION: bool, const CONTACT_POINT: bool>(l: Unchecked, block: &Block<'_>, acc: &mut Accumulators<'_>, chunk: Range<usize>, s: &Scratch, tally: &mut ContactTally) {
    for (p, k) in chunk.clone().enumerate() {
        let (i, j) = (l.at(block.row, k) as usize, l.at(block.second, k) as usize);
        if j - i > block.span {
            continue;
        }
        let total = DVec2::new(l.at(&s.force_x_n, p), l.at(&s.force_y_n, p));
        let (a, b) = (i - acc.first, j - acc.first);
        *l.at_mut(acc.force_n, b) += total;
        *l.at_mut(acc.force_n, a) -= total;
        if FRICTION {
            *l.at_mut(acc.torque_n_m, a) -= l.at(&s.torque_i_n_m, p);
            *l.at_mut(acc.torque_n_m, b) -= l.at(&s.torque_j_n_m, p);
        }
        tally.elastic_j += l.at(&s.elastic_j, p);
        tally.dissipated_normal_j -= l.at(&s.dissipated_normal_j, p);
        tally.dissipated_friction_j += l.at(&s.dissipated_friction_j, p);
        if CONTACT_POINT {
            tally.lever_arm_work_j += l.at(&s.lever_arm_work_j, p);
        }
    }
}

/// The contact events of a group of four pairs (`changed`: the lanes that begin or end a
/// contact; `touch`: the lanes that touch), in lane order, as `forces::touched` (a begin reports
/// the step's normal force) and `forces::parted` (an end reports the peak) emit them. Rare:
/// kept out of the hot loop.
#[cold]
#[inline(never)]
fn group_events(block: &Block<'_>, (i, j): ([u32; 4], [u32; 4]), changed: i32, touch: i32, normal_n: [f64; 4], peak_before_n: [f64; 4], events: &mut Vec<ContactEvent>) {
    for lane in (0..4).filter(|lane| changed >> lane & 1 == 1) {
        let (kind, force_n) = if touch >> lane & 1 == 1 { (ContactEventKind::Begin, normal_n[lane]) } else { (ContactEventKind::End, peak_before_n[lane]) };
        events.push(disc_event(block.kinematics, kind, i[lane] as usize, j[lane] as usize, force_n));
    }
}

/// Four indices of `s` from `k`, as scalars and as a vector; lanes at or past `end` repeat
/// the last index before it (so every load they lead to is valid; their lanes are masked).
#[inline]
#[target_feature(enable = "avx2")]
fn lanes(l: Unchecked, s: &[u32], k: usize, end: usize) -> ([u32; 4], __m128i) {
    if k + 4 <= end {
        debug_assert!(k + 4 <= s.len(), "kernel index out of bounds");
        // SAFETY: `k + 4 <= end <= s.len()` (the chunk lies in the pair list; asserted above).
        let vector = unsafe { _mm_loadu_si128(s.as_ptr().add(k).cast()) };
        ([l.at(s, k), l.at(s, k + 1), l.at(s, k + 2), l.at(s, k + 3)], vector)
    } else {
        let last = end - 1;
        let scalars = [l.at(s, k), l.at(s, (k + 1).min(last)), l.at(s, (k + 2).min(last)), l.at(s, (k + 3).min(last))];
        // SAFETY: `scalars` is four u32, the width of the load.
        (scalars, unsafe { _mm_loadu_si128(scalars.as_ptr().cast()) })
    }
}

/// The x and y lanes of `s` at four indices.
#[inline]
#[target_feature(enable = "avx2")]
fn gather_vec2(s: &[DVec2], (index, _): ([u32; 4], __m128i)) -> (__m256d, __m256d) {
    debug_assert!(index.iter().all(|&i| (i as usize) < s.len()), "kernel index out of bounds");
    let p = s.as_ptr().cast::<f64>();
    let at = |i: u32| 2 * i as usize;
    // SAFETY: every index is below `s.len()` (the kernel's invariant, asserted above), and a
    // `DVec2` is two f64 (`repr(C)`), so each 16-byte load is inside `s`.
    let (a, b) = unsafe {
        (
            _mm256_set_m128d(_mm_loadu_pd(p.add(at(index[2]))), _mm_loadu_pd(p.add(at(index[0])))),
            _mm256_set_m128d(_mm_loadu_pd(p.add(at(index[3]))), _mm_loadu_pd(p.add(at(index[1])))),
        )
    };
    // a = [x0 y0 x2 y2], b = [x1 y1 x3 y3].
    (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b))
}

/// `s` at four indices (`index`: the same as a vector), by four scalar loads (measured
/// faster than `vgatherdpd` here).
#[inline]
#[target_feature(enable = "avx2")]
fn gather(s: &[f64], (index, _): ([u32; 4], __m128i)) -> __m256d {
    let l = Unchecked::for_validated_pair_list();
    let at = |k: usize| l.at(s, index[k] as usize);
    _mm256_setr_pd(at(0), at(1), at(2), at(3))
}

/// The springs and peak normal forces of pairs `m..m + 4` of `memory` (lanes past its end
/// repeat the last).
#[inline]
#[target_feature(enable = "avx2")]
fn load_memory(memory: &[ContactMemory], m: usize) -> (__m256d, __m256d) {
    if m + 4 <= memory.len() {
        // Each `ContactMemory` is two f64 (`repr(C)`): the spring, then the peak.
        let p = memory.as_ptr().cast::<f64>();
        // SAFETY: pairs m..m + 4 are inside `memory` (checked above): 8 f64 from 2m.
        let (first, second) = unsafe { (_mm256_loadu_pd(p.add(2 * m)), _mm256_loadu_pd(p.add(2 * m + 4))) };
        // [s0 p0 s1 p1], [s2 p2 s3 p3] → [s0 s2 s1 s3], [p0 p2 p1 p3] → lane order.
        let order = |v| _mm256_permute4x64_pd::<0b11_01_10_00>(v);
        (order(_mm256_unpacklo_pd(first, second)), order(_mm256_unpackhi_pd(first, second)))
    } else {
        let l = Unchecked::for_validated_pair_list();
        let at = |k: usize| l.at(memory, (m + k).min(memory.len() - 1));
        (_mm256_setr_pd(at(0).spring_m, at(1).spring_m, at(2).spring_m, at(3).spring_m), _mm256_setr_pd(at(0).peak_normal_n, at(1).peak_normal_n, at(2).peak_normal_n, at(3).peak_normal_n))
    }
}

/// Stores springs and peaks into pairs `m..m + 4` of `memory` (lanes past its end are dropped).
#[inline]
#[target_feature(enable = "avx2")]
fn store_memory(memory: &mut [ContactMemory], m: usize, springs: __m256d, peaks: __m256d) {
    let order = |v| _mm256_permute4x64_pd::<0b11_01_10_00>(v);
    let (springs, peaks) = (order(springs), order(peaks));
    let (first, second) = (_mm256_unpacklo_pd(springs, peaks), _mm256_unpackhi_pd(springs, peaks));
    if m + 4 <= memory.len() {
        let p = memory.as_mut_ptr().cast::<f64>();
        // SAFETY: pairs m..m + 4 are inside `memory` (checked above): 8 f64 from 2m.
        unsafe {
            _mm256_storeu_pd(p.add(2 * m), first);
            _mm256_storeu_pd(p.add(2 * m + 4), second);
        }
    } else {
        let lanes = [to_array(first), to_array(second)];
        for (k, pair) in lanes.as_flattened().chunks_exact(2).enumerate().take(memory.len() - m) {
            memory[m + k] = ContactMemory { spring_m: pair[0], peak_normal_n: pair[1] };
        }
    }
}

/// The lanes of pairs that are near (j − i ≤ `span`) and before the chunk's end (`k` the
/// group's first pair), as a 64-bit lane mask.
#[inline]
#[target_feature(enable = "avx2")]
fn near_lanes(i: __m128i, j: __m128i, span: __m128i, k: usize, end: usize) -> __m256d {
    let far = _mm_cmpgt_epi32(_mm_sub_epi32(j, i), span);
    let past_end = _mm_cmpgt_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32((end - k - 1).min(3) as i32));
    _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_xor_si128(_mm_or_si128(far, past_end), _mm_set1_epi32(-1))))
}

/// The four lanes of `v`, lane 0 first.
#[inline]
#[target_feature(enable = "avx2")]
fn to_array(v: __m256d) -> [f64; 4] {
    let mut lanes = [0.0; 4];
    // SAFETY: `lanes` is four f64, the width of the store (its type, so nothing to assert).
    unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), v) };
    lanes
}

/// Stores four lanes at `out[o..o + 4]`.
#[inline]
#[target_feature(enable = "avx2")]
fn store(out: &mut [f64; CHUNK], o: usize, v: __m256d) {
    debug_assert!(o + 4 <= CHUNK);
    // SAFETY: `o` is 4·g for a group g of a chunk of at most CHUNK pairs, CHUNK a multiple
    // of 4, so `o + 4 <= CHUNK` (asserted above).
    unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(o), v) }
}

/// Pass A over `chunk` (pairs of the list; `memory` their memories, whose springs and peaks
/// it updates): every pair's result into `s` and its contact events into `events`; returns
/// the touching count and the largest overlap ratio.
///
/// Callable only where the CPU has AVX2.
#[target_feature(enable = "avx2")]
fn compute<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool>(block: &Block<'_>, chunk: Range<usize>, memory: &mut [ContactMemory], s: &mut Scratch, events: &mut Vec<ContactEvent>) -> (u32, f64) {
    let l = Unchecked::for_validated_pair_list();
    let p = block.kinematics;
    let law = block.law;
    let options = block.ctx.options;
    let splat = _mm256_set1_pd;
    let (kn, cn, kt, mu, dt) = (
        splat(law.normal_stiffness_n_per_m),
        splat(law.normal_damping_n_s_per_m),
        splat(law.tangential_stiffness_n_per_m),
        splat(law.friction_coefficient),
        splat(block.ctx.dt_s),
    );
    let neg_kt = splat(-law.tangential_stiffness_n_per_m);
    let (zero, half, sign) = (_mm256_setzero_pd(), splat(0.5), splat(-0.0));
    let span = _mm_set1_epi32(block.span.min(i32::MAX as usize) as i32);
    let mut count = 0;
    let mut max_ratio = zero;
    let min_positive = splat(f64::MIN_POSITIVE);
    for (g, k) in chunk.clone().step_by(4).enumerate() {
        let (i, j) = (lanes(l, block.row, k, chunk.end), lanes(l, block.second, k, chunk.end));
        let valid = near_lanes(i.1, j.1, span, k, chunk.end);
        // Geometry (forces::disc_contact).
        let (ri, rj) = (gather(p.radius_m, i), gather(p.radius_m, j));
        let (xi, yi) = gather_vec2(p.position_m, i);
        let (xj, yj) = gather_vec2(p.position_m, j);
        let (dx, dy) = (_mm256_sub_pd(xj, xi), _mm256_sub_pd(yj, yi));
        let reach = _mm256_add_pd(ri, rj);
        let dist2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        // Touching: !(dist2 ≥ reach²), true for NaN as in the scalar test.
        let touch = _mm256_and_pd(valid, _mm256_cmp_pd::<_CMP_NGE_UQ>(dist2, _mm256_mul_pd(reach, reach)));
        let dist = _mm256_sqrt_pd(dist2);
        let (nx, ny) = (_mm256_div_pd(dx, dist), _mm256_div_pd(dy, dist));
        let neg_ny = _mm256_xor_pd(ny, sign);
        let (vxi, vyi) = gather_vec2(p.velocity_m_per_s, i);
        let (vxj, vyj) = gather_vec2(p.velocity_m_per_s, j);
        let (rvx, rvy) = (_mm256_sub_pd(vxj, vxi), _mm256_sub_pd(vyj, vyi));
        let (wi, wj) = (gather(p.omega_rad_per_s, i), gather(p.omega_rad_per_s, j));
        let overlap = _mm256_sub_pd(reach, dist);
        let vn = _mm256_add_pd(_mm256_mul_pd(rvx, nx), _mm256_mul_pd(rvy, ny));
        let slip = _mm256_sub_pd(
            _mm256_add_pd(_mm256_mul_pd(rvx, neg_ny), _mm256_mul_pd(rvy, nx)),
            _mm256_add_pd(_mm256_mul_pd(wi, ri), _mm256_mul_pd(wj, rj)),
        );
        // max(1/r_i, 1/r_j) of the scalar code, as 1/min(r_i, r_j): the same bits (the
        // discs' inverse radii are 1/r, and rounding a division of 1 by a positive radius is
        // monotonic), a division the divider has time for instead of eight loads.
        let inv_smaller = _mm256_div_pd(splat(1.0), _mm256_min_pd(ri, rj));
        // The law (law::ContactLaw::force).
        let elastic_n = _mm256_mul_pd(kn, overlap);
        let mut normal_n = _mm256_sub_pd(elastic_n, _mm256_mul_pd(cn, vn));
        if !options.attractive_normal {
            normal_n = _mm256_max_pd(normal_n, zero);
        }
        let normal_loss = _mm256_mul_pd(_mm256_mul_pd(_mm256_sub_pd(normal_n, elastic_n), vn), dt);
        let (spring_old, peak_before_n) = load_memory(memory, k - chunk.start);
        let (tangential_n, spring, elastic, capped_loss) = if FRICTION {
            let spring = _mm256_add_pd(spring_old, _mm256_mul_pd(slip, dt));
            let tangential_n = _mm256_mul_pd(neg_kt, spring);
            let cap_normal_n = match options.coulomb_limit {
                CoulombLimit::Total => normal_n,
                CoulombLimit::Elastic => elastic_n,
                CoulombLimit::TotalMagnitude => _mm256_andnot_pd(sign, normal_n),
            };
            let cap_n = _mm256_mul_pd(mu, _mm256_max_pd(cap_normal_n, zero));
            let capped = _mm256_cmp_pd::<_CMP_GT_OQ>(_mm256_andnot_pd(sign, tangential_n), cap_n);
            let capped_n = _mm256_or_pd(_mm256_andnot_pd(sign, cap_n), _mm256_and_pd(sign, tangential_n));
            let (tangential_n, spring, loss) = if _mm256_movemask_pd(_mm256_and_pd(capped, touch)) == 0 {
                // No touching pair slides: the divisions of the slider are not needed.
                (tangential_n, spring, zero)
            } else {
                let loss = _mm256_mul_pd(half, _mm256_sub_pd(_mm256_mul_pd(_mm256_mul_pd(kt, spring), spring), _mm256_div_pd(_mm256_mul_pd(capped_n, capped_n), kt)));
                // −capped / kt as the negation of capped / kt: the same bits (division is
                // symmetric in sign), one division fewer.
                let slid_spring = _mm256_xor_pd(_mm256_div_pd(capped_n, kt), sign);
                (_mm256_blendv_pd(tangential_n, capped_n, capped), _mm256_blendv_pd(spring, slid_spring, capped), _mm256_and_pd(loss, capped))
            };
            let elastic = _mm256_mul_pd(half, _mm256_add_pd(_mm256_mul_pd(elastic_n, overlap), _mm256_mul_pd(_mm256_mul_pd(kt, spring), spring)));
            (tangential_n, spring, elastic, loss)
        } else {
            (zero, spring_old, _mm256_mul_pd(_mm256_mul_pd(half, elastic_n), overlap), zero)
        };
        // A pair that does not touch releases a non-zero spring (law::ContactLaw::release).
        let release = _mm256_andnot_pd(touch, _mm256_and_pd(valid, _mm256_cmp_pd::<_CMP_NEQ_UQ>(spring_old, zero)));
        let release_loss = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(half, kt), spring_old), spring_old);
        let friction_loss = _mm256_or_pd(_mm256_and_pd(capped_loss, touch), _mm256_and_pd(release_loss, release));
        let spring_out = _mm256_blendv_pd(_mm256_blendv_pd(spring_old, zero, release), spring, touch);
        // The force on j and the torques (forces::apply_pair).
        let force_x = _mm256_add_pd(_mm256_mul_pd(nx, normal_n), _mm256_mul_pd(neg_ny, tangential_n));
        let force_y = _mm256_add_pd(_mm256_mul_pd(ny, normal_n), _mm256_mul_pd(nx, tangential_n));
        let o = 4 * g;
        store(&mut s.force_x_n, o, _mm256_and_pd(force_x, touch));
        store(&mut s.force_y_n, o, _mm256_and_pd(force_y, touch));
        if FRICTION {
            let (arm_i, arm_j) = if CONTACT_POINT {
                let half_overlap = _mm256_mul_pd(half, overlap);
                (_mm256_sub_pd(ri, half_overlap), _mm256_sub_pd(rj, half_overlap))
            } else {
                (ri, rj)
            };
            store(&mut s.torque_i_n_m, o, _mm256_and_pd(_mm256_mul_pd(tangential_n, arm_i), touch));
            store(&mut s.torque_j_n_m, o, _mm256_and_pd(_mm256_mul_pd(tangential_n, arm_j), touch));
            if CONTACT_POINT {
                let spin_sum = _mm256_add_pd(wi, wj);
                let work = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(tangential_n, half), overlap), spin_sum), dt);
                store(&mut s.lever_arm_work_j, o, _mm256_and_pd(work, touch));
            }
        }
        store(&mut s.elastic_j, o, _mm256_and_pd(elastic, touch));
        store(&mut s.dissipated_normal_j, o, _mm256_and_pd(normal_loss, touch));
        store(&mut s.dissipated_friction_j, o, friction_loss);
        let touch_bits = _mm256_movemask_pd(touch);
        if EVENTS {
            // forces::touched: a touching pair's peak grows to max(F_n, MIN_POSITIVE) (so a
            // clamped contact still counts as open) — `_mm256_max_pd(a, b)` is a > b ? a : b, the
            // scalar test — and a contact begins where the peak was 0; forces::parted: an open
            // contact that no longer touches ends and forgets its peak. Far lanes keep theirs.
            let force_n = _mm256_max_pd(normal_n, min_positive);
            let open = _mm256_cmp_pd::<_CMP_NEQ_UQ>(peak_before_n, zero);
            let ends = _mm256_and_pd(_mm256_andnot_pd(touch, valid), open);
            let peak_n = _mm256_blendv_pd(_mm256_andnot_pd(ends, peak_before_n), _mm256_max_pd(force_n, peak_before_n), touch);
            // Begins (touching, not open) and ends (open, not touching) of the near lanes.
            let changed = _mm256_movemask_pd(_mm256_and_pd(valid, _mm256_xor_pd(touch, open)));
            if changed != 0 {
                group_events(block, (i.0, j.0), changed, touch_bits, to_array(normal_n), to_array(peak_before_n), events);
            }
            store_memory(memory, k - chunk.start, spring_out, peak_n);
        } else {
            store_memory(memory, k - chunk.start, spring_out, peak_before_n);
        }
        let ratio = _mm256_mul_pd(overlap, inv_smaller);
        max_ratio = _mm256_max_pd(_mm256_and_pd(ratio, touch), max_ratio);
        count += touch_bits.count_ones();
    }
    (count, to_array(max_ratio).iter().fold(0.0, |m, &r| f64::max(m, r)))
}
