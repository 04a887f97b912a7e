//! Fit of the projectile's deceleration to the Allen/Poncelet law −dv/dt = αv² + βv + γ
//! (the paper's eq. 1), by least squares on (v², v, 1) with the signs the law's terms
//! require (α, β, γ ≥ 0: inertial drag, viscous-like drag and a resisting force never
//! accelerate), and to the Poncelet form αv² + γ (β = 0) beside it.
//!
//! With three unknowns the non-negative least-squares problem is solved exactly by its
//! supports: the optimum is the unconstrained least-squares fit on some subset of the terms
//! with every coefficient ≥ 0, so the best such fit over the 7 non-empty subsets is it.

use serde::Serialize;

/// A fit leaves this fraction of the RMS deceleration unexplained or more: flagged as poor.
pub const POOR_FIT_RESIDUAL: f64 = 0.1;

/// Fitted drag law and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DragFit {
    /// α (1/m): inertial drag coefficient, ≥ 0.
    pub alpha_per_m: f64,
    /// β (1/s): viscous-like term, ≥ 0.
    pub beta_per_s: f64,
    /// γ (m/s²): constant (static, depth-averaged) resistance, ≥ 0.
    pub gamma_m_per_s2: f64,
    /// RMS residual over RMS deceleration (0 = perfect).
    pub relative_residual: f64,
    /// `relative_residual` ≥ [`POOR_FIT_RESIDUAL`]: the law does not describe this descent.
    pub poor_fit: bool,
    /// The Poncelet form αv² + γ (β = 0), also with α, γ ≥ 0.
    pub poncelet: PonceletFit,
    /// Samples used.
    pub samples: usize,
}

/// −dv/dt = αv² + γ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PonceletFit {
    /// α (1/m), ≥ 0.
    pub alpha_per_m: f64,
    /// γ (m/s²), ≥ 0.
    pub gamma_m_per_s2: f64,
    /// RMS residual over RMS deceleration.
    pub relative_residual: f64,
}

/// Fits `deceleration_m_per_s2` (positive = slowing down) against `speed_m_per_s`; `None` with
/// fewer than 4 samples or when the speeds cannot tell the three terms apart (e.g. constant).
pub fn fit(speed_m_per_s: &[f64], deceleration_m_per_s2: &[f64]) -> Option<DragFit> {
    let n = speed_m_per_s.len().min(deceleration_m_per_s2.len());
    if n < 4 {
        return None;
    }
    let problem = Problem::new(&speed_m_per_s[..n], &deceleration_m_per_s2[..n]);
    problem.on_support(0b111)?;
    let full = problem.non_negative([true, true, true])?;
    let poncelet = problem.non_negative([true, false, true])?;
    let relative = |f: &Coefficients| f.residual.sqrt() / problem.signal.sqrt().max(f64::MIN_POSITIVE);
    let relative_residual = relative(&full);
    Some(DragFit {
        alpha_per_m: full.c[0],
        beta_per_s: full.c[1],
        gamma_m_per_s2: full.c[2],
        relative_residual,
        poor_fit: relative_residual >= POOR_FIT_RESIDUAL,
        poncelet: PonceletFit { alpha_per_m: poncelet.c[0], gamma_m_per_s2: poncelet.c[2], relative_residual: relative(&poncelet) },
        samples: n,
    })
}

/// The normal equations of rows (u², u, 1), u = v / max|v| (so the system is well
/// conditioned), and what the coefficients are divided by to unscale them.
struct Problem<'a> {
    speed: &'a [f64],
    deceleration: &'a [f64],
    ata: [[f64; 3]; 3],
    aty: [f64; 3],
    scale: [f64; 3],
    signal: f64,
}

/// Coefficients (α, β, γ) in SI and the sum of squared residuals.
struct Coefficients {
    c: [f64; 3],
    residual: f64,
}

impl<'a> Problem<'a> {
    fn new(speed: &'a [f64], deceleration: &'a [f64]) -> Self {
        let scale = speed.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
        let (mut ata, mut aty) = ([[0.0; 3]; 3], [0.0; 3]);
        for (v, y) in speed.iter().zip(deceleration) {
            let u = v / scale;
            let row = [u * u, u, 1.0];
            for i in 0..3 {
                aty[i] += row[i] * y;
                for j in 0..3 {
                    ata[i][j] += row[i] * row[j];
                }
            }
        }
        let signal = deceleration.iter().map(|y| y * y).sum();
        Self { speed, deceleration, ata, aty, scale: [scale * scale, scale, 1.0], signal }
    }

