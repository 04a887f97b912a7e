//! The bed's surface near the impact point (DESIGN.md §4, "Definitions used by every tool").

use crate::physics::DiscSpec;

/// Surface height y_s (m): the mean, over the columns one bed diameter wide that lie within
/// ±3 projectile radii of `impact_x_m`, of the top (y + r) of each column's highest disc.
/// A disc belongs to the column holding its centre. Columns with no disc are skipped.
pub fn surface_height_m(bed: &[DiscSpec], impact_x_m: f64, projectile_radius_m: f64, column_width_m: f64) -> f64 {
    let half = 3.0 * projectile_radius_m;
    let columns = ((2.0 * half) / column_width_m).round().max(1.0) as usize;
    let left = impact_x_m - 0.5 * columns as f64 * column_width_m;
    let mut top = vec![f64::NEG_INFINITY; columns];
    for d in bed {
        let c = ((d.position_m.x - left) / column_width_m).floor();
        if c >= 0.0 && (c as usize) < columns {
            let slot = &mut top[c as usize];
            *slot = slot.max(d.position_m.y + d.radius_m);
        }
    }
    let filled: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    if filled.is_empty() {
        0.0
    } else {
        filled.iter().sum::<f64>() / filled.len() as f64
    }
}

/// Highest top (y + r) of the discs that a projectile falling straight down at `x_m`
/// could touch first: those with |x − x_m| < r_p + r (m).
pub fn highest_top_under_m(bed: &[DiscSpec], x_m: f64, projectile_radius_m: f64) -> f64 {
    bed.iter()
        .filter(|d| (d.position_m.x - x_m).abs() < projectile_radius_m + d.radius_m)
        .map(|d| d.position_m.y + d.radius_m)
        .fold(0.0, f64::max)
}
