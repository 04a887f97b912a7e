//! The first descent and the stop rules of an impact (DESIGN.md §4), shared by the simulator
//! (which stops its run with them, step by step) and the offline analysis (which replays them
//! on the recorded samples).
//!
//! The first descent ends when, after first contact, the projectile's vertical velocity has
//! risen to ≥ −fraction × impact speed and stayed there for the arrest window. A rule on |v|
//! fails (sideways motion persists at the turning point); a rule without a window fires on
//! the brief stalls of slow, small projectiles, which then sink on.
//!
//! Two rules stop a run ([`StopRule`]): `first_descent` (the default) stops it where the first
//! descent ends, which is a turning point — the projectile may still rebound out of the bed or
//! creep deeper (docs/stiff-limit.md); `rest` lets it go on and stops it only when it is at rest
//! (|v| ≤ the rest speed for the rest window), has left the bed rising (a rebound), has reached
//! the floor or the time cap, so that its maximum depth is the maximum of the whole motion.

use serde::{Deserialize, Serialize};

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The first descent ended: the projectile stopped going down.
    Arrested,
    /// The time cap came first; the projectile was still sinking.
    NotArrested,
    /// The projectile reached the bottom wall.
    BottomedOut,
    /// The user interrupted the run (Ctrl-C).
    Interrupted,
    /// Rule `rest`: the projectile came to rest inside the bed.
    AtRest,
    /// Rule `rest`: after its first contact the projectile rose out of the bed (a rebound):
    /// moving up at ≥ the arrest fraction of the impact speed, touching no bed disc, with the
    /// speed to clear the surface by a grain diameter in free flight.
    Rebounded,
}

impl StopReason {
    /// Every reason.
    pub const ALL: [StopReason; 6] =
        [Self::Arrested, Self::NotArrested, Self::BottomedOut, Self::Interrupted, Self::AtRest, Self::Rebounded];

    /// Its name in metadata, tables and CSV: `arrested`, `not_arrested`, `bottomed_out`,
    /// `interrupted`, `at_rest`, `rebounded`.
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::Arrested => "arrested",
            StopReason::NotArrested => "not_arrested",
            StopReason::BottomedOut => "bottomed_out",
            StopReason::Interrupted => "interrupted",
            StopReason::AtRest => "at_rest",
            StopReason::Rebounded => "rebounded",
        }
    }

    /// Whether the run's maximum depth is its penetration depth: the first descent ended
    /// (`arrested`), the projectile came to rest or left the bed. Not for a run the cap or the
    /// floor stopped (its maximum is a lower bound) or a signal.
    pub fn depth_is_measured(&self) -> bool {
        matches!(self, StopReason::Arrested | StopReason::AtRest | StopReason::Rebounded)
    }

    /// Short human label.
    pub fn label(&self) -> &'static str {
        match self {
            StopReason::Arrested => "arrested (first descent over)",
            StopReason::NotArrested => "not arrested (time cap)",
            StopReason::BottomedOut => "bottomed out",
            StopReason::Interrupted => "interrupted",
            StopReason::AtRest => "at rest in the bed",
            StopReason::Rebounded => "rebounded (rising free of the bed)",
        }
    }

    /// The reason whose [`name`](Self::name) is `text`.
    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.name() == text)
    }
}

/// Which rule stops an impact run (scene key `stop.rule`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// Stop where the first descent ends (`arrested`).
    #[default]
    FirstDescent,
    /// Stop at rest (`at_rest`) or when the projectile leaves the bed (`rebounded`).
    Rest,
}

impl StopRule {
    /// Its name in scene files and metadata: `first_descent`, `rest`.
    pub fn name(&self) -> &'static str {
        match self {
            StopRule::FirstDescent => "first_descent",
            StopRule::Rest => "rest",
        }
    }

    /// The rule whose [`name`](Self::name) is `text`.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::FirstDescent, Self::Rest].into_iter().find(|r| r.name() == text)
    }
}

/// Parameters of the rules (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DescentParams {
    /// Launch speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// The descent ends when v_y ≥ −fraction × impact speed …
    pub arrest_velocity_fraction: f64,
    /// … for this long (s).
    pub arrest_window_s: f64,
    /// Stop after this long (s): not arrested.
    pub time_cap_s: f64,
    /// Which rule stops the run.
    pub rule: StopRule,
    /// Rule `rest`: at rest when the projectile's speed |v| stays ≤ this … (m/s)
    pub rest_speed_m_per_s: f64,
    /// … for this long (s).
    pub rest_window_s: f64,
    /// Gravitational acceleration, its magnitude (m/s²): a free flight's rise.
    pub gravity_m_per_s2: f64,
    /// Bed grain diameter (m): how far above the surface a rebound must be able to rise.
    pub grain_diameter_m: f64,
}

