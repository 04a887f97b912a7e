//! The force of every touching contact of one step, for a sink that asks for them
//! ([`super::StepSink::wants_contact_forces`]).
//!
//! The stepper calls [`collect`] just before its force evaluation, on the same state (new
//! positions, half-step velocities, the springs before their update) and through the same
//! geometry and law functions as the kernel, so each force is the one that step applies;
//! the springs and the ledger are not touched (the law works on copies). With sleeping discs,
//! the contacts the kernel skips (between two sleeping discs, of a sleeping disc with a wall)
//! are left out: their loads are held by [`super::sleep`], so the records then no longer add
//! up to those discs' forces.

use glam::DVec2;

use super::contacts::{wall_body, ContactSet};
use super::forces::{disc_contact, wall_contact, ForceContext};
use super::kernel::Checked;
use super::law::{ContactLaw, ContactState, ContactTally};
use super::particles::Particles;

/// The force of one touching contact. Bodies are ordered as in contact events: `first` is
/// the smaller disc index (the disc of a wall contact), `second` the other disc, or
/// `u32::MAX − wall index` for a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForceRecord {
    /// First body.
    pub first: u32,
    /// Second body.
    pub second: u32,
    /// Unit normal from the first body to the second.
    pub normal: DVec2,
    /// Overlap δ (m).
    pub overlap_m: f64,
    /// Normal force on the second body along `normal` (N; positive pushes the bodies apart).
    pub normal_force_n: f64,
    /// Tangential force on the second body along `ẑ × normal` (N). The first body gets the
    /// opposite of the normal and tangential forces.
    pub tangential_force_n: f64,
}

/// Appends to `out` the force of every touching contact of `contacts` in the state of
/// `particles`, as a force evaluation with `ctx` would apply it (with `sleeping`, as it does
/// when some disc sleeps), in pair-list order: the bed pairs row by row, then the projectile's
/// contacts, then each wall's.
pub fn collect(particles: &Particles, contacts: &ContactSet, ctx: &ForceContext<'_>, sleeping: bool, out: &mut Vec<ContactForceRecord>) {
    let kinematics = particles.kinematics();
    let asleep = &particles.asleep;
    let bed = &contacts.bed;
    for i in 0..bed.first.len().saturating_sub(1) {
        for k in bed.first[i] as usize..bed.first[i + 1] as usize {
            let j = bed.second[k] as usize;
            if sleeping && asleep[i] && asleep[j] {
                continue;
            }
            if let Some(c) = disc_contact(Checked, &kinematics, i, j) {
                out.push(disc_record(i, j, &c, &ctx.laws.bed_bed, bed.memory[k].spring_m, ctx));
            }
        }
    }
    if let Some(p) = particles.projectile() {
        let list = &contacts.projectile;
        for (j, memory) in list.index.iter().zip(&list.memory) {
            if let Some(c) = disc_contact(Checked, &kinematics, p, *j as usize) {
                out.push(disc_record(p, *j as usize, &c, &ctx.laws.projectile_bed, memory.spring_m, ctx));
            }
        }
    }
    for (w, (wall, list)) in ctx.walls.iter().zip(&contacts.walls).enumerate() {
        for (j, memory) in list.index.iter().zip(&list.memory) {
            let j = *j as usize;
            if sleeping && asleep[j] {
                continue;
            }
            if let Some(c) = wall_contact(particles, wall, j) {
                let (normal_force_n, tangential_force_n) = law_force(&ctx.laws.wall, &c, memory.spring_m, ctx);
                // The law's normal points from the wall to the disc and its force acts on the
                // disc; seen from the disc (first) the normal and both forces change sign,
                // which leaves the components as they are.
                out.push(ContactForceRecord {
                    first: j as u32,
                    second: wall_body(w),
                    normal: -c.normal,
                    overlap_m: c.overlap_m,
                    normal_force_n,
                    tangential_force_n,
                });
            }
        }
    }
}

/// The record of the disc pair (i, j) whose law gives the force on `j` along the normal i→j.
/// Swapping the bodies reverses the normal, its perpendicular and the force alike, so the
/// components keep their values in the (smaller, larger) order.
fn disc_record(i: usize, j: usize, c: &ContactState, law: &ContactLaw, spring_m: f64, ctx: &ForceContext<'_>) -> ContactForceRecord {
    let (normal_force_n, tangential_force_n) = law_force(law, c, spring_m, ctx);
    ContactForceRecord {
        first: i.min(j) as u32,
        second: i.max(j) as u32,
        normal: if i < j { c.normal } else { -c.normal },
        overlap_m: c.overlap_m,
        normal_force_n,
        tangential_force_n,
    }
}

/// The law's normal and tangential force on a copy of the spring (the real one is advanced
/// by the force evaluation that follows).
fn law_force(law: &ContactLaw, c: &ContactState, spring_m: f64, ctx: &ForceContext<'_>) -> (f64, f64) {
    let f = law.force_on_copy(ctx.options, c, spring_m, ctx.dt_s, &mut ContactTally::default());
    (f.normal_n, f.tangential_n)
}
