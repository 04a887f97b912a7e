//! Fit of the projectile's deceleration to the Allen/Poncelet law −dv/dt = αv² + βv + γ
//! (the paper's eq. 1), by linear least squares on (v², v, 1).

use serde::Serialize;

/// Fitted drag law and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DragFit {
    /// α (1/m): inertial drag coefficient.
    pub alpha_per_m: f64,
    /// β (1/s): viscous-like term.
    pub beta_per_s: f64,
    /// γ (m/s²): constant (static, depth-averaged) resistance.
    pub gamma_m_per_s2: f64,
    /// RMS residual over RMS deceleration (0 = perfect).
    pub relative_residual: f64,
    /// Samples used.
    pub samples: usize,
}

/// Fits `deceleration_m_per_s2` (positive = slowing down) against `speed_m_per_s`; `None` with
/// fewer than 4 samples or a singular system (e.g. constant speed).
pub fn fit(speed_m_per_s: &[f64], deceleration_m_per_s2: &[f64]) -> Option<DragFit> {
    let n = speed_m_per_s.len().min(deceleration_m_per_s2.len());
    if n < 4 {
        return None;
    }
    // Normal equations A^T A c = A^T y for rows (v², v, 1), v scaled by its maximum so the
    // system is well conditioned; unscaled at the end.
    let scale = speed_m_per_s.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    let mut ata = [[0.0; 3]; 3];
    let mut aty = [0.0; 3];
    for (v, y) in speed_m_per_s.iter().zip(deceleration_m_per_s2) {
        let u = v / scale;
        let row = [u * u, u, 1.0];
        for i in 0..3 {
            aty[i] += row[i] * y;
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
        }
    }
    let c = solve3(ata, aty)?;
    let (alpha, beta, gamma) = (c[0] / (scale * scale), c[1] / scale, c[2]);
    let (mut residual2, mut signal2) = (0.0, 0.0);
    for (v, y) in speed_m_per_s.iter().zip(deceleration_m_per_s2) {
        let e = y - (alpha * v * v + beta * v + gamma);
        residual2 += e * e;
        signal2 += y * y;
    }
    Some(DragFit {
        alpha_per_m: alpha,
        beta_per_s: beta,
        gamma_m_per_s2: gamma,
        relative_residual: (residual2 / signal2.max(f64::MIN_POSITIVE)).sqrt(),
        samples: n,
    })
}

/// Gaussian elimination with partial pivoting on a 3×3 system.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| a[row][k] * x[k]).sum();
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
        assert!(f.relative_residual < 1e-10);
    }

    #[test]
    fn constant_speed_is_singular() {
        assert!(fit(&[3.0; 10], &[1.0; 10]).is_none());
    }
}
