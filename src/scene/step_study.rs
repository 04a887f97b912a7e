//! What issue 28's step study (BENCHMARKS.md, "The step study") says about a scene's step.
//!
//! The study impacted beds of the paper preset (its discs, contacts, model, box, gravity and
//! pour) with the 2, 3 and 4 mm projectiles of the paper's density at 5, 20, 35 and 65 m/s, at
//! the paper's dt and at coarser steps N = t_c,min/dt, and compared the ensemble-mean max depths
//! pair by pair (the same bed, the same launch). Its answer holds for scenes like those runs;
//! of any other scene it says nothing.

use super::Scene;

/// The study's answer for the scenes it covers.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepStudy {
    /// The coarsest step N = t_c,min/dt whose max-depth bias (of the runs that arrested) the
    /// study showed inside ±1 % of the paper's dt in every resolved cell (size × speed), with
    /// 95 % confidence (dimensionless).
    pub supported_steps_per_contact: f64,
    /// Beds the study ran at that step.
    pub beds: usize,
    /// The projectile diameters it ran (m).
    pub projectile_diameters_m: [f64; 3],
    /// The impact speeds it ran (m/s).
    pub impact_speeds_m_per_s: [f64; 4],
    /// The cell no step resolved: its paired CI at every N spans more than ±1 %.
    pub unresolved: Option<UnresolvedCell>,
}

/// A cell of the study whose bias no step resolved.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct UnresolvedCell {
    /// Projectile diameter (m).
    pub projectile_diameter_m: f64,
    /// Impact speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// Its bias at the supported step (relative) …
    pub bias: f64,
    /// … and the 95 % CI half-width of that bias (relative).
    pub ci95_half_width: f64,
}

/// BENCHMARKS.md, "The step study": its table of cells and its commands.
pub const STEP_STUDY: StepStudy = StepStudy {
    supported_steps_per_contact: 100.0,
    beds: 147,
    projectile_diameters_m: [0.002, 0.003, 0.004],
    impact_speeds_m_per_s: [5.0, 20.0, 35.0, 65.0],
    unresolved: Some(UnresolvedCell { projectile_diameter_m: 0.002, impact_speed_m_per_s: 5.0, bias: 0.0048, ci95_half_width: 0.0073 }),
};

/// The entry of `values` (ascending) nearest to `x`.
fn nearest(values: &[f64], x: f64) -> f64 {
    values.iter().copied().min_by(|a, b| (a - x).abs().total_cmp(&(b - x).abs())).expect("the study ran some values")
}

/// How a scene's step stands against the study.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepAdvice {
    /// A scene like the study's runs: its step against the one the study supports.
    Covered {
        /// The study's answer.
        study: StepStudy,
        /// The scene's N = t_c,min/dt.
        scene_steps_per_contact: f64,
        /// Whether the scene's step is at most as coarse as the supported one.
        supported: bool,
        /// Whether the scene's projectile and speed are nearest the cell no step resolved.
        in_unresolved_cell: bool,
    },
    /// A scene the study did not run: the scene keys in which it differs from the study's runs.
    NotCovered {
        /// Scene-file keys (tables) that differ.
        differs_in: Vec<&'static str>,
    },
}

/// What the study says about `scene`'s step.
pub fn advice(scene: &Scene) -> StepAdvice {
    let paper = Scene::preset("paper").expect("the paper preset is valid");
    let p = &scene.projectile;
    let inside = |x: f64, values: &[f64]| (values[0] * (1.0 - 1e-9)..=values[values.len() - 1] * (1.0 + 1e-9)).contains(&x);
    let checks = [
        ("bed", scene.bed == paper.bed),
        ("contact", scene.contact == paper.contact),
        ("model", scene.options == paper.options),
        ("box", scene.container == paper.container),
        ("gravity", scene.gravity_m_per_s2 == paper.gravity_m_per_s2),
        ("thickness_m", scene.thickness_m == paper.thickness_m),
        ("settle", scene.settle == paper.settle),
        ("stop", scene.stop == paper.stop),
        ("sleep", !scene.sleep.enabled),
        ("projectile.density_kg_per_m3", p.density_kg_per_m3 == paper.projectile.density_kg_per_m3),
        ("projectile.impact_angle_rad", p.impact_angle_rad == 0.0),
        ("projectile.diameter_m", inside(2.0 * p.radius_m, &STEP_STUDY.projectile_diameters_m)),
        ("projectile.impact_speed_m_per_s", inside(p.impact_speed_m_per_s, &STEP_STUDY.impact_speeds_m_per_s)),
    ];
    let differs_in: Vec<&'static str> = checks.iter().filter(|(_, same)| !same).map(|(key, _)| *key).collect();
    if !differs_in.is_empty() {
        return StepAdvice::NotCovered { differs_in };
    }
    let n = scene.time.steps_per_contact;
    let cell = (nearest(&STEP_STUDY.projectile_diameters_m, 2.0 * p.radius_m), nearest(&STEP_STUDY.impact_speeds_m_per_s, p.impact_speed_m_per_s));
    StepAdvice::Covered {
        study: STEP_STUDY,
        scene_steps_per_contact: n,
        supported: n >= STEP_STUDY.supported_steps_per_contact * (1.0 - 1e-9),
        in_unresolved_cell: STEP_STUDY.unresolved.is_some_and(|u| (u.projectile_diameter_m, u.impact_speed_m_per_s) == cell),
    }
}

