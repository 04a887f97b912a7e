//! File names of recordings, one scheme for `plunge run` and `plunge sweep`.

/// The recording of an impact: `run-seed<N>[-D<d>mm][-rho<ρ>]-v<v>mps.mcap`, the projectile's
/// diameter (mm) and density (kg/m³) named only where a sweep varies them.
pub fn impact_file_name(seed: u64, diameter_m: Option<f64>, density_kg_per_m3: Option<f64>, speed_m_per_s: f64) -> String {
    let mut name = format!("run-seed{seed}");
    if let Some(d) = diameter_m {
        name += &format!("-D{}mm", d * 1e3);
    }
    if let Some(rho) = density_kg_per_m3 {
        name += &format!("-rho{rho}");
    }
    name + &format!("-v{speed_m_per_s}mps.mcap")
}

/// The recording of a prepared bed: `bed-seed<N>.mcap`.
pub fn bed_file_name(seed: u64) -> String {
    format!("bed-seed{seed}.mcap")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_what_varies() {
        assert_eq!(impact_file_name(1, None, None, 35.0), "run-seed1-v35mps.mcap");
        assert_eq!(impact_file_name(2, Some(0.004), Some(2500.0), 5.0), "run-seed2-D4mm-rho2500-v5mps.mcap");
        assert_eq!(bed_file_name(3), "bed-seed3.mcap");
    }
}
