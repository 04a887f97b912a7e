//! The bed's surface profile and the crater the impact leaves in it.

/// The bed's surface: at each x, the top of the highest disc over it, y + √(r² − (x − x_c)²)
/// (the discs' outline, continuous in x). Discs are kept by column one `column_m` wide (the
/// largest diameter or more), so a box of any width costs memory for its discs only, and a
/// height looks at three columns; where no disc lies over x there is no surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceProfile {
    /// Column index → its discs' (centre x, centre y, radius) (m).
    discs: std::collections::BTreeMap<i64, Vec<(f64, f64, f64)>>,
    /// Column width (m).
    column_m: f64,
    /// Box width (m).
    width_m: f64,
}

impl SurfaceProfile {
    /// The surface height at `x_m` (m): the top of the highest disc over it, `NaN` where none is.
    pub fn height_at(&self, x_m: f64) -> f64 {
        let c = (x_m / self.column_m).floor() as i64;
        let mut top = f64::NAN;
        for column in c - 1..=c + 1 {
            for &(x, y, r) in self.discs.get(&column).into_iter().flatten() {
                let dx = x_m - x;
                if dx.abs() <= r {
                    let t = y + (r * r - dx * dx).sqrt();
                    if top.is_nan() || t > top {
                        top = t;
                    }
                }
            }
        }
        top
    }

    /// The box width (m).
    pub fn width_m(&self) -> f64 {
        self.width_m
    }

    /// The stretch of x its discs cover, from the leftmost disc's left edge to the rightmost's
    /// right edge (m); `None` without discs.
    pub fn extent_m(&self) -> Option<(f64, f64)> {
        let discs = self.discs.values().flatten();
        let left = discs.clone().map(|(x, _, r)| x - r).reduce(f64::min)?;
        let right = discs.map(|(x, _, r)| x + r).reduce(f64::max)?;
        Some((left, right))
    }
}

