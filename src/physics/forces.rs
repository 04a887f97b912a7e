//! Force evaluation: every candidate contact of the [`ContactSet`] through its contact law,
//! accumulated into the particles' contact force and torque, with contact events on request.
//!
//! Each loop is compiled twice through `EVENTS`: without events the peak-force memory is
//! never touched, so a run that records no contacts pays nothing for them; twice through
//! `FRICTION`: a pair type without friction has no tangential spring, slider or torque; and
//! the pair loops twice through `CONTACT_POINT` (the lever arm r − δ/2 and its work), so the
//! default lever arm costs nothing for the option.

use glam::DVec2;

use super::kernel::{Checked, Kernel, Lookup};
use super::contacts::{wall_body, ContactEvent, ContactEventKind, ContactMemory, ContactSet, PartnerList};
use super::bed_blocks::BedBlocks;
use super::law::{ContactForce, ContactLaw, ContactOptions, ContactState, ContactTally, LeverArm};
use super::particles::{Accumulators, Kinematics, Particles};
use super::walls::Wall;

/// The contact laws of the three pair types.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PairLaws {
    /// Bed disc against bed disc.
    pub bed_bed: ContactLaw,
    /// Projectile against bed disc.
    pub projectile_bed: ContactLaw,
    /// Any disc against a wall.
    pub wall: ContactLaw,
}

impl PairLaws {
    /// Whether any contact can exert a torque (some law has friction); without, discs keep
    /// their spin and the stepper skips the angular kicks.
    pub fn exert_torque(&self) -> bool {
        self.bed_bed.has_friction() || self.projectile_bed.has_friction() || self.wall.has_friction()
    }
}

/// Everything a force evaluation reads besides the state.
#[derive(Clone, Copy, Debug)]
pub struct ForceContext<'a> {
    /// The walls, in the order of the contact set's wall lists.
    pub walls: &'a [Wall],
    /// Contact laws.
    pub laws: &'a PairLaws,
    /// Conventions.
    pub options: ContactOptions,
    /// Step (s); zero evaluates forces without advancing springs.
    pub dt_s: f64,
    /// Indexing of the bed–bed loop.
    pub kernel: Kernel,
}

/// Clears the accumulators and evaluates every contact once; returns the step's tally.
/// With `EVENTS`, contact begins and ends are appended to `events`. The bed–bed pairs run in
/// the canonical order of `blocks` (indexed for the current pair list), on the rayon pool with
/// `parallel`; the result is bit for bit the same either way. With `sleeping` (some disc is
/// asleep), contacts between sleeping discs and of sleeping discs with walls are skipped:
/// their loads are held by [`super::sleep::Sleep`].
#[allow(clippy::too_many_arguments)]
pub fn evaluate<const EVENTS: bool>(
    particles: &mut Particles,
    contacts: &mut ContactSet,
    ctx: &ForceContext<'_>,
    events: &mut Vec<ContactEvent>,
    blocks: &BedBlocks,
    parallel: bool,
    sleeping: bool,
) -> ContactTally {
    // The bed discs' accumulators are cleared by the bed–bed loop; the rest (the projectile) here.
    let bed = particles.bed_len();
    particles.contact_force_n[bed..].fill(DVec2::ZERO);
    particles.contact_torque_n_m[bed..].fill(0.0);
    let mut tally = ContactTally::default();
    // Each pair type's loop is compiled with or without the tangential spring, as its law
    // needs, and the pair loops with the lever arm of the scene.
    let contact_point = ctx.options.lever_arm == LeverArm::ContactPoint;
    macro_rules! with_friction {
        ($law:expr, $($call:ident)::+, $args:tt) => {
            if $law.has_friction() {
                $($call)::+::<EVENTS, true> $args
            } else {
                $($call)::+::<EVENTS, false> $args
            }
        };
    }
    macro_rules! with_lever_arm {
        ($law:expr, $($call:ident)::+, $args:tt) => {
            match ($law.has_friction(), contact_point) {
                (true, false) => $($call)::+::<EVENTS, true, false> $args,
                (true, true) => $($call)::+::<EVENTS, true, true> $args,
                (false, _) => $($call)::+::<EVENTS, false, false> $args,
            }
        };
    }
    // The bed–bed loop is also compiled with or without the sleeping-pair test.
    macro_rules! bed_pairs {
        ($friction:literal, $contact_point:literal, $sleep:literal) => {
            blocks.bed_pairs::<EVENTS, $friction, $contact_point, $sleep>(particles, &mut contacts.bed, ctx, &mut tally, events, parallel)
        };
    }
    match (ctx.laws.bed_bed.has_friction(), contact_point, sleeping) {
        (true, false, true) => bed_pairs!(true, false, true),
        (true, false, false) => bed_pairs!(true, false, false),
        (true, true, true) => bed_pairs!(true, true, true),
        (true, true, false) => bed_pairs!(true, true, false),
        (false, _, true) => bed_pairs!(false, false, true),
        (false, _, false) => bed_pairs!(false, false, false),
    }
    if let Some(p) = particles.projectile() {
        let before = tally.contact_count;
        let list = &mut contacts.projectile;
        with_lever_arm!(ctx.laws.projectile_bed, body_pairs, (particles, p, list, ctx, &mut tally, events));
        tally.projectile_contact_count = tally.contact_count - before;
    }
    for (w, (wall, list)) in ctx.walls.iter().zip(contacts.walls.iter_mut()).enumerate() {
        with_friction!(ctx.laws.wall, wall_contacts, (particles, sleeping, w, wall, list, ctx, &mut tally, events));
    }
    tally
}

