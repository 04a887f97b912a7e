//! Bounds check of a bed from outside plunge (a bed CSV): every disc's centre inside the box,
//! and no disc so fast that one step of the run would move it more than its radius (it would
//! pass through its neighbours unseen). Far-off or absurdly fast discs are a broken file.

use crate::physics::DiscSpec;

/// A disc of a bed file out of bounds.
#[derive(Debug, thiserror::Error)]
#[error("{} (disc {disc}): {reason}", match line { Some(l) => format!("line {l}"), None => "bed".to_string() })]
pub struct OutOfBounds {
    /// The disc's index.
    pub disc: usize,
    /// Its 1-based line in the file, when the discs come from a file.
    pub line: Option<usize>,
    /// What is wrong.
    pub reason: String,
}

/// Refuses the first disc whose centre is outside the box `[0, width_m] × [0, height_m]` or that
/// would move more than its radius in a step of `dt_s`; `lines` gives each disc's line in its file.
pub fn check(discs: &[DiscSpec], width_m: f64, height_m: f64, dt_s: f64, lines: Option<&[usize]>) -> Result<(), OutOfBounds> {
    for (disc, d) in discs.iter().enumerate() {
        let refuse = |reason: String| OutOfBounds { disc, line: lines.and_then(|l| l.get(disc).copied()), reason };
        let p = d.position_m;
        if !((0.0..=width_m).contains(&p.x) && (0.0..=height_m).contains(&p.y)) {
            return Err(refuse(format!(
                "centre ({}, {}) m is outside the box [0, {width_m}] × [0, {height_m}] m (box.width_m, box.height_m)",
                p.x, p.y
            )));
        }
        let r = d.radius_m;
        let speed = d.velocity_m_per_s.length();
        let rim_speed = d.omega_rad_per_s.abs() * r;
        if let Some((what, v)) = [("speed", speed), ("rim speed ω·r", rim_speed)].into_iter().find(|(_, v)| v * dt_s > r) {
            return Err(refuse(format!(
                "{what} {v:e} m/s would move it {:e} m in one step of {dt_s:e} s, more than its radius {r} m: not a bed",
                v * dt_s
            )));
        }
    }
    Ok(())
}
