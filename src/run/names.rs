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

/// The folder of a sweep's `[vary]` combination: `key=value` per key, joined by `,`
/// (`contact.stiffness_factor=16,settle.protocol=pour`), characters a file name should not
/// hold replaced by `_`.
pub fn combination_folder_name(combination: &[crate::scene::settings::Setting]) -> String {
    let part = |s: &crate::scene::settings::Setting| {
        let value = match &s.value {
            toml::Value::String(text) => text.clone(),
            other => other.to_string(),
        };
        let safe = |c: char| if c.is_ascii_alphanumeric() || "._+-".contains(c) { c } else { '_' };
        format!("{}={}", s.key, value.chars().map(safe).collect::<String>())
    };
    combination.iter().map(part).collect::<Vec<_>>().join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_what_varies() {
        assert_eq!(impact_file_name(1, None, None, 35.0), "run-seed1-v35mps.mcap");
        assert_eq!(impact_file_name(2, Some(0.004), Some(2500.0), 5.0), "run-seed2-D4mm-rho2500-v5mps.mcap");
        assert_eq!(bed_file_name(3), "bed-seed3.mcap");
        let setting = |k: &str, v: toml::Value| crate::scene::settings::Setting::new(k, v).unwrap();
        let combination = [setting("contact.stiffness_factor", toml::Value::Integer(16)), setting("settle.protocol", "lattice drop".into())];
        assert_eq!(combination_folder_name(&combination), "contact.stiffness_factor=16,settle.protocol=lattice_drop");
    }
}