/// Geometry of disc `j` against disc `i` if they overlap (normal i→j), read through `l`.
#[inline(always)]
pub(super) fn disc_contact<L: Lookup>(l: L, p: &Kinematics<'_>, i: usize, j: usize) -> Option<ContactState> {
    let (ri, rj) = (l.at(p.radius_m, i), l.at(p.radius_m, j));
    let d = l.at(p.position_m, j) - l.at(p.position_m, i);
    let reach = ri + rj;
    let dist2 = d.length_squared();
    if dist2 >= reach * reach {
        return None;
    }
    let dist = dist2.sqrt();
    let normal = d / dist;
    let tangent = normal.perp();
    let relative = l.at(p.velocity_m_per_s, j) - l.at(p.velocity_m_per_s, i);
    Some(ContactState {
        normal,
        overlap_m: reach - dist,
        normal_velocity_m_per_s: relative.dot(normal),
        slip_velocity_m_per_s: relative.dot(tangent) - (l.at(p.omega_rad_per_s, i) * ri + l.at(p.omega_rad_per_s, j) * rj),
        inv_smaller_radius_per_m: l.at(p.inv_radius_per_m, i).max(l.at(p.inv_radius_per_m, j)),
    })
}

/// Applies a contact force on `j` (and its reaction on `i`), with the friction torques at
/// the lever arms r (or, with `CONTACT_POINT`, r − δ/2, booking the torques' work beyond the
/// slip's).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn apply_pair<const FRICTION: bool, const CONTACT_POINT: bool, L: Lookup>(
    l: L,
    p: &Kinematics<'_>,
    acc: &mut Accumulators<'_>,
    i: usize,
    j: usize,
    contact: &ContactState,
    force: ContactForce,
    ctx: &ForceContext<'_>,
    tally: &mut ContactTally,
) {
    let normal = contact.normal;
    let tangential_n = force.tangential_n;
    let total = normal * force.normal_n + normal.perp() * tangential_n;
    let (a, b) = (i - acc.first, j - acc.first);
    *l.at_mut(acc.force_n, b) += total;
    *l.at_mut(acc.force_n, a) -= total;
    if FRICTION {
        let lever = if CONTACT_POINT { LeverArm::ContactPoint } else { LeverArm::Radius };
        let overlap_m = contact.overlap_m;
        *l.at_mut(acc.torque_n_m, a) -= tangential_n * lever.pair_arm_m(l.at(p.radius_m, i), overlap_m);
        *l.at_mut(acc.torque_n_m, b) -= tangential_n * lever.pair_arm_m(l.at(p.radius_m, j), overlap_m);
        if CONTACT_POINT {
            // Torque power −F_t·(a_i ω_i + a_j ω_j) against the slip's −F_t·(r_i ω_i + r_j ω_j).
            let spin_sum = l.at(p.omega_rad_per_s, i) + l.at(p.omega_rad_per_s, j);
            tally.lever_arm_work_j += tangential_n * 0.5 * overlap_m * spin_sum * ctx.dt_s;
        }
    }
}

/// Updates the peak force of a touching contact, emitting a begin event on its first step.
/// The common case (an open contact below its peak) is one compare and no store.
#[inline(always)]
fn touched(memory: &mut ContactMemory, normal_n: f64, event: impl FnOnce(f64) -> ContactEvent, events: &mut Vec<ContactEvent>) {
    // Floored above zero so a clamped (zero-force) contact still counts as open.
    let force = normal_n.max(f64::MIN_POSITIVE);
    if force > memory.peak_normal_n {
        if memory.peak_normal_n == 0.0 {
            events.push(event(normal_n));
        }
        memory.peak_normal_n = force;
    }
}

/// Emits the end event of a contact that was open, and forgets its peak.
#[inline(always)]
fn parted(memory: &mut ContactMemory, event: impl FnOnce(f64) -> ContactEvent, events: &mut Vec<ContactEvent>) {
    if memory.peak_normal_n != 0.0 {
        events.push(event(memory.peak_normal_n));
        memory.peak_normal_n = 0.0;
    }
}