    /// The best fit with every coefficient ≥ 0 using only the terms `allowed`.
    fn non_negative(&self, allowed: [bool; 3]) -> Option<Coefficients> {
        (1u8..8)
            .filter(|mask| (0..3).all(|k| mask & (1 << k) == 0 || allowed[k]))
            .filter_map(|mask| self.on_support(mask))
            .filter(|f| f.c.iter().all(|c| *c >= 0.0))
            .min_by(|a, b| a.residual.total_cmp(&b.residual))
    }

    /// Unconstrained least squares on the terms of `mask` (bit k: term k), the others 0.
    fn on_support(&self, mask: u8) -> Option<Coefficients> {
        let terms: Vec<usize> = (0..3).filter(|k| mask & (1 << k) != 0).collect();
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        for (i, &ti) in terms.iter().enumerate() {
            b[i] = self.aty[ti];
            for (j, &tj) in terms.iter().enumerate() {
                a[i][j] = self.ata[ti][tj];
            }
        }
        let x = solve(a, b, terms.len())?;
        let mut c = [0.0; 3];
        for (i, &t) in terms.iter().enumerate() {
            c[t] = x[i] / self.scale[t];
        }
        let residual = self
            .speed
            .iter()
            .zip(self.deceleration)
            .map(|(v, y)| (y - (c[0] * v * v + c[1] * v + c[2])).powi(2))
            .sum();
        Some(Coefficients { c, residual })
    }
}

/// Gaussian elimination with partial pivoting on the leading `n`×`n` block (n ≤ 3).
fn solve(mut a: [[f64; 3]; 3], mut b: [f64; 3], n: usize) -> Option<[f64; 3]> {
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_law_exactly() {
        let v: Vec<f64> = (1..50).map(|k| k as f64 * 0.7).collect();
        let y: Vec<f64> = v.iter().map(|v| 120.0 * v * v + 35.0 * v + 900.0).collect();
        let f = fit(&v, &y).expect("fit");
        assert!((f.alpha_per_m - 120.0).abs() < 1e-6 * 120.0);
        assert!((f.beta_per_s - 35.0).abs() < 1e-5 * 35.0);
        assert!((f.gamma_m_per_s2 - 900.0).abs() < 1e-6 * 900.0);
        assert!(f.relative_residual < 1e-10 && !f.poor_fit);
        // The Poncelet form cannot fit the βv term: it is worse, and still non-negative.
        assert!(f.poncelet.relative_residual > 1e-4);
        assert!(f.poncelet.alpha_per_m >= 0.0 && f.poncelet.gamma_m_per_s2 >= 0.0);
    }

    #[test]
    fn a_law_that_would_need_negative_drag_is_fitted_with_it_at_zero() {
        // −dv/dt = −50 v² + 4000 v: the unconstrained fit gives α < 0; the constrained one
        // keeps α ≥ 0 (here α = 0) and must be the best such fit.
        let v: Vec<f64> = (1..60).map(|k| k as f64 * 0.5).collect();
        let y: Vec<f64> = v.iter().map(|v| -50.0 * v * v + 4000.0 * v).collect();
        let f = fit(&v, &y).expect("fit");
        assert!(f.alpha_per_m >= 0.0 && f.beta_per_s >= 0.0 && f.gamma_m_per_s2 >= 0.0, "{f:?}");
        assert_eq!(f.alpha_per_m, 0.0);
        assert!(f.relative_residual > 0.0);
        // No non-negative (α, β, γ) on a grid around it does better.
        let rss = |a: f64, b: f64, g: f64| v.iter().zip(&y).map(|(v, y)| (y - (a * v * v + b * v + g)).powi(2)).sum::<f64>();
        let best = rss(f.alpha_per_m, f.beta_per_s, f.gamma_m_per_s2);
        for da in [0.0, 1.0, 10.0] {
            for db in [-100.0, -10.0, 0.0, 10.0, 100.0] {
                for dg in [0.0, 100.0, 1000.0] {
                    let (a, b, g) = (f.alpha_per_m + da, (f.beta_per_s + db).max(0.0), f.gamma_m_per_s2 + dg);
                    assert!(rss(a, b, g) >= best * (1.0 - 1e-12), "({a}, {b}, {g}) fits better");
                }
            }
        }
    }

    #[test]
    fn a_poor_fit_is_flagged() {
        // A deceleration that oscillates in v: no quadratic describes it.
        let v: Vec<f64> = (1..80).map(|k| k as f64 * 0.4).collect();
        let y: Vec<f64> = v.iter().map(|v| 1000.0 * (1.0 + (3.0 * v).sin())).collect();
        let f = fit(&v, &y).expect("fit");
        assert!(f.relative_residual >= POOR_FIT_RESIDUAL && f.poor_fit, "{f:?}");
    }

    #[test]
    fn constant_speed_is_singular() {
        assert!(fit(&[3.0; 10], &[1.0; 10]).is_none());
    }
}
