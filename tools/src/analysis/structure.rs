//! The structure of a settled bed: packing fraction, coordination number and crystallinity,
//! so that beds made by different protocols (plunge's pour, another code's settling, a
//! jittered lattice) can be told apart before their impacts are compared.
//!
//! Definitions (2D discs; docs/physics.md):
//! - the **window**: discs whose centres lie at least [`EDGE_GAP_DIAMETERS`] mean diameters
//!   from the side walls, the floor and the bed's top (the highest disc top), so that the
//!   walls' and the free surface's layering does not count;
//! - **packing fraction** φ: the disc area inside the window over the window's area (each
//!   disc cut exactly by the window's edges and corners, so a lattice gives its exact φ);
//! - **coordination number** Z: the mean number of discs each window disc overlaps
//!   (centre distance below r_i + r_j); discs without a contact (rattlers) count with 0;
//! - **crystallinity**: the bond-orientational order |ψ₆| = |⟨exp(6iθ)⟩| over the bonds to
//!   the neighbours within [`NEIGHBOUR_CUTOFF`] × (r_i + r_j), averaged over the window's
//!   discs, and the fraction of them with |ψ₆| > [`CRYSTALLINE_PSI6`]. A triangular lattice
//!   has |ψ₆| = 1, a square one 0, a random close packing of discs about 0.4–0.6.

use serde::Serialize;

use plunge_format::recording::{Recording, RecordingError};

/// Distance of the window from walls, floor and top, in mean disc diameters.
pub const EDGE_GAP_DIAMETERS: f64 = 2.0;
/// Neighbours of the bond-order parameter: centres within this factor of r_i + r_j.
pub const NEIGHBOUR_CUTOFF: f64 = 1.2;
/// A disc whose |ψ₆| exceeds this is counted as crystalline.
pub const CRYSTALLINE_PSI6: f64 = 0.7;

/// The structure of one bed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BedStructure {
    /// Discs whose centres lie in the window (those Z and ψ₆ average over).
    pub window_discs: usize,
    /// Packing fraction φ in the window (dimensionless).
    pub packing_fraction: f64,
    /// Mean contacts per window disc (dimensionless).
    pub coordination_number: f64,
    /// Fraction of window discs without a contact.
    pub rattler_fraction: f64,
    /// Mean |ψ₆| over the window's discs (dimensionless, 0–1).
    pub mean_psi6: f64,
    /// Fraction of window discs with |ψ₆| > [`CRYSTALLINE_PSI6`].
    pub crystalline_fraction: f64,
}

/// The prefix of the structure's keys in a recording's `bed` metadata record
/// (`structure.packing_fraction`, …; `plunge_schemas::metadata::BED`).
pub const RECORDED_PREFIX: &str = "structure.";

impl BedStructure {
    /// Its fields as metadata keys ([`RECORDED_PREFIX`] + field name) and values in
    /// round-trip form, as plunge records them with the bed.
    pub fn metadata_keys(&self) -> Vec<(String, String)> {
        let fields = serde_json::to_value(self).ok().and_then(|v| v.as_object().cloned()).unwrap_or_default();
        fields.into_iter().map(|(name, value)| (format!("{RECORDED_PREFIX}{name}"), value.to_string())).collect()
    }

    /// The structure recorded in a metadata record by [`BedStructure::metadata_keys`]; `None`
    /// when the record holds none, an error naming the key when one is missing or no number.
    pub fn from_metadata(record: &std::collections::BTreeMap<String, String>) -> Option<Result<BedStructure, String>> {
        if !record.keys().any(|k| k.starts_with(RECORDED_PREFIX)) {
            return None;
        }
        let number = |name: &str| -> Result<f64, String> {
            let key = format!("{RECORDED_PREFIX}{name}");
            let text = record.get(&key).ok_or_else(|| format!("{key} is missing"))?;
            text.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{key} = {text:?} is not a finite number"))
        };
        let parsed = (|| {
            let window_discs = number("window_discs")?;
            if window_discs < 1.0 || window_discs.fract() != 0.0 {
                return Err(format!("{RECORDED_PREFIX}window_discs = {window_discs} is not a count ≥ 1"));
            }
            Ok(BedStructure {
                window_discs: window_discs as usize,
                packing_fraction: number("packing_fraction")?,
                coordination_number: number("coordination_number")?,
                rattler_fraction: number("rattler_fraction")?,
                mean_psi6: number("mean_psi6")?,
                crystalline_fraction: number("crystalline_fraction")?,
            })
        })();
        Some(parsed)
    }
}

