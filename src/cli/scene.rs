//! `plunge scene`: the validated scene, derived quantities and overlap advice.

use super::scene_args::SceneArgs;

/// Print the validated scene.
#[derive(clap::Args, Debug)]
pub struct SceneCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Overlap advice for one impact speed.
#[derive(serde::Serialize)]
struct OverlapAdvice {
    impact_speed_m_per_s: f64,
    /// v0·√(m_eff/k_n) of the projectile–bed contact (m).
    expected_overlap_m: f64,
    /// The same over the bed grain radius.
    expected_overlap_over_grain_radius: f64,
    /// k_n that keeps the expected overlap at 10 % of a grain radius (N/m).
    stiffness_for_10_percent_n_per_m: f64,
}

impl SceneCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        let d = &scene.derived.projectile_bed;
        let v = scene.projectile.impact_speed_m_per_s;
        let overlap = d.impact_overlap_m(v);
        let r = scene.bed.radius_m;
        let target = 0.1 * r;
        let advice = OverlapAdvice {
            impact_speed_m_per_s: v,
            expected_overlap_m: overlap,
            expected_overlap_over_grain_radius: overlap / r,
            stiffness_for_10_percent_n_per_m: d.effective_mass_kg * (v / target).powi(2),
        };
        let step_advice = plunge::scene::step_study::advice(&scene);
        let stiff_advice = plunge::scene::stiff_limit::advice(&scene);
        if self.json {
            let out = serde_json::json!({ "scene": scene, "overlap_advice": advice, "step_study": step_advice, "stiff_limit_study": stiff_advice });
            plunge_format::stdoutln!("{}", serde_json::to_string_pretty(&out)?);
            return Ok(());
        }
        plunge_format::stdoutln!("preset {}  seed {}", scene.preset, scene.seed);
        plunge_format::stdoutln!(
            "bed: {} discs, d = {} m, ρ = {} kg/m³, m = {:.4e} kg (thickness {} m)",
            scene.bed.count,
            2.0 * r,
            scene.bed.density_kg_per_m3,
            scene.bed.mass_kg,
            scene.thickness_m
        );
        plunge_format::stdoutln!(
            "projectile: d = {} m, ρ = {} kg/m³, m = {:.4e} kg, {} m/s at x = {} m",
            2.0 * scene.projectile.radius_m,
            scene.projectile.density_kg_per_m3,
            scene.projectile.mass_kg,
            v,
            scene.projectile.impact_x_m
        );
        let walls: Vec<&str> = scene.container.walls.iter().map(|w| w.name()).collect();
        let g = scene.gravity_m_per_s2;
        plunge_format::stdoutln!(
            "box: {} m wide, {} m high, walls {}; gravity ({}, {}) m/s²",
            scene.container.width_m,
            scene.container.height_m,
            walls.join(", "),
            g.x,
            g.y
        );
        plunge_format::stdoutln!("{:<16} {:>12} {:>14} {:>12} {:>8}", "contact", "k_n_N/m", "c_n_N·s/m", "k_t_N/m", "mu");
        let laws = &scene.contact.laws;
        for (name, law) in [("bed_bed", &laws.bed_bed), ("projectile_bed", &laws.projectile_bed), ("wall", &laws.wall)] {
            plunge_format::stdoutln!(
                "{:<16} {:>12.6e} {:>14.6e} {:>12.6e} {:>8}",
                name, law.normal_stiffness_n_per_m, law.normal_damping_n_s_per_m, law.tangential_stiffness_n_per_m, law.friction_coefficient
            );
        }
        if let serde_json::Value::Object(options) = serde_json::to_value(scene.options)? {
            let options: Vec<String> = options.iter().map(|(k, v)| format!("{k} = {}", v.as_str().map_or(v.to_string(), str::to_string))).collect();
            plunge_format::stdoutln!("model: {}", options.join(", "));
        }
        plunge_format::stdoutln!(
            "{:<16} {:>12} {:>12} {:>8} {:>12} {:>12} {:>8} {:>12}",
            "pair", "m_eff_kg", "omega0_rad/s", "zeta", "t_c_s", "duration_s", "e", "dt_crit_s"
        );
        for (name, p) in scene.derived.named() {
            plunge_format::stdoutln!(
                "{:<16} {:>12.4e} {:>12.4e} {:>8.4} {:>12.4e} {:>12.4e} {:>8.4} {:>12.4e}",
                name,
                p.effective_mass_kg,
                p.natural_frequency_rad_per_s,
                p.damping_ratio,
                p.contact_time_s,
                p.contact_duration_s,
                p.restitution,
                p.critical_dt_s
            );
        }
        plunge_format::stdoutln!("{}", super::scene_args::step_line("impact step", &scene.time));
        plunge_format::stdoutln!("{}", step_advice.line());
        plunge_format::stdoutln!("{}", super::scene_args::step_line("settle step", &scene.settle.step));
        plunge_format::stdoutln!(
            "expected projectile–bed overlap at {v} m/s: {:.4e} m = {:.2} grain radii; k_n for 10 % of a radius: {:.4e} N/m ({:.0}× the scene's)",
            advice.expected_overlap_m,
            advice.expected_overlap_over_grain_radius,
            advice.stiffness_for_10_percent_n_per_m,
            advice.stiffness_for_10_percent_n_per_m / scene.contact.laws.projectile_bed.normal_stiffness_n_per_m
        );
        plunge_format::stdoutln!("{}", stiff_advice.line());
        Ok(())
    }
}
