//! The bed's surface profile and the crater the impact leaves in it.

/// Top (y + r) of the highest disc in each column one `column_m` wide across `[0, width_m)`;
/// `NaN` for an empty column. `skip` excludes one disc (the projectile). Coordinates come as
/// recorded in frames (f32) or as f64.
pub fn surface_profile<T: Copy + Into<f64>>(
    x_m: &[T],
    y_m: &[T],
    radius_m: &[T],
    width_m: f64,
    column_m: f64,
    skip: Option<usize>,
) -> Vec<f64> {
    let columns = (width_m / column_m).ceil().max(1.0) as usize;
    let mut top = vec![f64::NAN; columns];
    for i in 0..x_m.len() {
        if Some(i) == skip {
            continue;
        }
        let c = (x_m[i].into() / column_m).floor();
        if c >= 0.0 && (c as usize) < columns {
            let t = y_m[i].into() + radius_m[i].into();
            let slot = &mut top[c as usize];
            if slot.is_nan() || t > *slot {
                *slot = t;
            }
        }
    }
    top
}

/// Width of the crater (m): the contiguous run of columns around `impact_x_m` whose final
/// surface lies more than `depth_threshold_m` below the initial one (0 if there is none).
pub fn crater_width_m(initial: &[f64], last: &[f64], impact_x_m: f64, column_m: f64, depth_threshold_m: f64) -> f64 {
    let n = initial.len().min(last.len());
    if n == 0 {
        return 0.0;
    }
    let sunk = |c: usize| initial[c] - last[c] > depth_threshold_m || (initial[c].is_finite() && last[c].is_nan());
    let centre = ((impact_x_m / column_m).floor().max(0.0) as usize).min(n - 1);
    if !sunk(centre) {
        return 0.0;
    }
    let mut lo = centre;
    while lo > 0 && sunk(lo - 1) {
        lo -= 1;
    }
    let mut hi = centre;
    while hi + 1 < n && sunk(hi + 1) {
        hi += 1;
    }
    (hi - lo + 1) as f64 * column_m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dip_of_three_columns_is_three_columns_wide() {
        let initial = vec![10.0; 9];
        let mut last = initial.clone();
        for c in 3..6 {
            last[c] = 7.0;
        }
        last[8] = 5.0; // a separate dip, not connected to the impact point
        assert_eq!(crater_width_m(&initial, &last, 4.5, 1.0, 1.0), 3.0);
        assert_eq!(crater_width_m(&initial, &initial, 4.5, 1.0, 1.0), 0.0);
    }

    #[test]
    fn profile_takes_the_highest_top_per_column_and_skips_the_projectile() {
        let p = surface_profile(&[0.5, 0.6, 1.5, 1.5], &[1.0, 2.0, 1.0, 9.0], &[0.5; 4], 2.0, 1.0, Some(3));
        assert_eq!(p, vec![2.5, 1.5]);
    }
}
