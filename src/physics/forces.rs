//! Force evaluation: every candidate contact of the [`ContactSet`] through its contact law,
//! accumulated into the particles' contact force and torque.

use glam::DVec2;

use super::contacts::{ContactSet, PartnerList};
use super::law::{ContactLaw, ContactOptions, ContactState, ContactTally};
use super::particles::Particles;
use super::walls::Wall;

/// The contact laws of the three pair types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLaws {
    /// Bed disc against bed disc.
    pub bed_bed: ContactLaw,
    /// Projectile against bed disc.
    pub projectile_bed: ContactLaw,
    /// Any disc against a wall.
    pub wall: ContactLaw,
}

/// Clears the accumulators and evaluates every contact once; returns the step's tally.
pub fn evaluate(
    particles: &mut Particles,
    contacts: &mut ContactSet,
    walls: &[Wall],
    laws: &PairLaws,
    options: ContactOptions,
    dt_s: f64,
) -> ContactTally {
    particles.contact_force_n.fill(DVec2::ZERO);
    particles.contact_torque_n_m.fill(0.0);
    let mut tally = ContactTally::default();
    bed_pairs(particles, contacts, &laws.bed_bed, options, dt_s, &mut tally);
    if let Some(p) = particles.projectile() {
        let before = tally.contact_count;
        body_pairs(particles, p, &mut contacts.projectile, &laws.projectile_bed, options, dt_s, &mut tally);
        tally.projectile_contact_count = tally.contact_count - before;
    }
    for (wall, list) in walls.iter().zip(contacts.walls.iter_mut()) {
        wall_contacts(particles, wall, list, &laws.wall, options, dt_s, &mut tally);
    }
    tally
}

/// Geometry of disc `j` against disc `i` if they overlap: (contact, unit normal i→j).
#[inline(always)]
fn disc_contact(p: &Particles, i: usize, j: usize) -> Option<ContactState> {
    let d = p.position_m[j] - p.position_m[i];
    let reach = p.radius_m[i] + p.radius_m[j];
    let dist2 = d.length_squared();
    if dist2 >= reach * reach {
        return None;
    }
    let dist = dist2.sqrt();
    let normal = d / dist;
    let tangent = normal.perp();
    let relative = p.velocity_m_per_s[j] - p.velocity_m_per_s[i];
    Some(ContactState {
        normal,
        overlap_m: reach - dist,
        normal_velocity_m_per_s: relative.dot(normal),
        slip_velocity_m_per_s: relative.dot(tangent)
            - (p.omega_rad_per_s[i] * p.radius_m[i] + p.omega_rad_per_s[j] * p.radius_m[j]),
        inv_smaller_radius_per_m: p.inv_radius_per_m[i].max(p.inv_radius_per_m[j]),
    })
}

/// Applies a contact force on `j` (and its reaction on `i`), with the friction torques.
#[inline(always)]
fn apply_pair(p: &mut Particles, i: usize, j: usize, normal: DVec2, normal_n: f64, tangential_n: f64) {
    let force = normal * normal_n + normal.perp() * tangential_n;
    p.contact_force_n[j] += force;
    p.contact_force_n[i] -= force;
    p.contact_torque_n_m[i] -= tangential_n * p.radius_m[i];
    p.contact_torque_n_m[j] -= tangential_n * p.radius_m[j];
}

fn bed_pairs(
    p: &mut Particles,
    contacts: &mut ContactSet,
    law: &ContactLaw,
    options: ContactOptions,
    dt_s: f64,
    tally: &mut ContactTally,
) {
    let list = &mut contacts.bed;
    for i in 0..list.first.len() - 1 {
        let (a, b) = (list.first[i] as usize, list.first[i + 1] as usize);
        for k in a..b {
            let j = list.second[k] as usize;
            let spring = &mut list.spring_m[k];
            match disc_contact(p, i, j) {
                Some(c) => {
                    let f = law.force(options, &c, spring, dt_s, tally);
                    apply_pair(p, i, j, c.normal, f.normal_n, f.tangential_n);
                }
                None => law.release(spring, tally),
            }
        }
    }
}

fn body_pairs(
    p: &mut Particles,
    body: usize,
    list: &mut PartnerList,
    law: &ContactLaw,
    options: ContactOptions,
    dt_s: f64,
    tally: &mut ContactTally,
) {
    for (j, spring) in list.index.iter().zip(list.spring_m.iter_mut()) {
        let j = *j as usize;
        match disc_contact(p, body, j) {
            Some(c) => {
                let f = law.force(options, &c, spring, dt_s, tally);
                apply_pair(p, body, j, c.normal, f.normal_n, f.tangential_n);
            }
            None => law.release(spring, tally),
        }
    }
}

fn wall_contacts(
    p: &mut Particles,
    wall: &Wall,
    list: &mut PartnerList,
    law: &ContactLaw,
    options: ContactOptions,
    dt_s: f64,
    tally: &mut ContactTally,
) {
    let normal = wall.inward_normal;
    let tangent = normal.perp();
    for (j, spring) in list.index.iter().zip(list.spring_m.iter_mut()) {
        let j = *j as usize;
        let overlap_m = p.radius_m[j] - wall.distance_m(p.position_m[j]);
        if overlap_m <= 0.0 {
            law.release(spring, tally);
            continue;
        }
        let v = p.velocity_m_per_s[j];
        let c = ContactState {
            normal,
            overlap_m,
            normal_velocity_m_per_s: v.dot(normal),
            slip_velocity_m_per_s: v.dot(tangent) - p.omega_rad_per_s[j] * p.radius_m[j],
            inv_smaller_radius_per_m: p.inv_radius_per_m[j],
        };
        let f = law.force(options, &c, spring, dt_s, tally);
        p.contact_force_n[j] += normal * f.normal_n + tangent * f.tangential_n;
        p.contact_torque_n_m[j] -= f.tangential_n * p.radius_m[j];
    }
}
