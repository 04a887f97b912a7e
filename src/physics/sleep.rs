//! Sleeping discs: bed discs at rest stop being integrated, and wake when the force on them
//! changes.
//!
//! A bed disc is *calm* in a step when its speed and the speed ω·r of its rim are below
//! [`SleepConfig::speed_m_per_s`] and its net force (contacts + weight) is below half
//! [`SleepConfig::force_ratio`] × its weight (and its contact torque below the torque of such a
//! force at its rim). After [`SleepConfig::calm_steps`] calm steps in a
//! row it falls asleep: its velocity and spin are set to zero (their kinetic energy is booked
//! as the ledger's `slept_j`) and it is no longer integrated. A contact between two sleeping
//! discs, or between a sleeping disc and a wall, is then constant — nothing in it moves — so
//! the force kernel skips it, and each sleeping disc carries the sum of such contacts as its
//! *held load*, recomputed from scratch whenever one of its partners falls asleep or wakes.
//! Contacts with awake discs (and with the projectile, which never sleeps) are evaluated every
//! step as usual. A sleeping disc wakes as soon as its net force (held + evaluated + weight)
//! exceeds `force_ratio` × its weight, or its torque that of such a force at its rim: a push,
//! a couple, or a support taken away.
//!
//! Held loads depend on positions, springs and sleep flags only, and every transition is
//! applied in disc order, so runs stay deterministic and the same on any number of threads.

use glam::DVec2;

use super::contacts::{ContactSet, PairList};
use super::forces::{disc_contact, wall_contact, ForceContext};
use super::kernel::Checked;
use super::law::{ContactLaw, ContactState, ContactTally};
use super::particles::Particles;

/// When bed discs fall asleep and wake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SleepConfig {
    /// A disc is calm while its speed and its rim's speed ω·r are below this (m/s).
    pub speed_m_per_s: f64,
    /// A sleeping disc wakes when its net force exceeds this fraction of its weight; an awake
    /// disc is calm while its net force is below half of it (dimensionless).
    pub force_ratio: f64,
    /// Calm steps in a row before a disc falls asleep.
    pub calm_steps: u32,
}

/// What sleeping reads besides the discs: its rule, gravity, and the contacts with the laws that
/// hold them.
pub struct SleepInputs<'a> {
    /// The rule.
    pub config: &'a SleepConfig,
    /// Gravitational acceleration (m/s²).
    pub gravity_m_per_s2: DVec2,
    /// Candidate contacts with their springs.
    pub contacts: &'a ContactSet,
    /// The bed pairs of each disc, indexed for `contacts`.
    pub incidence: &'a Incidence,
    /// Walls, laws and conventions (its step is not used: held contacts do not move).
    pub laws: ForceContext<'a>,
}

/// The constant load of a sleeping disc's contacts with sleeping partners and walls.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct HeldLoad {
    force_n: DVec2,
    torque_n_m: f64,
    /// Half the elastic energy of each held disc–disc contact (the partner holds the other
    /// half), all of a wall contact's (J).
    elastic_j: f64,
    /// Held contacts counted in halves, on the same terms.
    half_contacts: u32,
    max_overlap_ratio: f64,
}

/// The bed pairs each disc takes part in, in ascending partner order: the reverse of the
/// pair list's rows plus the rows themselves. Re-indexed after every neighbour rebuild.
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    start: Vec<u32>,
    /// (pair index in the list, partner disc).
    entries: Vec<(u32, u32)>,
}

impl Incidence {
    /// Indexes the pairs of `list` over its `rows` bed discs.
    pub fn index(&mut self, list: &PairList) {
        let rows = list.first.len().saturating_sub(1);
        self.start.clear();
        self.start.resize(rows + 1, 0);
        for i in 0..rows {
            self.start[i + 1] += list.first[i + 1] - list.first[i];
            for &j in &list.second[list.first[i] as usize..list.first[i + 1] as usize] {
                self.start[j as usize + 1] += 1;
            }
        }
        for i in 0..rows {
            self.start[i + 1] += self.start[i];
        }
        self.entries.clear();
        self.entries.resize(self.start[rows] as usize, (0, 0));
        let mut fill: Vec<u32> = self.start[..rows].to_vec();
        // Rows ascend, so every disc receives its smaller partners in order, and then (at its
        // own row) its larger ones.
        for i in 0..rows {
            for k in list.first[i] as usize..list.first[i + 1] as usize {
                let j = list.second[k] as usize;
                for (disc, partner) in [(i, j), (j, i)] {
                    self.entries[fill[disc] as usize] = (k as u32, partner as u32);
                    fill[disc] += 1;
                }
            }
        }
    }