/// A disc–disc event from the current geometry (normal i→j, point on i's surface).
pub(crate) fn disc_event(p: &Kinematics<'_>, kind: ContactEventKind, i: usize, j: usize, peak_normal_force_n: f64) -> ContactEvent {
    let d = p.position_m[j] - p.position_m[i];
    let dist = d.length();
    let normal = if dist > 0.0 { d / dist } else { DVec2::Y };
    ContactEvent {
        kind,
        first: i.min(j) as u32,
        second: i.max(j) as u32,
        point_m: p.position_m[i] + normal * p.radius_m[i],
        normal: if i < j { normal } else { -normal },
        overlap_m: p.radius_m[i] + p.radius_m[j] - dist,
        peak_normal_force_n,
    }
}

/// Evaluates one disc–disc candidate into `acc` (which must hold both discs): force,
/// tally and (with `EVENTS`) its events.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn disc_pair<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool, L: Lookup>(
    l: L,
    p: &Kinematics<'_>,
    acc: &mut Accumulators<'_>,
    i: usize,
    j: usize,
    memory: &mut ContactMemory,
    law: &ContactLaw,
    ctx: &ForceContext<'_>,
    tally: &mut ContactTally,
    events: &mut Vec<ContactEvent>,
) {
    match disc_contact(l, p, i, j) {
        Some(c) => {
            let f = law.force::<FRICTION>(ctx.options, &c, &mut memory.spring_m, ctx.dt_s, tally);
            apply_pair::<FRICTION, CONTACT_POINT, L>(l, p, acc, i, j, &c, f, ctx, tally);
            if EVENTS {
                touched(memory, f.normal_n, |n| disc_event(p, ContactEventKind::Begin, i, j, n), events);
            }
        }
        None => {
            law.release(&mut memory.spring_m, tally);
            if EVENTS {
                parted(memory, |n| disc_event(p, ContactEventKind::End, i, j, n), events);
            }
        }
    }
}

fn body_pairs<const EVENTS: bool, const FRICTION: bool, const CONTACT_POINT: bool>(
    p: &mut Particles,
    body: usize,
    list: &mut PartnerList,
    ctx: &ForceContext<'_>,
    tally: &mut ContactTally,
    events: &mut Vec<ContactEvent>,
) {
    let law = &ctx.laws.projectile_bed;
    let (kinematics, _, mut acc) = p.kernel_views();
    for (j, memory) in list.index.iter().zip(list.memory.iter_mut()) {
        disc_pair::<EVENTS, FRICTION, CONTACT_POINT, _>(Checked, &kinematics, &mut acc, body, *j as usize, memory, law, ctx, tally, events);
    }
}

#[allow(clippy::too_many_arguments)]
/// Geometry of disc `j` against `wall` if it overlaps (normal from the wall into the domain).
#[inline(always)]
pub(super) fn wall_contact(p: &Particles, wall: &Wall, j: usize) -> Option<ContactState> {
    let normal = wall.inward_normal;
    let overlap_m = p.radius_m[j] - wall.distance_m(p.position_m[j]);
    if overlap_m <= 0.0 {
        return None;
    }
    let v = p.velocity_m_per_s[j];
    Some(ContactState {
        normal,
        overlap_m,
        normal_velocity_m_per_s: v.dot(normal),
        slip_velocity_m_per_s: v.dot(normal.perp()) - p.omega_rad_per_s[j] * p.radius_m[j],
        inv_smaller_radius_per_m: p.inv_radius_per_m[j],
    })
}

fn wall_contacts<const EVENTS: bool, const FRICTION: bool>(
    p: &mut Particles,
    sleeping: bool,
    wall_index: usize,
    wall: &Wall,
    list: &mut PartnerList,
    ctx: &ForceContext<'_>,
    tally: &mut ContactTally,
    events: &mut Vec<ContactEvent>,
) {
    let law = &ctx.laws.wall;
    let normal = wall.inward_normal;
    let tangent = normal.perp();
    for (j, memory) in list.index.iter().zip(list.memory.iter_mut()) {
        let j = *j as usize;
        let event = |kind, n| ContactEvent {
            kind,
            first: j as u32,
            second: wall_body(wall_index),
            point_m: p.position_m[j] - normal * p.radius_m[j],
            normal,
            overlap_m: p.radius_m[j] - wall.distance_m(p.position_m[j]),
            peak_normal_force_n: n,
        };
        if sleeping && p.asleep[j] {
            // Held in the disc's sleeping load (physics::sleep): nothing moves.
            continue;
        }
        let Some(c) = wall_contact(p, wall, j) else {
            law.release(&mut memory.spring_m, tally);
            if EVENTS {
                parted(memory, |n| event(ContactEventKind::End, n), events);
            }
            continue;
        };
        let f = law.force::<FRICTION>(ctx.options, &c, &mut memory.spring_m, ctx.dt_s, tally);
        if EVENTS {
            touched(memory, f.normal_n, |n| event(ContactEventKind::Begin, n), events);
        }
        p.contact_force_n[j] += normal * f.normal_n + tangent * f.tangential_n;
        if FRICTION {
            p.contact_torque_n_m[j] -= f.tangential_n * p.radius_m[j];
        }
    }
}
