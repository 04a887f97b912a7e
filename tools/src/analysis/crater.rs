//! The bed's surface profile and the crater the impact leaves in it.

/// The bed's surface as the top (y + r) of the highest disc in each column one `column_m`
/// wide across `[0, width_m)`. Only the columns that hold a disc are stored, so a box of any
/// width costs memory for its discs only; a column without a disc has no surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceProfile {
    /// Column index → the top of its highest disc (m).
    tops: std::collections::BTreeMap<usize, f64>,
    /// Columns across the box.
    columns: usize,
}

impl SurfaceProfile {
    /// The top of column `c` (m), `NaN` for an empty column.
    pub fn top(&self, c: usize) -> f64 {
        self.tops.get(&c).copied().unwrap_or(f64::NAN)
    }

    /// Columns across the box.
    pub fn columns(&self) -> usize {
        self.columns
    }
}

/// The surface profile of the discs `i` with `counts(i)` (the projectile and grains in flight
/// are not surface). Coordinates come as recorded in frames (f32) or as f64.
pub fn surface_profile<T: Copy + Into<f64>>(
    x_m: &[T],
    y_m: &[T],
    radius_m: &[T],
    width_m: f64,
    column_m: f64,
    counts: impl Fn(usize) -> bool,
) -> SurfaceProfile {
    // (A float-to-int cast saturates: a box of absurd width has usize::MAX columns.)
    let columns = (width_m / column_m).ceil().max(1.0) as usize;
    let mut tops = std::collections::BTreeMap::new();
    for i in 0..x_m.len().min(y_m.len()).min(radius_m.len()) {
        if !counts(i) {
            continue;
        }
        let c = (x_m[i].into() / column_m).floor();
        if c >= 0.0 && c < columns as f64 {
            let t = y_m[i].into() + radius_m[i].into();
            let slot = tops.entry(c as usize).or_insert(f64::NAN);
            if slot.is_nan() || t > *slot {
                *slot = t;
            }
        }
    }
    SurfaceProfile { tops, columns }
}

/// Which discs belong to the bed: those connected to the floor (y = 0) through discs that
/// touch or nearly touch (a gap of at most `gap_m`). A grain in flight — ejecta above the
/// bed, alone or in a clump — is not. `counts(i)` false leaves disc `i` out (the projectile).
pub fn grounded<T: Copy + Into<f64>>(x_m: &[T], y_m: &[T], radius_m: &[T], gap_m: f64, counts: impl Fn(usize) -> bool) -> Vec<bool> {
    let n = x_m.len().min(y_m.len()).min(radius_m.len());
    let f64s = |v: &[T]| v[..n].iter().map(|a| (*a).into()).collect::<Vec<f64>>();
    let (x, y, r) = (f64s(x_m), f64s(y_m), f64s(radius_m));
    let cell = 2.0 * r.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max) + gap_m;
    let key = |i: usize| ((x[i] / cell).floor() as i64, (y[i] / cell).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for i in (0..n).filter(|&i| counts(i) && x[i].is_finite() && y[i].is_finite()) {
        grid.entry(key(i)).or_default().push(i);
    }
    let mut bed = vec![false; n];
    let mut stack: Vec<usize> = grid.values().flatten().copied().filter(|&i| y[i] - r[i] <= gap_m).collect();
    for &i in &stack {
        bed[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (cx, cy) = key(i);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                    if !bed[j] && (x[j] - x[i]).hypot(y[j] - y[i]) <= r[i] + r[j] + gap_m {
                        bed[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
    }
    bed
}

/// Width of the crater (m): the contiguous run of columns around `impact_x_m` whose final
/// surface lies more than `depth_threshold_m` below the initial one (0 if there is none).
pub fn crater_width_m(initial: &SurfaceProfile, last: &SurfaceProfile, impact_x_m: f64, column_m: f64, depth_threshold_m: f64) -> f64 {
    let n = initial.columns().min(last.columns());
    if n == 0 {
        return 0.0;
    }
    // A sunk column had a surface at the start, so the walk below visits stored columns only.
    let sunk = |c: usize| {
        let (i, l) = (initial.top(c), last.top(c));
        i - l > depth_threshold_m || (i.is_finite() && l.is_nan())
    };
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

    /// A profile of one disc per column, each of radius ½ in columns 1 wide, tops `tops`.
    fn profile(tops: &[f64]) -> SurfaceProfile {
        let x: Vec<f64> = (0..tops.len()).map(|c| c as f64 + 0.5).collect();
        let y: Vec<f64> = tops.iter().map(|t| t - 0.5).collect();
        surface_profile(&x, &y, &vec![0.5; tops.len()], tops.len() as f64, 1.0, |_| true)
    }

    #[test]
    fn a_dip_of_three_columns_is_three_columns_wide() {
        let initial = [10.0; 9];
        let mut last = initial;
        for c in last.iter_mut().take(6).skip(3) {
            *c = 7.0;
        }
        last[8] = 5.0; // a separate dip, not connected to the impact point
        let (initial, last) = (profile(&initial), profile(&last));
        assert_eq!(crater_width_m(&initial, &last, 4.5, 1.0, 1.0), 3.0);
        assert_eq!(crater_width_m(&initial, &initial, 4.5, 1.0, 1.0), 0.0);
    }

    #[test]
    fn a_box_of_absurd_width_costs_the_memory_of_its_discs_only() {
        // 10¹² columns (a damaged or hostile box.width_m): a dense profile would be 8 TB.
        let p = surface_profile(&[0.5, 2.5, 3.5], &[1.0, 1.0, 2.0], &[0.5; 3], 1e12, 1.0, |_| true);
        assert_eq!(p.columns(), 1_000_000_000_000);
        assert_eq!((p.top(0), p.top(2), p.top(3)), (1.5, 1.5, 2.5));
        assert!(p.top(1).is_nan() && p.top(999_999_999_999).is_nan());
        let last = surface_profile(&[0.5, 2.5, 3.5], &[1.0, 0.0, 0.0], &[0.5; 3], 1e12, 1.0, |_| true);
        assert_eq!(crater_width_m(&p, &last, 3.0, 1.0, 0.5), 2.0);
    }

    #[test]
    fn grains_in_flight_are_not_part_of_the_bed() {
        // A column of three touching discs on the floor, a clump of two touching discs in the
        // air above it, and a projectile (left out) bridging them.
        let x = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5];
        let y = [0.5, 1.5, 2.5, 5.0, 6.0, 3.75];
        let r = [0.5, 0.5, 0.5, 0.5, 0.5, 1.0];
        let bed = grounded(&x, &y, &r, 0.05, |i| i != 5);
        assert_eq!(bed, vec![true, true, true, false, false, false]);
        // With the projectile counted it connects the clump to the bed.
        assert_eq!(grounded(&x, &y, &r, 0.05, |_| true), vec![true; 6]);
    }

    #[test]
    fn profile_takes_the_highest_top_per_column_and_skips_the_projectile() {
        let p = surface_profile(&[0.5, 0.6, 1.5, 1.5], &[1.0, 2.0, 1.0, 9.0], &[0.5; 4], 2.0, 1.0, |i| i != 3);
        assert_eq!((p.columns(), p.top(0), p.top(1)), (2, 2.5, 1.5));
    }
}
