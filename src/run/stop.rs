//! Stop rules of an impact run and the first-descent bookkeeping.
//!
//! The first descent ends when, after first contact, the projectile's vertical velocity has
//! risen to ≥ −fraction × impact speed and stayed there for the arrest window. A rule on |v|
//! would fail (sideways motion persists at the turning point); a rule without a window fires
//! on the brief stalls of slow, small projectiles, which then sink on.

use serde::Serialize;

use crate::scene::StopSpec;

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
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

/// Tracks the first descent and decides when to stop.
#[derive(Clone, Debug)]
pub struct StopRule {
    spec: StopSpec,
    impact_speed_m_per_s: f64,
    /// Time of the first projectile–bed contact (s).
    pub first_contact_s: Option<f64>,
    arrest_since_s: Option<f64>,
    descent_over: bool,
    /// Deepest point of the first descent (m) and when it was reached (s).
    pub max_depth: (f64, f64),
}

/// What the rule needs from one step.
#[derive(Clone, Copy, Debug)]
pub struct ProjectileProbe {
    /// Time since launch (s).
    pub time_s: f64,
    /// Depth of the projectile's lowest point below the surface (m).
    pub depth_m: f64,
    /// Vertical velocity (m/s).
    pub vy_m_per_s: f64,
    /// Height of the projectile's lowest point above the floor (m).
    pub lowest_point_m: f64,
    /// Whether it touches any bed disc.
    pub touching: bool,
}

impl StopRule {
    /// A rule for a run at `impact_speed_m_per_s`.
    pub fn new(spec: StopSpec, impact_speed_m_per_s: f64) -> Self {
        Self {
            spec,
            impact_speed_m_per_s,
            first_contact_s: None,
            arrest_since_s: None,
            descent_over: false,
            max_depth: (f64::NEG_INFINITY, 0.0),
        }
    }

    /// Feeds one step; returns a reason when the run must stop.
    pub fn observe(&mut self, p: ProjectileProbe) -> Option<StopReason> {
        if self.first_contact_s.is_none() && p.touching {
            self.first_contact_s = Some(p.time_s);
        }
        if !self.descent_over && p.depth_m > self.max_depth.0 {
            self.max_depth = (p.depth_m, p.time_s);
        }
        if p.lowest_point_m <= 0.0 {
            return Some(StopReason::BottomedOut);
        }
        if self.first_contact_s.is_some() && !self.descent_over {
            if p.vy_m_per_s >= -self.spec.arrest_velocity_fraction * self.impact_speed_m_per_s {
                let since = *self.arrest_since_s.get_or_insert(p.time_s);
                if p.time_s - since >= self.spec.arrest_window_s {
                    self.descent_over = true;
                    return Some(StopReason::Arrested);
                }
            } else {
                self.arrest_since_s = None;
            }
        }
        (p.time_s >= self.spec.time_cap_s).then_some(StopReason::NotArrested)
    }
}