    fn of(&self, disc: usize) -> &[(u32, u32)] {
        match self.start.get(disc + 1) {
            Some(&end) => &self.entries[self.start[disc] as usize..end as usize],
            None => &[],
        }
    }
}

/// The sleep state of the bed discs (the flags themselves are [`Particles::asleep`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sleep {
    /// Calm steps in a row of each awake disc.
    calm_steps: Vec<u32>,
    held: Vec<HeldLoad>,
    asleep_count: usize,
    /// Scratch: discs whose held load is to be recomputed, and their marks.
    dirty: Vec<u32>,
    marked: Vec<bool>,
}

/// The kinetic energy taken from discs that fell asleep in a step (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SleptEnergy {
    /// Translational part (J).
    pub kinetic_j: f64,
    /// Rotational part (J).
    pub rotational_j: f64,
}

impl Sleep {
    /// Number of discs asleep.
    pub fn asleep_count(&self) -> usize {
        self.asleep_count
    }

    /// A state to be restored by [`super::Stepper::resume`], with these calm counters (from a
    /// checkpoint; empty without sleeping).
    pub fn with_calm_steps(calm_steps: Vec<u32>) -> Self {
        Self { calm_steps, ..Self::default() }
    }

    /// Calm steps in a row of each disc (zero for sleeping discs), for checkpoints.
    pub fn calm_steps(&self) -> &[u32] {
        &self.calm_steps
    }

    /// Restores the state of `particles` (whose sleep flags are set) with the calm counters
    /// `calm_steps` (empty: all zero), recomputing every held load.
    pub fn restore(&mut self, calm_steps: &[u32], particles: &Particles, inputs: &SleepInputs<'_>) {
        let n = particles.len();
        self.calm_steps = if calm_steps.is_empty() { vec![0; n] } else { calm_steps.to_vec() };
        self.held = vec![HeldLoad::default(); n];
        self.marked = vec![false; n];
        self.asleep_count = particles.asleep.iter().filter(|a| **a).count();
        for i in 0..n {
            if particles.asleep[i] {
                self.held[i] = held_load(i, particles, inputs);
            }
        }
    }

    /// Adds the held loads of the sleeping discs to their accumulators and to `tally`, then
    /// wakes every sleeping disc whose net force exceeds the threshold.
    pub fn hold_and_wake(&mut self, inputs: &SleepInputs<'_>, particles: &mut Particles, tally: &mut ContactTally) {
        if self.asleep_count == 0 {
            return;
        }
        let gravity_m_per_s2 = inputs.gravity_m_per_s2;
        let wake_ratio = inputs.config.force_ratio * gravity_m_per_s2.length();
        let mut half_contacts = 0;
        for i in 0..particles.bed_len() {
            if !particles.asleep[i] {
                continue;
            }
            let held = self.held[i];
            particles.contact_force_n[i] += held.force_n;
            particles.contact_torque_n_m[i] += held.torque_n_m;
            tally.elastic_j += held.elastic_j;
            tally.max_overlap_ratio = tally.max_overlap_ratio.max(held.max_overlap_ratio);
            half_contacts += held.half_contacts;
            if !balanced(particles, i, gravity_m_per_s2, wake_ratio) {
                particles.asleep[i] = false;
                self.asleep_count -= 1;
                self.calm_steps[i] = 0;
                self.mark(i);
                self.mark_partners(i, particles, inputs.incidence);
            }
        }
        tally.contact_count += half_contacts / 2;
        self.recompute_marked(particles, inputs);
    }

    /// Counts the calm steps of the awake bed discs after the step's second kick and puts
    /// those calm long enough to sleep; returns the kinetic energy taken from them.
    pub fn fall_asleep(&mut self, inputs: &SleepInputs<'_>, particles: &mut Particles) -> SleptEnergy {
        let (config, gravity_m_per_s2) = (inputs.config, inputs.gravity_m_per_s2);
        let speed2 = config.speed_m_per_s * config.speed_m_per_s;
        let calm_ratio = 0.5 * config.force_ratio * gravity_m_per_s2.length();
        let mut slept = SleptEnergy::default();
        for i in 0..particles.bed_len() {
            if particles.asleep[i] {
                continue;
            }
            let (m, v, w, r) = (particles.mass_kg[i], particles.velocity_m_per_s[i], particles.omega_rad_per_s[i], particles.radius_m[i]);
            let calm = v.length_squared() < speed2 && (w * r).powi(2) < speed2 && balanced(particles, i, gravity_m_per_s2, calm_ratio);
            self.calm_steps[i] = if calm { self.calm_steps[i] + 1 } else { 0 };
            if self.calm_steps[i] >= config.calm_steps {
                slept.kinetic_j += 0.5 * m * v.length_squared();
                slept.rotational_j += 0.5 * particles.inertia_kg_m2(i) * w * w;
                particles.velocity_m_per_s[i] = DVec2::ZERO;
                particles.omega_rad_per_s[i] = 0.0;
                particles.asleep[i] = true;
                self.asleep_count += 1;
                self.calm_steps[i] = 0;
                self.mark(i);
                self.mark_partners(i, particles, inputs.incidence);
            }
        }
        self.recompute_marked(particles, inputs);
        slept
    }