/// One observation of the projectile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectileProbe {
    /// Time since launch (s).
    pub time_s: f64,
    /// Depth of its lowest point below the surface (m).
    pub depth_m: f64,
    /// Horizontal velocity (m/s).
    pub vx_m_per_s: f64,
    /// Vertical velocity (m/s).
    pub vy_m_per_s: f64,
    /// Height of its lowest point above the floor (m).
    pub lowest_point_m: f64,
    /// Whether it touches any bed disc.
    pub touching: bool,
}

/// Tracks the first descent and decides when a run stops.
#[derive(Clone, Debug, PartialEq)]
pub struct FirstDescent {
    params: DescentParams,
    /// Time of the first projectile–bed contact (s).
    pub first_contact_s: Option<f64>,
    arrest_since_s: Option<f64>,
    rest_since_s: Option<f64>,
    over: bool,
    /// Deepest point of the run (m) and when it was reached (s): of the first descent under
    /// rule `first_descent`, of the whole motion under rule `rest`.
    pub max_depth: (f64, f64),
    /// Deepest point of the first descent (m) and when it was reached (s).
    pub first_descent_max_depth: (f64, f64),
    /// The projectile's vertical velocity when it was found rebounding (m/s, upward positive).
    pub exit_speed_m_per_s: Option<f64>,
}

/// Where a [`FirstDescent`] stands: what it has seen, enough to restore it (a resumed run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DescentState {
    /// Time of the first projectile–bed contact (s).
    pub first_contact_s: Option<f64>,
    /// Since when the projectile has moved slower than the arrest threshold (s).
    pub arrest_since_s: Option<f64>,
    /// Whether the first descent has ended.
    pub over: bool,
    /// Deepest point of the run so far ([`FirstDescent::max_depth`]; m, −∞ before any observation).
    pub max_depth_m: f64,
    /// When it was reached (s).
    pub time_of_max_depth_s: f64,
    /// Rule `rest`: since when the projectile has moved at most the rest speed (s).
    pub rest_since_s: Option<f64>,
    /// Deepest point of the first descent so far (m; −∞ before any observation).
    pub first_descent_max_depth_m: f64,
    /// When it was reached (s).
    pub time_of_first_descent_max_depth_s: f64,
}

impl FirstDescent {
    /// A rule with `params`.
    pub fn new(params: DescentParams) -> Self {
        Self::restored(
            params,
            DescentState {
                first_contact_s: None,
                arrest_since_s: None,
                over: false,
                max_depth_m: f64::NEG_INFINITY,
                time_of_max_depth_s: 0.0,
                rest_since_s: None,
                first_descent_max_depth_m: f64::NEG_INFINITY,
                time_of_first_descent_max_depth_s: 0.0,
            },
        )
    }

    /// A rule with `params` that has seen what `state` says.
    pub fn restored(params: DescentParams, state: DescentState) -> Self {
        Self {
            params,
            first_contact_s: state.first_contact_s,
            arrest_since_s: state.arrest_since_s,
            rest_since_s: state.rest_since_s,
            over: state.over,
            max_depth: (state.max_depth_m, state.time_of_max_depth_s),
            first_descent_max_depth: (state.first_descent_max_depth_m, state.time_of_first_descent_max_depth_s),
            exit_speed_m_per_s: None,
        }
    }

    /// What the rule has seen so far.
    pub fn state(&self) -> DescentState {
        DescentState {
            first_contact_s: self.first_contact_s,
            arrest_since_s: self.arrest_since_s,
            over: self.over,
            max_depth_m: self.max_depth.0,
            time_of_max_depth_s: self.max_depth.1,
            rest_since_s: self.rest_since_s,
            first_descent_max_depth_m: self.first_descent_max_depth.0,
            time_of_first_descent_max_depth_s: self.first_descent_max_depth.1,
        }
    }

