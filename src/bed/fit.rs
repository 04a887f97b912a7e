//! Whether a bed from outside plunge (a CSV) is the bed its scene describes: as many discs as
//! `bed.count`, radii within the scene's spread, spanning the box from wall to wall and resting
//! on its floor. A bed of another scene (the small scene's 60 discs in their 10 mm box, run in
//! the paper's 50 mm box) was run and filed under the scene's bed without a word.

use crate::physics::DiscSpec;

/// Relative slack on the radius bounds: the rounding of `d (1 ± s) / 2` in a file's numbers.
const RADIUS_SLACK: f64 = 1e-9;

/// The first way a bed differs from its scene: the scene key and how.
#[derive(Debug, thiserror::Error)]
#[error("the bed is not this scene's bed: {key}: {reason} (plunge run --bed-defines-bed takes a CSV bed's disc count and sizes as they are)")]
pub struct Misfit {
    /// The scene key the bed disagrees with.
    pub key: &'static str,
    /// How, with the numbers.
    pub reason: String,
}

/// What a scene says of its bed: the count, the mean radius (m), the diameter spread and the
/// box width (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Described {
    /// `bed.count`.
    pub count: usize,
    /// Half of `bed.diameter_m` (m).
    pub radius_m: f64,
    /// `bed.diameter_spread`: radii lie in [r(1 − s), r(1 + s)].
    pub diameter_spread: f64,
    /// `box.width_m` (m).
    pub width_m: f64,
}

/// Refuses a bed whose discs are not the described bed's, naming the first difference: the
/// count, a radius outside [r(1 − s), r(1 + s)] (disc and its line in `lines`), or a bed that
/// does not reach both walls and the floor within one largest diameter. `discs` is not empty.
pub fn check(discs: &[DiscSpec], described: &Described, lines: Option<&[usize]>) -> Result<(), Misfit> {
    let d = described;
    if discs.len() != d.count {
        return Err(Misfit { key: "bed.count", reason: format!("the bed has {} discs, the scene {}", discs.len(), d.count) });
    }
    let (low, high) = (d.radius_m * (1.0 - d.diameter_spread) * (1.0 - RADIUS_SLACK), d.radius_m * (1.0 + d.diameter_spread) * (1.0 + RADIUS_SLACK));
    if let Some((i, disc)) = discs.iter().enumerate().find(|(_, disc)| !(low..=high).contains(&disc.radius_m)) {
        let at = lines.and_then(|l| l.get(i)).map_or(format!("disc {i}"), |line| format!("line {line}"));
        let key = if d.diameter_spread == 0.0 { "bed.diameter_m" } else { "bed.diameter_spread" };
        return Err(Misfit {
            key,
            reason: format!(
                "{at} has radius {} m, outside the scene's [{}, {}] m (bed.diameter_m = {} m, bed.diameter_spread = {})",
                disc.radius_m,
                d.radius_m * (1.0 - d.diameter_spread),
                d.radius_m * (1.0 + d.diameter_spread),
                2.0 * d.radius_m,
                d.diameter_spread
            ),
        });
    }
    let largest_diameter = 2.0 * discs.iter().map(|disc| disc.radius_m).fold(0.0, f64::max);
    let left = discs.iter().map(|disc| disc.position_m.x - disc.radius_m).fold(f64::INFINITY, f64::min);
    let right = discs.iter().map(|disc| disc.position_m.x + disc.radius_m).fold(f64::NEG_INFINITY, f64::max);
    let bottom = discs.iter().map(|disc| disc.position_m.y - disc.radius_m).fold(f64::INFINITY, f64::min);
    let gaps = [("left wall", left), ("right wall", d.width_m - right)];
    if let Some((wall, gap)) = gaps.into_iter().find(|(_, gap)| *gap > largest_diameter) {
        return Err(Misfit {
            key: "box.width_m",
            reason: format!(
                "the bed spans x = {left} to {right} m, {gap} m from the {wall} of the scene's {} m box (more than a grain diameter, {largest_diameter} m): a bed of another box",
                d.width_m
            ),
        });
    }
    if bottom > largest_diameter {
        return Err(Misfit {
            key: "box",
            reason: format!("the lowest disc's bottom is at y = {bottom} m, more than a grain diameter ({largest_diameter} m) above the floor at y = 0: not a bed resting on it"),
        });
    }
    Ok(())
}

/// The bed `discs` describe themselves, for a scene that takes them as they are: their count,
/// and the mean radius and spread whose range [r(1 − s), r(1 + s)] is exactly their smallest
/// to largest radius. `discs` is not empty.
pub fn described_by(discs: &[DiscSpec]) -> (usize, f64, f64) {
    let smallest = discs.iter().map(|disc| disc.radius_m).fold(f64::INFINITY, f64::min);
    let largest = discs.iter().map(|disc| disc.radius_m).fold(0.0, f64::max);
    (discs.len(), 0.5 * (smallest + largest), (largest - smallest) / (largest + smallest))
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;

    fn disc(x: f64, y: f64, r: f64) -> DiscSpec {
        DiscSpec { position_m: DVec2::new(x, y), velocity_m_per_s: DVec2::ZERO, angle_rad: 0.0, omega_rad_per_s: 0.0, radius_m: r, mass_kg: 1.0 }
    }

    /// A row of `n` touching discs of radius `r` on the floor from the left wall.
    fn row(n: usize, r: f64) -> Vec<DiscSpec> {
        (0..n).map(|i| disc(r + 2.0 * r * i as f64, r, r)).collect()
    }

    #[test]
    fn the_first_difference_is_named() {
        let described = Described { count: 10, radius_m: 0.5e-3, diameter_spread: 0.0, width_m: 0.01 };
        assert!(check(&row(10, 0.5e-3), &described, None).is_ok());
        let count = check(&row(9, 0.5e-3), &described, None).expect_err("count");
        assert_eq!((count.key, count.reason.as_str()), ("bed.count", "the bed has 9 discs, the scene 10"));
        let mut other_size = row(10, 0.5e-3);
        other_size[3].radius_m = 0.6e-3;
        let size = check(&other_size, &described, Some(&(2..12).collect::<Vec<_>>())).expect_err("radius");
        assert_eq!(size.key, "bed.diameter_m");
        assert!(size.reason.starts_with("line 5 has radius 0.0006 m"), "{}", size.reason);
        // The same ten discs in a box five times wider stop far from its right wall.
        let wide = check(&row(10, 0.5e-3), &Described { width_m: 0.05, ..described }, None).expect_err("box");
        assert_eq!(wide.key, "box.width_m");
        assert!(wide.reason.contains("right wall"), "{}", wide.reason);
        let lifted: Vec<DiscSpec> = row(10, 0.5e-3).into_iter().map(|d| disc(d.position_m.x, 0.005, d.radius_m)).collect();
        assert_eq!(check(&lifted, &described, None).expect_err("floor").key, "box");
    }

    #[test]
    fn a_bed_that_describes_itself_fits_its_description() {
        let mut discs = row(10, 0.5e-3);
        discs[2].radius_m = 0.41e-3;
        discs[7].radius_m = 0.59e-3;
        let (count, radius_m, diameter_spread) = described_by(&discs);
        assert_eq!(count, 10);
        assert!((radius_m - 0.5e-3).abs() < 1e-15 && (diameter_spread - 0.18).abs() < 1e-12);
        assert!(check(&discs, &Described { count, radius_m, diameter_spread, width_m: 0.01 }, None).is_ok());
    }
}