    fn mark(&mut self, i: usize) {
        if !self.marked[i] {
            self.marked[i] = true;
            self.dirty.push(i as u32);
        }
    }

    fn mark_partners(&mut self, i: usize, particles: &Particles, incidence: &Incidence) {
        for &(_, j) in incidence.of(i) {
            if particles.asleep[j as usize] {
                self.mark(j as usize);
            }
        }
    }

    /// Recomputes the held load of every marked disc still asleep, in disc order.
    fn recompute_marked(&mut self, particles: &Particles, inputs: &SleepInputs<'_>) {
        self.dirty.sort_unstable();
        for &i in &self.dirty {
            let i = i as usize;
            self.marked[i] = false;
            self.held[i] = if particles.asleep[i] { held_load(i, particles, inputs) } else { HeldLoad::default() };
        }
        self.dirty.clear();
    }
}

/// Whether disc `i`'s net force is below `ratio_m_per_s2` × its mass and its contact torque
/// below that × its mass × radius (the torque of such a force at its rim).
fn balanced(particles: &Particles, i: usize, gravity_m_per_s2: DVec2, ratio_m_per_s2: f64) -> bool {
    let (m, r) = (particles.mass_kg[i], particles.radius_m[i]);
    let limit_n = ratio_m_per_s2 * m;
    let net = particles.contact_force_n[i] + m * gravity_m_per_s2;
    net.length_squared() < limit_n * limit_n && particles.contact_torque_n_m[i].abs() < limit_n * r
}

/// The load on sleeping disc `i` of its contacts with sleeping partners and walls: each law at
/// the contact's geometry with no motion (every velocity involved is zero).
fn held_load(i: usize, particles: &Particles, inputs: &SleepInputs<'_>) -> HeldLoad {
    let (contacts, ctx) = (inputs.contacts, &inputs.laws);
    let mut load = HeldLoad::default();
    let kinematics = particles.kinematics();
    // `arm_m`: where the tangential force acts on disc i (a pair's lever arm, or the radius).
    let mut add = |c: &ContactState, law: &ContactLaw, spring_m: f64, force_sign: f64, share: f64, half_contacts: u32, arm_m: f64| {
        let mut tally = ContactTally::default();
        let f = law.force_on_copy(ctx.options, c, spring_m, 0.0, &mut tally);
        load.force_n += force_sign * (c.normal * f.normal_n + c.normal.perp() * f.tangential_n);
        load.torque_n_m -= f.tangential_n * arm_m;
        load.elastic_j += share * tally.elastic_j;
        load.max_overlap_ratio = load.max_overlap_ratio.max(tally.max_overlap_ratio);
        load.half_contacts += half_contacts;
    };
    for &(k, j) in inputs.incidence.of(i) {
        let j = j as usize;
        if !particles.asleep[j] {
            continue;
        }
        let (first, second) = (i.min(j), i.max(j));
        if let Some(c) = disc_contact(Checked, &kinematics, first, second) {
            // The law gives the force on the second disc.
            let sign = if i == second { 1.0 } else { -1.0 };
            let arm_m = ctx.options.lever_arm.pair_arm_m(particles.radius_m[i], c.overlap_m);
            add(&c, &ctx.laws.bed_bed, contacts.bed.memory[k as usize].spring_m, sign, 0.5, 1, arm_m);
        }
    }
    for (wall, list) in ctx.walls.iter().zip(&contacts.walls) {
        if let Ok(slot) = list.index.binary_search(&(i as u32)) {
            if let Some(c) = wall_contact(particles, wall, i) {
                add(&c, &ctx.laws.wall, list.memory[slot].spring_m, 1.0, 1.0, 2, particles.radius_m[i]);
            }
        }
    }
    load
}