    /// Whether the first descent has ended.
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// Feeds one observation; returns a reason when the run must stop.
    pub fn observe(&mut self, p: ProjectileProbe) -> Option<StopReason> {
        let rest_rule = self.params.rule == StopRule::Rest;
        // The arrest threshold, and the least upward speed of a rebound (m/s).
        let threshold = self.params.arrest_velocity_fraction * self.params.impact_speed_m_per_s;
        if self.first_contact_s.is_none() && p.touching {
            self.first_contact_s = Some(p.time_s);
        }
        if !self.over && p.depth_m > self.first_descent_max_depth.0 {
            self.first_descent_max_depth = (p.depth_m, p.time_s);
        }
        if (rest_rule || !self.over) && p.depth_m > self.max_depth.0 {
            self.max_depth = (p.depth_m, p.time_s);
        }
        if p.lowest_point_m <= 0.0 {
            return Some(StopReason::BottomedOut);
        }
        if self.first_contact_s.is_some() && !self.over {
            if p.vy_m_per_s >= -threshold {
                let since = *self.arrest_since_s.get_or_insert(p.time_s);
                if p.time_s - since >= self.params.arrest_window_s {
                    self.over = true;
                    if !rest_rule {
                        return Some(StopReason::Arrested);
                    }
                }
            } else {
                self.arrest_since_s = None;
            }
        }
        if rest_rule && self.first_contact_s.is_some() {
            // Up at ≥ fraction × impact speed, free of the bed, with the speed to clear its
            // surface by a grain diameter (a free flight rises v²/2g).
            let vy = p.vy_m_per_s;
            let rising = vy >= threshold;
            let clears = vy * vy >= 2.0 * self.params.gravity_m_per_s2 * (p.depth_m + self.params.grain_diameter_m);
            if rising && !p.touching && clears {
                self.exit_speed_m_per_s = Some(p.vy_m_per_s);
                return Some(StopReason::Rebounded);
            }
            if p.vx_m_per_s.hypot(p.vy_m_per_s) <= self.params.rest_speed_m_per_s {
                let since = *self.rest_since_s.get_or_insert(p.time_s);
                if p.time_s - since >= self.params.rest_window_s {
                    return Some(StopReason::AtRest);
                }
            } else {
                self.rest_since_s = None;
            }
        }
        (p.time_s >= self.params.time_cap_s).then_some(StopReason::NotArrested)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(rule: StopRule) -> DescentParams {
        DescentParams {
            impact_speed_m_per_s: 10.0,
            arrest_velocity_fraction: 0.01,
            arrest_window_s: 2e-4,
            time_cap_s: 1.0,
            rule,
            rest_speed_m_per_s: 1e-3,
            rest_window_s: 1e-3,
            gravity_m_per_s2: 9.81,
            grain_diameter_m: 1e-3,
        }
    }

    /// Observes `trajectory` (time (s), depth (m), v_y (m/s); touching below the surface)
    /// every 10 µs until a reason; the reason and the rule.
    fn run(rule: StopRule, trajectory: impl Fn(f64) -> (f64, f64)) -> (Option<StopReason>, FirstDescent) {
        let mut d = FirstDescent::new(params(rule));
        for k in 0..100_000 {
            let t = k as f64 * 1e-5;
            let (depth_m, vy_m_per_s) = trajectory(t);
            let probe = ProjectileProbe { time_s: t, depth_m, vx_m_per_s: 0.0, vy_m_per_s, lowest_point_m: 0.04 - depth_m, touching: depth_m > 0.0 };
            if let Some(reason) = d.observe(probe) {
                return (Some(reason), d);
            }
        }
        (None, d)
    }

    /// Down at 10 m/s to 5 mm at 1 ms, a stall of 0.5 ms, then a creep of 0.5 m/s for 4 ms, then rest.
    fn creep(t: f64) -> (f64, f64) {
        match t {
            t if t < 1e-3 => (-1e-4 + 10.0 * t, -10.0),
            t if t < 1.5e-3 => (0.0099, 0.0),
            t if t < 5.5e-3 => (0.0099 + 0.5 * (t - 1.5e-3), -0.5),
            _ => (0.0119, 0.0),
        }
    }

    #[test]
    fn the_first_descent_rule_stops_at_the_stall_the_rest_rule_at_the_rest_after_the_creep() {
        let (reason, d) = run(StopRule::FirstDescent, creep);
        assert_eq!(reason, Some(StopReason::Arrested));
        assert!((d.max_depth.0 - 0.0099).abs() < 1e-12, "{:?}", d.max_depth);
        let (reason, d) = run(StopRule::Rest, creep);
        assert_eq!(reason, Some(StopReason::AtRest));
        assert!((d.max_depth.0 - 0.0119).abs() < 1e-9, "{:?}", d.max_depth);
        assert!((d.first_descent_max_depth.0 - 0.0099).abs() < 1e-12, "{:?}", d.first_descent_max_depth);
        // At rest once the window has passed since the creep ended.
        assert!(d.state().rest_since_s.is_some_and(|t| (t - 5.5e-3).abs() < 2e-5));
    }

    #[test]
    fn a_rebound_out_of_the_bed_is_rebounded_with_its_speed() {
        // Down to 3 mm, then up at 2 m/s (touching below the surface).
        let bounce = |t: f64| if t < 3e-4 { (10.0 * t, -10.0) } else { (3e-3 - 2.0 * (t - 3e-4), 2.0) };
        let (reason, d) = run(StopRule::Rest, bounce);
        assert_eq!(reason, Some(StopReason::Rebounded));
        assert_eq!(d.exit_speed_m_per_s, Some(2.0));
        assert!((d.max_depth.0 - 3e-3).abs() < 1e-9);
        // The first-descent rule calls the turning point an arrest.
        assert_eq!(run(StopRule::FirstDescent, bounce).0, Some(StopReason::Arrested));
    }

    #[test]
    fn rising_free_of_the_bed_inside_its_crater_is_a_rebound_only_with_the_speed_to_clear_the_surface() {
        // Down to 8 mm at 1 ms, then free of the bed (a crater's air) moving up at vy: a free
        // flight rises vy²/2g, 12.7 mm at 0.5 m/s.
        let flight = |vy: f64| {
            let mut d = FirstDescent::new(params(StopRule::Rest));
            (0..1000).find_map(|k| {
                let t = k as f64 * 1e-5;
                let (depth_m, vy_m_per_s, touching) = if t < 1e-3 { (8.0 * t, -8.0, t > 1e-4) } else { (8e-3 - vy * (t - 1e-3), vy, false) };
                d.observe(ProjectileProbe { time_s: t, depth_m, vx_m_per_s: 0.0, vy_m_per_s, lowest_point_m: 0.03, touching }).map(|r| (r, t))
            })
        };
        let (reason, t) = flight(0.5).expect("a verdict");
        assert_eq!(reason, StopReason::Rebounded);
        assert!((t - 1e-3).abs() < 2e-5, "{t}");
        // A slow rise inside the bed (0.1 m/s up: ≥ 1 % of the impact speed, but a free flight
        // of 0.5 mm from 8 mm deep) is no rebound.
        assert_eq!(flight(0.1), None);
        // Nor a hop on the surface: 0.1 m/s up from 0.4 mm above it rises 0.51 mm, to less than
        // a grain diameter above the surface.
        let mut d = FirstDescent::new(params(StopRule::Rest));
        let touch = ProjectileProbe { time_s: 0.0, depth_m: 0.0, vx_m_per_s: 0.0, vy_m_per_s: -0.2, lowest_point_m: 0.03, touching: true };
        assert_eq!(d.observe(touch), None);
        let hop = ProjectileProbe { time_s: 1e-4, depth_m: -4e-4, vy_m_per_s: 0.1, touching: false, ..touch };
        assert_eq!(d.observe(hop), None);
        assert_eq!(d.observe(ProjectileProbe { time_s: 2e-4, vy_m_per_s: 0.2, ..hop }), Some(StopReason::Rebounded));
    }

    #[test]
    fn a_turning_point_inside_the_bed_is_not_a_rest() {
        // Down, up slowly inside the bed under gravity's deceleration, down again: |v| passes
        // through 0 in ≈ 0.2 ms, shorter than the rest window.
        let g = 9.81;
        let swing = |t: f64| {
            let (t0, v0) = (1e-3, 1.0);
            if t < t0 { (10.0 * t, -10.0) } else {
                let s = t - t0;
                (1e-2 - v0 * s + 0.5 * g * s * s, v0 - g * s)
            }
        };
        let (reason, _) = run(StopRule::Rest, swing);
        assert_ne!(reason, Some(StopReason::AtRest));
    }

    #[test]
    fn still_sinking_at_the_cap_is_not_arrested() {
        let mut p = params(StopRule::Rest);
        p.time_cap_s = 2e-3;
        let mut d = FirstDescent::new(p);
        let reason = (0..1000).find_map(|k| {
            let t = k as f64 * 1e-5;
            d.observe(ProjectileProbe { time_s: t, depth_m: 0.01 * t, vx_m_per_s: 0.0, vy_m_per_s: -0.01, lowest_point_m: 0.03, touching: true })
        });
        assert_eq!(reason, Some(StopReason::NotArrested));
        for r in StopReason::ALL {
            assert_eq!(StopReason::parse(r.name()), Some(r));
        }
    }
}