/// The structure of the discs `(x_m[i], y_m[i], radius_m[i])` for the `i` with `counts(i)`,
/// in a box from x = 0 to `width_m` with its floor at y = 0; `None` if the window holds no disc.
pub fn bed_structure(x_m: &[f32], y_m: &[f32], radius_m: &[f32], width_m: f64, counts: impl Fn(usize) -> bool) -> Option<BedStructure> {
    let mut discs: Vec<(f64, f64, f64)> =
        (0..x_m.len()).filter(|&i| counts(i)).map(|i| (f64::from(x_m[i]), f64::from(y_m[i]), f64::from(radius_m[i]))).collect();
    // Summed in an order of their own (by x, then y, then r), so that how the discs are
    // numbered (a bed file's and an impact's numbering differ) cannot change a last bit.
    discs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
    if discs.is_empty() {
        return None;
    }
    let mean_diameter = 2.0 * discs.iter().map(|d| d.2).sum::<f64>() / discs.len() as f64;
    let top = discs.iter().map(|d| d.1 + d.2).fold(f64::NEG_INFINITY, f64::max);
    let gap = EDGE_GAP_DIAMETERS * mean_diameter;
    let (x0, x1, y0, y1) = (gap, width_m - gap, gap, top - gap);
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    let inside: Vec<usize> = (0..discs.len()).filter(|&k| (x0..x1).contains(&discs[k].0) && (y0..y1).contains(&discs[k].1)).collect();
    if inside.is_empty() {
        return None;
    }
    // Each disc's area inside the window, exactly: its area less the parts beyond each edge,
    // plus the parts beyond both edges of each corner (counted twice among the edges'). The
    // window is wider and higher than a disc, so no part lies beyond two opposite edges.
    let area: f64 = discs
        .iter()
        .map(|&(x, y, r)| {
            let (left, right, bottom, top) = (x - x0, x1 - x, y - y0, y1 - y);
            let edges = [left, right, bottom, top].iter().map(|&d| beyond_m2(d, -r, r)).sum::<f64>();
            let corners = [(left, bottom), (left, top), (right, bottom), (right, top)].iter().map(|&(a, b)| beyond_m2(a, b, r)).sum::<f64>();
            (std::f64::consts::PI * r * r - edges + corners).max(0.0)
        })
        .sum();
    let (mut contacts, mut rattlers, mut psi6_sum, mut crystalline) = (0usize, 0usize, 0.0, 0usize);
    let largest_radius = discs.iter().map(|d| d.2).fold(0.0, f64::max);
    for &k in &inside {
        let (xk, yk, rk) = discs[k];
        let (mut touching, mut re, mut im, mut bonds) = (0usize, 0.0, 0.0, 0usize);
        // The discs are sorted by x: only those within the farthest neighbour's reach in x
        // can be neighbours (the others add nothing, so the sums are the same bits as over
        // every disc), which makes a 100 000-disc bed a matter of seconds, not hours.
        let reach = NEIGHBOUR_CUTOFF * (rk + largest_radius);
        let first = discs.partition_point(|d| d.0 < xk - reach);
        let end = discs.partition_point(|d| d.0 <= xk + reach);
        for (m, &(xm, ym, rm)) in discs.iter().enumerate().take(end).skip(first) {
            if m == k {
                continue;
            }
            let (dx, dy) = (xm - xk, ym - yk);
            let distance = dx.hypot(dy);
            if distance < rk + rm {
                touching += 1;
            }
            if distance < NEIGHBOUR_CUTOFF * (rk + rm) {
                let angle = 6.0 * dy.atan2(dx);
                re += angle.cos();
                im += angle.sin();
                bonds += 1;
            }
        }
        contacts += touching;
        rattlers += usize::from(touching == 0);
        let psi6 = if bonds > 0 { re.hypot(im) / bonds as f64 } else { 0.0 };
        psi6_sum += psi6;
        crystalline += usize::from(psi6 > CRYSTALLINE_PSI6);
    }
    let n = inside.len() as f64;
    Some(BedStructure {
        window_discs: inside.len(),
        packing_fraction: area / ((x1 - x0) * (y1 - y0)),
        coordination_number: contacts as f64 / n,
        rattler_fraction: rattlers as f64 / n,
        mean_psi6: psi6_sum / n,
        crystalline_fraction: crystalline as f64 / n,
    })
}

