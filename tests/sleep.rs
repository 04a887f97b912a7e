//! Sleeping discs: a sleeping bed holds exactly the forces its contacts would exert, sleeping
//! discs are at rest and balanced at every step of an impact, and the ledger still closes.

use glam::DVec2;
use plunge::bed::settle::stepper_config;
use plunge::physics::{Particles, SleepConfig, StepSink, StepView, Stepper, StepperConfig};
use plunge::scene::Scene;

mod common;

use common::{scene_toml, set};

/// The small fixture scene with sleeping on, and `edit` applied.
fn sleepy_scene(edit: impl FnOnce(&mut toml::Table)) -> Scene {
    let text = scene_toml(|t| {
        set(t, "sleep", "enabled", true);
        edit(t);
    });
    Scene::from_toml(&text, "small + sleep").expect("scene")
}

#[test]
fn a_sleeping_bed_holds_the_forces_of_its_contacts() {
    let scene = sleepy_scene(|_| {});
    let settled = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("settle");
    let config = StepperConfig { sleep: scene.sleep_config(), ..stepper_config(&scene, scene.time.dt_s) };
    let mut stepper = Stepper::new(config.clone());
    let mut world = settled.world;
    stepper.resume(&mut world);
    let bed = world.particles.bed_len();
    for _ in 0..20_000 {
        stepper.step(&mut world, &mut ()).expect("step");
    }
    // A poured bed has rattlers, which may roll on (see tests/physics.rs): most discs sleep.
    assert!(world.sleep.asleep_count() >= bed * 9 / 10, "only {} of {bed} discs asleep", world.sleep.asleep_count());
    // The same state fully evaluated without sleeping: every contact through its law.
    let mut awake = world.clone();
    awake.particles.asleep.fill(false);
    let mut plain = Stepper::new(StepperConfig { sleep: None, ..config });
    plain.prime(&mut awake);
    let p = &world.particles;
    // Discs touching an awake disc saw its half-step velocity in their dashpots: left out.
    let touching = |i: usize, j: usize| (p.position_m[i] - p.position_m[j]).length() < p.radius_m[i] + p.radius_m[j];
    let held: Vec<usize> = (0..bed).filter(|&i| p.asleep[i] && (0..p.len()).all(|j| j == i || p.asleep[j] || !touching(i, j))).collect();
    assert!(held.len() >= bed * 8 / 10, "only {} discs held by sleeping partners alone", held.len());
    let weight = |i: usize| p.mass_kg[i] * scene.gravity_m_per_s2.length();
    for &i in &held {
        let (held, evaluated) = (p.contact_force_n[i], awake.particles.contact_force_n[i]);
        assert!((held - evaluated).length() <= 1e-9 * weight(i), "disc {i}: held {held} N, evaluated {evaluated} N");
        let torque_scale = weight(i) * p.radius_m[i];
        let (t_held, t_evaluated) = (p.contact_torque_n_m[i], awake.particles.contact_torque_n_m[i]);
        assert!((t_held - t_evaluated).abs() <= 1e-9 * torque_scale, "disc {i}: torque {t_held} vs {t_evaluated} N·m");
        assert!(p.velocity_m_per_s[i] == DVec2::ZERO && p.omega_rad_per_s[i] == 0.0, "disc {i} asleep but moving");
    }
    let (held, evaluated) = (world.tally, awake.tally);
    assert_eq!(held.contact_count, evaluated.contact_count, "touching pairs");
    assert!((held.elastic_j - evaluated.elastic_j).abs() <= 1e-9 * evaluated.elastic_j, "elastic energy {} vs {} J", held.elastic_j, evaluated.elastic_j);
}

/// Checks at every step that a sleeping disc is at rest and balanced, and counts transitions.
struct SleepInvariants {
    config: SleepConfig,
    gravity_m_per_s2: DVec2,
    most_asleep: usize,
    wakings: usize,
    previous: Vec<bool>,
}

impl StepSink for SleepInvariants {
    type Error = std::convert::Infallible;

    fn end_step(&mut self, view: &StepView<'_>) -> Result<(), Self::Error> {
        let p: &Particles = view.particles;
        let mut asleep = 0;
        for i in 0..p.len() {
            if !p.asleep[i] {
                if self.previous.get(i) == Some(&true) {
                    self.wakings += 1;
                }
                continue;
            }
            asleep += 1;
            assert!(Some(i) != p.projectile(), "the projectile fell asleep at step {}", view.step);
            assert!(p.velocity_m_per_s[i] == DVec2::ZERO && p.omega_rad_per_s[i] == 0.0, "disc {i} asleep but moving at step {}", view.step);
            let net = p.contact_force_n[i] + p.mass_kg[i] * self.gravity_m_per_s2;
            let limit = self.config.force_ratio * p.mass_kg[i] * self.gravity_m_per_s2.length();
            assert!(net.length() <= limit, "disc {i} asleep under a net force of {} N (> {limit} N) at step {}", net.length(), view.step);
            let torque = p.contact_torque_n_m[i].abs();
            assert!(torque <= limit * p.radius_m[i], "disc {i} asleep under a torque of {torque} N·m at step {}", view.step);
        }
        self.most_asleep = self.most_asleep.max(asleep);
        self.previous = p.asleep.clone();
        Ok(())
    }
}

impl plunge::run::ImpactSink for SleepInvariants {}

#[test]
fn an_impact_wakes_the_discs_it_pushes_and_the_ledger_closes() {
    // The bed falls asleep while the projectile flies 2 mm at 5 m/s (0.4 ms), then is hit.
    let scene = sleepy_scene(|t| {
        set(t, "sleep", "calm_time_s", 2e-5);
        set(t, "projectile", "impact_speed_m_per_s", 5.0);
        set(t, "projectile", "start_gap_m", 2e-3);
    });
    let bed = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("settle").state();
    let config = scene.sleep_config().expect("sleeping on");
    let mut sink = SleepInvariants { config, gravity_m_per_s2: scene.gravity_m_per_s2, most_asleep: 0, wakings: 0, previous: Vec::new() };
    let interrupt = std::sync::atomic::AtomicBool::new(false);
    let sleeping = plunge::run::Impact::launch(&scene, &bed).run(&mut sink, &interrupt).expect("run");
    assert!(sink.most_asleep > bed.discs.len() / 2, "at most {} of {} discs asleep", sink.most_asleep, bed.discs.len());
    assert!(sink.wakings > 0, "no disc woke");
    assert!(sleeping.mean_asleep_fraction > 0.0);
    // The ledger books the kinetic energy taken at sleep, so it closes as well as without.
    let awake_scene = Scene { sleep: plunge::scene::SleepSpec { enabled: false, ..scene.sleep }, ..scene.clone() };
    let awake = plunge::run::Impact::launch(&awake_scene, &bed).run(&mut (), &interrupt).expect("run");
    assert_eq!(awake.mean_asleep_fraction, 0.0);
    assert!(
        sleeping.energy_balance_error <= 1.1 * awake.energy_balance_error + 1e-6,
        "balance error {} with sleeping, {} without",
        sleeping.energy_balance_error,
        awake.energy_balance_error
    );
}