/// The surface profile of the discs `i` with `counts(i)` (the projectile and grains in flight
/// are not surface), in a box `width_m` wide, by columns `column_m` wide (at least the largest
/// diameter). Coordinates come as recorded in frames (f32) or as f64.
pub fn surface_profile<T: Copy + Into<f64>>(
    x_m: &[T],
    y_m: &[T],
    radius_m: &[T],
    width_m: f64,
    column_m: f64,
    counts: impl Fn(usize) -> bool,
) -> SurfaceProfile {
    let largest = (0..radius_m.len()).filter(|&i| counts(i)).map(|i| 2.0 * radius_m[i].into()).filter(|d| d.is_finite()).fold(0.0, f64::max);
    let column_m = column_m.max(largest);
    let mut discs: std::collections::BTreeMap<i64, Vec<(f64, f64, f64)>> = std::collections::BTreeMap::new();
    for i in 0..x_m.len().min(y_m.len()).min(radius_m.len()) {
        let (x, y, r) = (x_m[i].into(), y_m[i].into(), radius_m[i].into());
        if counts(i) && x.is_finite() && y.is_finite() && r.is_finite() && (0.0..=width_m).contains(&x) {
            discs.entry((x / column_m).floor() as i64).or_default().push((x, y, r));
        }
    }
    SurfaceProfile { discs, column_m, width_m }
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

/// Steps per column width of the walk that finds the crater's edges, before each edge is
/// refined by bisection to [`EDGE_TOLERANCE`] of a column.
const STEPS_PER_COLUMN: f64 = 20.0;
/// The tolerance of an edge, in column widths.
const EDGE_TOLERANCE: f64 = 1e-6;

/// Width of the crater (m): the stretch of x around `impact_x_m` over which the final surface
/// is not intact — it lies more than `depth_threshold_m` below the initial one, or is gone —
/// ending where it is there again within the threshold of the initial (or where the initial had
/// none: a surface that rose); its edges found to a millionth of a column (0 if the surface at
/// the impact point is intact). The surfaces are the discs' outlines, so the width is not
/// quantised to columns; a point neither surface covers (the hairline between two touching
/// discs, recorded in f32) ends nothing.
pub fn crater_width_m(initial: &SurfaceProfile, last: &SurfaceProfile, impact_x_m: f64, column_m: f64, depth_threshold_m: f64) -> f64 {
    // The walk ends at the box's walls and where neither surface has a disc any more.
    let Some(((a0, a1), (b0, b1))) = initial.extent_m().zip(last.extent_m()) else { return 0.0 };
    let (start, width) = (a0.min(b0).max(0.0), a1.max(b1).min(initial.width_m().min(last.width_m())));
    let sunk = |x: f64| {
        let (i, l) = (initial.height_at(x), last.height_at(x));
        let intact = l.is_finite() && (i.is_nan() || i - l <= depth_threshold_m);
        !intact
    };
    if !(width > start) {
        return 0.0;
    }
    let centre = impact_x_m.clamp(start, width);
    let (i, l) = (initial.height_at(centre), last.height_at(centre));
    if !(i - l > depth_threshold_m || (i.is_finite() && l.is_nan())) {
        return 0.0;
    }
    let step = column_m / STEPS_PER_COLUMN;
    // Walks from the centre while the surface is sunk; then bisects between the last sunk and
    // the first unsunk point (the box's wall ends the walk: the edge is there).
    let edge = |direction: f64| {
        let mut inside = centre;
        loop {
            let next = (inside + direction * step).clamp(start, width);
            if next == inside {
                return inside;
            }
            if !sunk(next) {
                let mut outside = next;
                while (outside - inside).abs() > EDGE_TOLERANCE * column_m {
                    let middle = 0.5 * (inside + outside);
                    if sunk(middle) {
                        inside = middle;
                    } else {
                        outside = middle;
                    }
                }
                return 0.5 * (inside + outside);
            }
            inside = next;
        }
    };
    edge(1.0) - edge(-1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of touching discs of radius ½ on the floor, one per unit column, tops `tops`
    /// (each disc lifted to its top).
    fn profile(tops: &[f64]) -> SurfaceProfile {
        let x: Vec<f64> = (0..tops.len()).map(|c| c as f64 + 0.5).collect();
        let y: Vec<f64> = tops.iter().map(|t| t - 0.5).collect();
        surface_profile(&x, &y, &vec![0.5; tops.len()], tops.len() as f64, 1.0, |_| true)
    }

    #[test]
    fn the_surface_is_the_discs_outline() {
        let p = profile(&[10.0, 10.0]);
        assert_eq!(p.height_at(0.5), 10.0);
        // Between two touching discs the outline dips to their centres' height.
        assert!((p.height_at(1.0) - 9.5).abs() < 1e-12);
        assert!((p.height_at(0.75) - (9.5 + 0.25f64.mul_add(-0.25, 0.25).sqrt())).abs() < 1e-12);
        assert!(profile(&[]).height_at(0.5).is_nan());
    }

    #[test]
    fn a_dip_of_three_discs_is_as_wide_as_the_outlines_say() {
        let initial = [10.0; 9];
        let mut last = initial;
        for c in last.iter_mut().take(6).skip(3) {
            *c = 7.0;
        }
        last[8] = 5.0; // a separate dip, not connected to the impact point
        let (initial, last) = (profile(&initial), profile(&last));
        // The sunk discs span x = 3…6; the outline of the neighbours at 2.5 and 6.5 (top 10)
        // reaches below 10 − 1 = 9 nowhere, so the edges are where the sunk discs' outlines
        // meet the untouched ones': x = 3 and 6 exactly (the neighbours end there).
        let width = crater_width_m(&initial, &last, 4.5, 1.0, 1.0);
        assert!((width - 3.0).abs() < 1e-5, "{width}");
        assert_eq!(crater_width_m(&initial, &initial, 4.5, 1.0, 1.0), 0.0);
        // A disc sunk by 0.4 with its left neighbour moved 0.2 over it: the crater starts where
        // the neighbour's outline falls 0.3 below the first frame's, inside the column, so the
        // width is not a column count (a grain diameter).
        let x = [0.5, 1.5, 2.5, 3.7, 4.5, 5.5, 6.5];
        let y = [9.5, 9.5, 9.5, 9.5, 9.1, 9.5, 9.5];
        let last = surface_profile(&x, &y, &[0.5; 7], 7.0, 1.0, |_| true);
        let initial = profile(&[10.0; 7]);
        let width = crater_width_m(&initial, &last, 4.5, 1.0, 0.3);
        // Its left edge solves √(¼ − (x − 4.5)²) − √(¼ − (x − 3.7)²) = 0.3 on (4.1, 4.2).
        let gap = |x: f64| (0.25 - (x - 4.5) * (x - 4.5)).sqrt() - (0.25 - (x - 3.7) * (x - 3.7)).sqrt() - 0.3;
        let left = 5.0 - width;
        assert!(left > 4.1 && left < 4.2 && gap(left).abs() < 1e-4, "width {width}, left edge {left}");
    }

    #[test]
    fn a_box_of_absurd_width_costs_the_memory_of_its_discs_only() {
        // A 10¹² m box (a damaged or hostile box.width_m): only the discs' columns are kept.
        let p = surface_profile(&[0.5, 2.5, 3.5], &[1.0, 1.0, 2.0], &[0.5; 3], 1e12, 1.0, |_| true);
        assert_eq!(p.discs.len(), 3);
        assert_eq!((p.height_at(0.5), p.height_at(2.5), p.height_at(3.5)), (1.5, 1.5, 2.5));
        assert!(p.height_at(1.5).is_nan() && p.height_at(999_999_999_999.0).is_nan());
        let last = surface_profile(&[0.5, 2.5, 3.5], &[1.0, 0.0, 0.0], &[0.5; 3], 1e12, 1.0, |_| true);
        // The sunk discs at 2.5 and 3.5 and the stretch 1…2 that no disc covers in either
        // frame: the crater runs to the intact disc at 0.5, its edge at x = 1.
        let width = crater_width_m(&p, &last, 3.0, 1.0, 0.5);
        assert!((width - 3.0).abs() < 1e-5, "{width}");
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
    fn profile_takes_the_highest_outline_and_skips_the_projectile() {
        let p = surface_profile(&[0.5, 0.6, 1.5, 1.5], &[1.0, 2.0, 1.0, 9.0], &[0.5; 4], 2.0, 1.0, |i| i != 3);
        assert_eq!((p.height_at(0.6), p.height_at(1.5)), (2.5, 1.5));
    }
}