/// The structure of the bed a recording holds: the settled bed of a bed recording
/// (`run.kind = prepare`: its last particle frame), the bed at launch of an impact recording
/// (its first frame, without the projectile, the last disc).
pub fn of_recording(rec: &Recording) -> Result<BedStructure, RecordingError> {
    let metadata = rec.metadata()?;
    let path = rec.path();
    let width_m = Recording::metadata_number(&metadata, path, "scene", "box.width_m")?;
    let (first, last) = super::samples::first_and_last_frames(rec)?;
    let (frame, skip_last) = match metadata.get("run").and_then(|m| m.get("kind")).map(String::as_str) {
        Some("prepare") => (last, false),
        Some("impact") => (first, true),
        other => {
            let what = format!("neither a bed nor an impact recording (run.kind = {})", other.unwrap_or("none"));
            return Err(RecordingError::Missing { path: path.into(), what });
        }
    };
    let projectile = if skip_last { frame.x_m.len().checked_sub(1) } else { None };
    bed_structure(&frame.x_m, &frame.y_m, &frame.radius_m, width_m, |i| Some(i) != projectile)
        .ok_or_else(|| RecordingError::Missing { path: path.into(), what: "no disc far enough from the walls and the top".into() })
}

/// The area of a disc of radius `r` whose centre lies inside the window, beyond one edge or
/// beyond the two edges of a corner: the part of the disc (centred at the origin) with x > a
/// and y > b, where a and b are the centre's distances to the edges (positive inside the
/// window; b = −r for one edge alone). Closed form: the chord's length in y at each x is 2h,
/// h − b or 0 (h = √(r² − x²)) on pieces split at x = ±√(r² − b²), each integrated with
/// ∫h dx = (x h + r² asin(x/r)) / 2.
fn beyond_m2(a: f64, b: f64, r: f64) -> f64 {
    let lo = a.max(-r);
    if lo >= r || b >= r {
        return 0.0;
    }
    let antiderivative = |x: f64| {
        let x = x.clamp(-r, r);
        0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * (x / r).clamp(-1.0, 1.0).asin())
    };
    let chord = |x0: f64, x1: f64| if x1 > x0 { antiderivative(x1) - antiderivative(x0) } else { 0.0 };
    if b <= -r {
        return 2.0 * chord(lo, r);
    }
    let c = (r * r - b * b).sqrt();
    let (m0, m1) = (lo.max(-c), c);
    let middle = if m1 > m0 { chord(m0, m1) - b * (m1 - m0) } else { 0.0 };
    let outer = if b < 0.0 { 2.0 * (chord(lo, -c) + chord(lo.max(c), r)) } else { 0.0 };
    middle + outer
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Discs of radius `r` on a lattice with spacing slightly below 2r (so neighbours overlap),
    /// rows `dy` apart, every other row shifted by `shift`, filling a box `width` wide.
    fn lattice(r: f64, spacing: f64, dy: f64, shift: f64, width: f64, rows: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let (mut x, mut y, mut rs) = (Vec::new(), Vec::new(), Vec::new());
        for row in 0..rows {
            let mut cx = r + if row % 2 == 1 { shift } else { 0.0 };
            while cx + r <= width {
                x.push(cx as f32);
                y.push((r + row as f64 * dy) as f32);
                rs.push(r as f32);
                cx += spacing;
            }
        }
        (x, y, rs)
    }

    #[test]
    fn a_triangular_lattice_is_crystalline_with_six_contacts() {
        let (r, s) = (0.0005, 0.000999);
        let (x, y, rs) = lattice(r, s, s * 3f64.sqrt() / 2.0, s / 2.0, 0.05, 40);
        let b = bed_structure(&x, &y, &rs, 0.05, |_| true).expect("structure");
        // Close packing: φ = π/(2√3) at touching spacing (here 0.1 % tighter).
        let close = std::f64::consts::PI / (2.0 * 3f64.sqrt()) * (2.0 * r / s).powi(2);
        assert!((b.packing_fraction - close).abs() < 0.002, "φ = {} against {close}", b.packing_fraction);
        assert_eq!(b.coordination_number, 6.0);
        assert_eq!(b.rattler_fraction, 0.0);
        assert!(b.mean_psi6 > 0.999 && b.crystalline_fraction == 1.0, "{b:?}");
    }

    /// The part of a disc beyond an edge or a corner against counting the points of a fine
    /// grid over the disc (errors of the count: ~1e-4 of the disc's area).
    #[test]
    fn the_area_beyond_an_edge_or_a_corner_is_exact() {
        let (r, n) = (1.0, 1200);
        let count = |a: f64, b: f64| {
            let cell = 2.0 * r / n as f64;
            let inside = (0..n * n)
                .filter(|k| {
                    let (x, y) = (-r + (k % n) as f64 * cell + cell / 2.0, -r + (k / n) as f64 * cell + cell / 2.0);
                    x * x + y * y < r * r && x > a && y > b
                })
                .count();
            inside as f64 * cell * cell
        };
        for (a, b) in [(-0.9, 0.8), (0.6, -0.6), (0.0, -0.1), (0.4, 0.7), (-1.0, -1.0), (0.8, -0.2), (0.3, -r), (-0.5, -r)] {
            let (exact, counted) = (beyond_m2(a, b, r), count(a, b));
            assert!((exact - counted).abs() < 2e-3, "x > {a}, y > {b}: {exact} against {counted}");
        }
        let pi = std::f64::consts::PI;
        assert_eq!((beyond_m2(-2.0, -2.0, r), beyond_m2(0.0, -r, r), beyond_m2(0.0, 0.0, r), beyond_m2(r, 0.0, r)), (pi, pi / 2.0, pi / 4.0, 0.0));
    }

    #[test]
    fn a_square_lattice_has_four_contacts_and_no_sixfold_order() {
        let (r, s) = (0.0005, 0.000999);
        let (x, y, rs) = lattice(r, s, s, 0.0, 0.05, 40);
        let b = bed_structure(&x, &y, &rs, 0.05, |_| true).expect("structure");
        let square = std::f64::consts::PI / 4.0 * (2.0 * r / s).powi(2);
        assert!((b.packing_fraction - square).abs() < 0.002, "φ = {} against {square}", b.packing_fraction);
        assert_eq!(b.coordination_number, 4.0);
        // The four bonds at 0°, 90°, 180°, 270°: exp(6iθ) = 1, −1, 1, −1, which cancel.
        assert!(b.mean_psi6 < 1e-9 && b.crystalline_fraction == 0.0, "{b:?}");
    }

    #[test]
    fn the_numbering_of_the_discs_does_not_change_a_bit() {
        let (r, s) = (0.0005, 0.000999);
        let (x, y, rs) = lattice(r, s, s * 3f64.sqrt() / 2.0, s / 2.0, 0.05, 30);
        // Jittered (so that the sums have rounding to differ in), then numbered backwards.
        let jitter = |v: &[f32], k: f32| v.iter().enumerate().map(|(i, a)| a + k * ((i * 7919 % 13) as f32 - 6.0) * 1e-6).collect::<Vec<_>>();
        let (x, y) = (jitter(&x, 3.0), jitter(&y, 2.0));
        let reversed = |v: &[f32]| v.iter().rev().copied().collect::<Vec<_>>();
        let forward = bed_structure(&x, &y, &rs, 0.05, |_| true).expect("structure");
        let backward = bed_structure(&reversed(&x), &reversed(&y), &reversed(&rs), 0.05, |_| true).expect("structure");
        assert_eq!(format!("{forward:?}"), format!("{backward:?}"));
        assert!(forward.mean_psi6 < 0.999 && forward.coordination_number > 0.0, "{forward:?}");
    }

    #[test]
    fn separated_discs_are_rattlers_and_skipped_discs_do_not_count() {
        let (r, s) = (0.0005, 0.0015);
        let (x, y, rs) = lattice(r, s, s, 0.0, 0.05, 30);
        let b = bed_structure(&x, &y, &rs, 0.05, |_| true).expect("structure");
        assert_eq!((b.coordination_number, b.rattler_fraction), (0.0, 1.0));
        assert_eq!(bed_structure(&x, &y, &rs, 0.05, |_| false), None);
    }
}
