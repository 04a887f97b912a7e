//! The first descent and the stop rules of an impact (DESIGN.md §4), shared by the simulator
//! (which stops its run with them, step by step) and the offline analysis (which replays them
//! on the recorded samples).
//!
//! The first descent ends when, after first contact, the projectile's vertical velocity has
//! risen to ≥ −fraction × impact speed and stayed there for the arrest window. A rule on |v|
//! fails (sideways motion persists at the turning point); a rule without a window fires on
//! the brief stalls of slow, small projectiles, which then sink on.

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
}

impl StopReason {
    /// Its name in metadata, tables and CSV: `arrested`, `not_arrested`, `bottomed_out`,
    /// `interrupted`.
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::Arrested => "arrested",
            StopReason::NotArrested => "not_arrested",
            StopReason::BottomedOut => "bottomed_out",
            StopReason::Interrupted => "interrupted",
        }
    }

    /// Short human label.
    pub fn label(&self) -> &'static str {
        match self {
            StopReason::Arrested => "arrested",
            StopReason::NotArrested => "not arrested (time cap)",
            StopReason::BottomedOut => "bottomed out",
            StopReason::Interrupted => "interrupted",
        }
    }

    /// The reason whose [`name`](Self::name) is `text`.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::Arrested, Self::NotArrested, Self::BottomedOut, Self::Interrupted].into_iter().find(|r| r.name() == text)
    }
}

/// Parameters of the rule (SI).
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
}

/// One observation of the projectile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectileProbe {
    /// Time since launch (s).
    pub time_s: f64,
    /// Depth of its lowest point below the surface (m).
    pub depth_m: f64,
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
    over: bool,
    /// Deepest point of the first descent (m) and when it was reached (s).
    pub max_depth: (f64, f64),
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
    /// Deepest point of the first descent so far (m; −∞ before any observation).
    pub max_depth_m: f64,
    /// When it was reached (s).
    pub time_of_max_depth_s: f64,
}

impl FirstDescent {
    /// A rule with `params`.
    pub fn new(params: DescentParams) -> Self {
        Self::restored(
            params,
            DescentState { first_contact_s: None, arrest_since_s: None, over: false, max_depth_m: f64::NEG_INFINITY, time_of_max_depth_s: 0.0 },
        )
    }

    /// A rule with `params` that has seen what `state` says.
    pub fn restored(params: DescentParams, state: DescentState) -> Self {
        Self {
            params,
            first_contact_s: state.first_contact_s,
            arrest_since_s: state.arrest_since_s,
            over: state.over,
            max_depth: (state.max_depth_m, state.time_of_max_depth_s),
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
        }
    }

    /// Whether the first descent has ended.
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// Feeds one observation; returns a reason when the run must stop.
    pub fn observe(&mut self, p: ProjectileProbe) -> Option<StopReason> {
        if self.first_contact_s.is_none() && p.touching {
            self.first_contact_s = Some(p.time_s);
        }
        if !self.over && p.depth_m > self.max_depth.0 {
            self.max_depth = (p.depth_m, p.time_s);
        }
        if p.lowest_point_m <= 0.0 {
            return Some(StopReason::BottomedOut);
        }
        if self.first_contact_s.is_some() && !self.over {
            if p.vy_m_per_s >= -self.params.arrest_velocity_fraction * self.params.impact_speed_m_per_s {
                let since = *self.arrest_since_s.get_or_insert(p.time_s);
                if p.time_s - since >= self.params.arrest_window_s {
                    self.over = true;
                    return Some(StopReason::Arrested);
                }
            } else {
                self.arrest_since_s = None;
            }
        }
        (p.time_s >= self.params.time_cap_s).then_some(StopReason::NotArrested)
    }
}
