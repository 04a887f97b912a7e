//! What issue 37's stiff-limit study (docs/stiff-limit.md) says about a scene's contacts.
//!
//! The study stiffened every contact of the paper scene by f = 1 … 256 (`contact.stiffness_factor`)
//! on the preset pour and the diameter-spread pour, 3 mm at 5–65 m/s on 8 beds a rung, and read
//! each trajectory to a 20–30 ms cap. Its answer: with the paper's friction the depth has no
//! stiff limit up to f = 256 — it falls by 39–42 % from f = 1 to 4 (35–65 m/s), and from f = 16
//! on the projectile keeps sinking for tens of ms on most beds. So the error of a scene's depth
//! against the grains' answer is unknown and at least the f = 1 → 4 change. Of scenes with other
//! friction it says nothing.

use super::Scene;

/// The study's numbers that `plunge scene` quotes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StiffLimitStudy {
    /// The bed–bed (and projectile–bed) friction coefficient of every run.
    pub friction_coefficient: f64,
    /// The highest stiffness factor run.
    pub top_stiffness_factor: f64,
    /// The smallest relative drop of the mean max depth from f = 1 to f = 4 over 35–65 m/s on the
    /// preset pour (the CI-resolved change; 0.389 = 1 − 0.611 at 65 m/s).
    pub depth_drop_f1_to_f4: f64,
    /// Beds per rung.
    pub beds: usize,
}

/// docs/stiff-limit.md, "The preset pour".
pub const STIFF_LIMIT_STUDY: StiffLimitStudy =
    StiffLimitStudy { friction_coefficient: 0.1, top_stiffness_factor: 256.0, depth_drop_f1_to_f4: 0.389, beds: 8 };

/// What the study says of a scene's contacts.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StiffLimitAdvice {
    /// The paper's friction: the depth is the springs' answer at any f the study ran.
    NoLimitFound {
        /// The scene's stiffness factor.
        stiffness_factor: f64,
        /// The study.
        study: StiffLimitStudy,
    },
    /// Another friction: the study does not say.
    NotCovered {
        /// The scene's bed–bed friction coefficient.
        friction_coefficient: f64,
    },
}

/// The study's advice for `scene`.
pub fn advice(scene: &Scene) -> StiffLimitAdvice {
    let laws = &scene.contact.laws;
    let mu = STIFF_LIMIT_STUDY.friction_coefficient;
    if laws.bed_bed.friction_coefficient == mu && laws.projectile_bed.friction_coefficient == mu {
        StiffLimitAdvice::NoLimitFound { stiffness_factor: scene.contact.stiffness_factor, study: STIFF_LIMIT_STUDY }
    } else {
        StiffLimitAdvice::NotCovered { friction_coefficient: laws.bed_bed.friction_coefficient }
    }
}

impl StiffLimitAdvice {
    /// One line for `plunge scene`.
    pub fn line(&self) -> String {
        match self {
            StiffLimitAdvice::NoLimitFound { stiffness_factor, study } => format!(
                "stiff-limit study (docs/stiff-limit.md, {} beds a rung): at μ = {} the depth has no stiff limit up to f = {} — it falls ≥ {:.0} % from f = 1 to 4 and from f = 16 on the projectile keeps sinking for tens of ms; at this scene's f = {stiffness_factor} the depth is the springs' answer, its error against the grains' unknown",
                study.beds,
                study.friction_coefficient,
                study.top_stiffness_factor,
                100.0 * study.depth_drop_f1_to_f4
            ),
            StiffLimitAdvice::NotCovered { friction_coefficient } => format!(
                "stiff-limit study (docs/stiff-limit.md): it ran μ = {} only; of this scene's μ = {friction_coefficient} it says nothing",
                STIFF_LIMIT_STUDY.friction_coefficient
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_friction_is_covered_and_another_is_not() {
        let paper = Scene::preset("paper").expect("paper");
        assert!(matches!(advice(&paper), StiffLimitAdvice::NoLimitFound { stiffness_factor, .. } if stiffness_factor == 1.0));
        assert!(advice(&paper).line().contains("no stiff limit up to f = 256"));
        let rough = Scene::from_toml("[contact.bed_bed]\nfriction_coefficient = 0.5\n", "test").expect("scene");
        assert_eq!(advice(&rough), StiffLimitAdvice::NotCovered { friction_coefficient: 0.5 });
    }
}
