//! Where depths are measured from: the definitions of the bed's surface an analysis can use.
//!
//! The simulator measures the surface once, at launch, and every `/projectile/state` sample
//! carries its depth below it; an analysis under another definition moves every depth of a
//! run by the difference of the two surfaces, so its statistics change and its samples do not.

use serde::Serialize;

/// Half-width of the strip around the impact point whose highest disc top is the surface of
/// [`SurfaceDefinition::HighestTop`] (m).
pub const HIGHEST_TOP_HALF_WIDTH_M: f64 = 0.005;

/// The surface that depths are measured from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceDefinition {
    /// The recording's (`run.surface_height_m`, the simulator's): the mean top (y + r) of the
    /// highest discs of the columns, one grain diameter wide, within ±3 projectile radii of
    /// the impact point, at launch.
    #[default]
    ColumnMean,
    /// The highest top (y + r) of the bed discs whose centres lie within ±5 mm of the impact
    /// point, on the first particle frame (at launch).
    HighestTop,
}

/// The highest top (y + r) of the discs `i` with `counts(i)` whose centres lie within
/// ±[`HIGHEST_TOP_HALF_WIDTH_M`] of `impact_x_m`; `None` if there is none.
pub fn highest_top_m(x_m: &[f32], y_m: &[f32], radius_m: &[f32], impact_x_m: f64, counts: impl Fn(usize) -> bool) -> Option<f64> {
    (0..x_m.len())
        .filter(|&i| counts(i) && (f64::from(x_m[i]) - impact_x_m).abs() <= HIGHEST_TOP_HALF_WIDTH_M)
        .map(|i| f64::from(y_m[i]) + f64::from(radius_m[i]))
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_highest_top_is_taken_within_five_millimetres_of_the_impact_point() {
        // Discs at x = 0, 4.9, 5.1 and −3 mm; the one at 4.9 mm is highest among those within
        // ±5 mm, the one at 5.1 mm is higher still but outside, the last one is skipped.
        let x = [0.0, 0.0049, 0.0051, -0.003];
        let y = [0.010, 0.012, 0.020, 0.030];
        let r = [0.0005; 4];
        let top = highest_top_m(&x, &y, &r, 0.0, |i| i != 3).expect("a top");
        assert!((top - (f64::from(0.012f32) + f64::from(0.0005f32))).abs() < 1e-12, "{top}");
        assert_eq!(highest_top_m(&x, &y, &r, 0.1, |_| true), None);
    }
}