impl StepStudy {
    /// What it ran, in words.
    fn runs(&self) -> String {
        format!(
            "the paper's bed and contacts, {}–{} mm at {}–{} m/s",
            self.projectile_diameters_m[0] * 1e3,
            self.projectile_diameters_m[2] * 1e3,
            self.impact_speeds_m_per_s[0],
            self.impact_speeds_m_per_s[3]
        )
    }
}

impl StepAdvice {
    /// One line for `plunge scene`.
    pub fn line(&self) -> String {
        match self {
            StepAdvice::Covered { study, scene_steps_per_contact: n, supported, in_unresolved_cell } => {
                let verdict = match (supported, in_unresolved_cell, &study.unresolved) {
                    (_, true, Some(u)) => format!(
                        "nearest the cell no step resolved ({} mm at {} m/s: {:+.2} % ± {:.2} % at N = {}), so it may be off by more than 1 % at any N",
                        u.projectile_diameter_m * 1e3,
                        u.impact_speed_m_per_s,
                        u.bias * 100.0,
                        u.ci95_half_width * 100.0,
                        study.supported_steps_per_contact
                    ),
                    (true, _, _) => "inside what it supports".to_string(),
                    (false, _, _) => "coarser than it supports: depths may be off by more than 1 %".to_string(),
                };
                let cells = if study.unresolved.is_some() { "every resolved cell" } else { "every cell" };
                format!(
                    "step study (BENCHMARKS.md): for {}, N ≥ {} kept the max-depth bias of arrested runs inside ±1 % of the paper's dt in {cells} (95 % CI, {} beds); this scene's N = {n:.1}: {verdict}",
                    study.runs(),
                    study.supported_steps_per_contact,
                    study.beds
                )
            }
            StepAdvice::NotCovered { differs_in } => format!(
                "step study (BENCHMARKS.md): this scene differs from its runs ({}) in {}: it does not say which step this scene can afford",
                STEP_STUDY.runs(),
                differs_in.join(", ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(extra: &str) -> Scene {
        Scene::from_toml(&format!("preset = \"paper\"\n{extra}"), "test").expect("valid scene")
    }

    #[test]
    fn the_papers_scene_at_a_step_the_study_supports_is_covered_and_supported() {
        let n = STEP_STUDY.supported_steps_per_contact;
        for (extra, supported) in [("", true), (&*format!("[time]\nsteps_per_contact = {n}\n"), true), (&*format!("[time]\nsteps_per_contact = {}\n", n / 2.0), false)] {
            match advice(&scene(extra)) {
                StepAdvice::Covered { supported: s, .. } => assert_eq!(s, supported, "{extra}"),
                other => panic!("{extra}: {other:?}"),
            }
        }
        assert!(advice(&scene(&format!("[time]\nsteps_per_contact = {}\n", n / 2.0))).line().contains("coarser than it supports"));
    }

    #[test]
    fn a_scene_the_study_did_not_run_is_named_by_what_differs() {
        let cases = [
            ("[projectile]\ndiameter_m = 0.005\n", vec!["projectile.diameter_m"]),
            ("[projectile]\nimpact_speed_m_per_s = 80\n", vec!["projectile.impact_speed_m_per_s"]),
            // A stiffer contact also shortens t_c, so the automatic settling step too.
            ("[contact.bed_bed]\nnormal_stiffness_n_per_m = 5000\n", vec!["contact", "settle"]),
            ("[bed]\ncount = 60\n", vec!["bed"]),
            ("[settle]\nprotocol = \"lattice_drop\"\n", vec!["settle"]),
        ];
        for (extra, keys) in cases {
            assert_eq!(advice(&scene(extra)), StepAdvice::NotCovered { differs_in: keys }, "{extra}");
        }
    }

    #[test]
    fn a_scene_nearest_the_unresolved_cell_is_told_so() {
        let at = |d: f64, v: f64| advice(&scene(&format!("[projectile]\ndiameter_m = {d}\nimpact_speed_m_per_s = {v}\n")));
        let flagged = |a: &StepAdvice| matches!(a, StepAdvice::Covered { in_unresolved_cell: true, .. });
        for &d in &STEP_STUDY.projectile_diameters_m {
            for &v in &STEP_STUDY.impact_speeds_m_per_s {
                let unresolved = STEP_STUDY.unresolved.is_some_and(|u| (u.projectile_diameter_m, u.impact_speed_m_per_s) == (d, v));
                assert_eq!(flagged(&at(d, v)), unresolved, "{d} m at {v} m/s");
                assert_eq!(at(d, v).line().contains("no step resolved"), unresolved);
            }
        }
        if let Some(u) = STEP_STUDY.unresolved {
            // Nearest the cell, not only at it.
            assert!(flagged(&at(u.projectile_diameter_m * 1.1, u.impact_speed_m_per_s * 1.2)));
        }
    }
}
