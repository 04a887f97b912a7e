//! Per-run statistics of an impact, from its recording alone.

pub mod crater;
pub mod drag;
pub mod samples;
pub mod structure;
pub mod surface;

use serde::Serialize;

use plunge_format::recording::{Recording, RecordingError};
use plunge_format::descent::{DescentParams, FirstDescent, ProjectileProbe, StopReason, StopRule};
use drag::DragFit;
use surface::SurfaceDefinition;

/// What one impact recording says (SI; fractions of the launch kinetic energy).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunStats {
    /// The recording.
    pub file: String,
    /// Launch speed v0 (m/s).
    pub impact_speed_m_per_s: f64,
    /// Projectile diameter D (m).
    pub projectile_diameter_m: f64,
    /// Projectile density (kg/m³).
    pub projectile_density_kg_per_m3: f64,
    /// Bed seed (the scene's; a CSV bed has none of its own, see `bed`).
    pub seed: u64,
    /// The bed's identity: its content hash at launch (`run.bed_content_sha256`), or `seed N`
    /// for recordings made before it was recorded. Two runs on one bed share it, whatever
    /// their seeds say (CSV beds carry the scene's seed); the bootstrap resamples beds by it.
    pub bed: String,
    /// Bed grain diameter d (m).
    pub grain_diameter_m: f64,
    /// Surface height y_s the depth is measured from (m).
    pub surface_height_m: f64,
    /// Deepest point of the run (m): of the first descent under stop rule `first_descent`,
    /// of the whole motion under rule `rest` (the recording's rule, or the one it is judged by).
    pub max_depth_m: f64,
    /// The same in grain diameters.
    pub max_depth_over_grain_diameter: f64,
    /// When it was reached (s).
    pub time_of_max_depth_s: f64,
    /// Deepest point of the first descent (m): the impact's penetration before any slow
    /// sinking that follows (= `max_depth_m` under rule `first_descent`).
    pub first_descent_max_depth_m: f64,
    /// The stop rule the run was judged by.
    pub stop_rule: StopRule,
    /// The projectile's upward speed when it was found rebounding (m/s; stop reason `rebounded`).
    pub exit_speed_m_per_s: Option<f64>,
    /// First contact with the bed (s).
    pub first_contact_s: Option<f64>,
    /// Depth at the last sample: at the time cap for a run that was not arrested (m).
    pub final_depth_m: f64,
    /// Time of the last sample (s).
    pub final_time_s: f64,
    /// Why the run stopped (from the recording's `outcome`, else from the samples).
    pub stop_reason: StopReason,
    /// Largest upward acceleration of the projectile (m/s²).
    pub peak_deceleration_m_per_s2: f64,
    /// Width of the crater in the final surface of the bed (grains connected to the floor,
    /// not ejecta in flight), where it lies half a grain diameter or more below the initial
    /// surface (m).
    pub crater_width_m: f64,
    /// Launch kinetic energy ½ m v0² (J).
    pub launch_energy_j: f64,
    /// Fraction dissipated by normal dashpots.
    pub energy_to_normal_damping: f64,
    /// Fraction dissipated by friction.
    pub energy_to_friction: f64,
    /// Fraction left as motion and elastic energy in the bed at the end.
    pub energy_left_in_bed: f64,
    /// |energy-balance error| at the end / launch energy.
    pub energy_balance_error: f64,
    /// |change of the work balance| (half-step kinetic energy less the works the integrator
    /// applied: docs/physics.md, "The booked works") over the run / launch energy: round-off whatever the
    /// step (`None` for recordings made before the works were booked).
    pub work_balance_error: Option<f64>,
    /// What the contacts took from the discrete system (their booked work less the change of
    /// the energy their springs hold) minus what their laws dissipated (dashpots, sliding,
    /// less the lever-arm work), over the run / launch energy: the integration's error of the
    /// contacts, positive when the integration dissipates (`None` before the works were booked).
    pub contact_integration_error: Option<f64>,
    /// Largest overlap / smaller radius over the run, δ/r (the table's `overlap`; not eq. 1's α).
    pub max_overlap_ratio: f64,
    /// α above the scene's validity threshold.
    pub overlap_beyond_validity: bool,
    /// Froude number Fr = v0² / (g D).
    pub froude_number: f64,
    /// M′ = t_c v0 / d: grain diameters travelled during one contact time.
    pub contact_number: f64,
    /// Allen/Poncelet fit of the first descent.
    pub drag: Option<DragFit>,
}

/// The rest speed of recordings made before `stop.rest_speed_m_per_s` was recorded (the
/// preset's; m/s).
pub const DEFAULT_REST_SPEED_M_PER_S: f64 = 1.0e-3;
/// The rest window of recordings made before `stop.rest_window_s` was recorded (s).
pub const DEFAULT_REST_WINDOW_S: f64 = 1.0e-3;

/// A stop rule to judge recordings by instead of the one they were run with
/// (`plunge-stats --stop-rule`): the verdict and the depths are the rule's, replayed on the
/// samples; a run the recording ends before the rule decides is `not_arrested` (its depth a
/// lower bound). The final depth and the energy partition stay those of the recording's end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rejudge {
    /// The rule.
    pub rule: StopRule,
    /// Its rest speed (m/s), if not the recording's own.
    pub rest_speed_m_per_s: Option<f64>,
    /// Its rest window (s), if not the recording's own.
    pub rest_window_s: Option<f64>,
}

/// The scene and run parameters an analysis needs, from the metadata.
struct RunParams {
    speed: f64,
    diameter: f64,
    density: f64,
    mass: f64,
    seed: u64,
    bed: String,
    grain_diameter: f64,
    width: f64,
    gravity: f64,
    contact_time: f64,
    surface: f64,
    impact_x: f64,
    descent: DescentParams,
    overlap_threshold: f64,
    outcome: Option<StopReason>,
}

fn params(rec: &Recording) -> Result<RunParams, RecordingError> {
    let metadata = rec.metadata()?;
    let path = rec.path();
    match metadata.get("run").and_then(|m| m.get("kind")).map(String::as_str) {
        Some("impact") => {}
        Some(kind) => return Err(RecordingError::Missing { path: path.into(), what: format!("not an impact recording (run.kind = {kind})") }),
        None => return Err(RecordingError::Missing { path: path.into(), what: "not a plunge impact recording (no run.kind metadata)".into() }),
    }
    let n = |record: &str, key: &str| Recording::metadata_number(&metadata, path, record, key);
    // Stop-rule keys recorded since the rule `rest` exists; older recordings stopped by the first descent.
    let rule = match metadata.get("scene").and_then(|m| m.get("stop.rule")) {
        None => StopRule::FirstDescent,
        Some(name) => StopRule::parse(name).ok_or_else(|| RecordingError::Missing {
            path: path.into(),
            what: format!("a known stop rule: metadata scene.stop.rule = {name:?} is neither first_descent nor rest"),
        })?,
    };
    let or_default = |key: &str, default: f64| if metadata.get("scene").is_some_and(|m| m.contains_key(key)) { n("scene", key) } else { Ok(default) };
    let gravity: Vec<f64> = metadata
        .get("scene")
        .and_then(|m| m.get("gravity_m_per_s2"))
        .and_then(|g| serde_json::from_str(g).ok())
        .ok_or_else(|| RecordingError::Missing { path: path.into(), what: "metadata scene.gravity_m_per_s2".into() })?;
    let contact_time = ["bed_bed", "projectile_bed", "bed_wall", "projectile_wall"]
        .iter()
        .filter_map(|p| n("scene", &format!("derived.{p}.contact_time_s")).ok())
        .fold(f64::INFINITY, f64::min);
    Ok(RunParams {
        speed: n("scene", "projectile.impact_speed_m_per_s")?,
        diameter: 2.0 * n("scene", "projectile.radius_m")?,
        density: n("scene", "projectile.density_kg_per_m3")?,
        mass: n("scene", "projectile.mass_kg")?,
        seed: n("scene", "seed")? as u64,
        bed: match metadata.get("run").and_then(|r| r.get(plunge_schemas::metadata::BED_CONTENT_SHA256)) {
            Some(hash) => hash.clone(),
            None => format!("seed {}", n("scene", "seed")?),
        },
        grain_diameter: 2.0 * n("scene", "bed.radius_m")?,
        width: n("scene", "box.width_m")?,
        gravity: gravity.iter().map(|g| g * g).sum::<f64>().sqrt(),
        contact_time,
        surface: n("run", "surface_height_m")?,
        impact_x: n("scene", "projectile.impact_x_m")?,
        descent: DescentParams {
            impact_speed_m_per_s: n("scene", "projectile.impact_speed_m_per_s")?,
            arrest_velocity_fraction: n("scene", "stop.arrest_velocity_fraction")?,
            arrest_window_s: n("scene", "stop.arrest_window_s")?,
            time_cap_s: n("scene", "stop.time_cap_s")?,
            rule,
            rest_speed_m_per_s: or_default("stop.rest_speed_m_per_s", DEFAULT_REST_SPEED_M_PER_S)?,
            rest_window_s: or_default("stop.rest_window_s", DEFAULT_REST_WINDOW_S)?,
            gravity_m_per_s2: gravity.iter().map(|g| g * g).sum::<f64>().sqrt(),
            grain_diameter_m: 2.0 * n("scene", "bed.radius_m")?,
        },
        overlap_threshold: n("scene", "stop.overlap_warning_ratio")?,
        outcome: metadata.get("outcome").and_then(|m| m.get("stop_reason")).and_then(|s| StopReason::parse(s)),
    })
}

/// The half-step kinetic energy (with what sleeping took) less the booked works of an energy
/// sample, `None` for a recording made before the works were booked (J).
fn work_balance(e: &samples::EnergySample) -> Option<f64> {
    let (contact, gravity, half_kick) = (e.contact_work_j?, e.gravity_work_j?, e.half_kick_j?);
    Some(e.kinetic_j + e.rotational_j + half_kick + e.slept_j - contact - gravity)
}

/// Analyses the impact recorded in `rec`, reading only the channels it needs.
pub fn analyse(rec: &Recording) -> Result<RunStats, RecordingError> {
    analyse_in_full(rec).map(|a| a.stats)
}

/// An analysis with the samples it read and the descent samples of its drag fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The statistics.
    pub stats: RunStats,
    /// Every projectile sample, in time order.
    pub projectile: Vec<samples::ProjectileSample>,
    /// Every energy sample, in time order.
    pub energy: Vec<samples::EnergySample>,
    /// The samples of the first descent that the drag law is fitted to: (speed (m/s),
    /// deceleration −dv/dt (m/s²)).
    pub drag_samples: Vec<(f64, f64)>,
}

/// [`analyse`], keeping what it read (for per-run plots).
pub fn analyse_in_full(rec: &Recording) -> Result<Analysis, RecordingError> {
    analyse_in_full_with(rec, SurfaceDefinition::default(), None)
}

/// [`analyse_in_full`] with depths measured from the surface of `surface` (the samples it
/// returns carry those depths too), judged by the recording's stop rule or by `rejudge`.
pub fn analyse_in_full_with(rec: &Recording, surface: SurfaceDefinition, rejudge: Option<Rejudge>) -> Result<Analysis, RecordingError> {
    let mut p = params(rec)?;
    if let Some(r) = rejudge {
        p.descent.rule = r.rule;
        p.descent.rest_speed_m_per_s = r.rest_speed_m_per_s.unwrap_or(p.descent.rest_speed_m_per_s);
        p.descent.rest_window_s = r.rest_window_s.unwrap_or(p.descent.rest_window_s);
    }
    let mut proj = samples::projectile_samples(rec)?;
    let energy = samples::energy_samples(rec)?;
    let missing = |what: &str| RecordingError::Missing { path: rec.path().into(), what: what.into() };
    let (f0, f1) = samples::first_and_last_frames(rec)?;
    if surface == SurfaceDefinition::HighestTop {
        // The projectile is the last disc of an impact recording's frames.
        let projectile = f0.x_m.len().checked_sub(1);
        let top = surface::highest_top_m(&f0.x_m, &f0.y_m, &f0.radius_m, p.impact_x, |i| Some(i) != projectile)
            .ok_or_else(|| missing("no bed disc within ±5 mm of the impact point on the first frame (surface = highest-top)"))?;
        let shift = top - p.surface;
        proj.iter_mut().for_each(|s| s.depth_m += shift);
        p.surface = top;
    }
    let (first, last) = (proj.first().ok_or_else(|| missing("no /projectile/state"))?, proj.last().ok_or_else(|| missing("no /projectile/state"))?);
    let (e0, e1) = (energy.first().ok_or_else(|| missing("no /energy"))?, energy.last().ok_or_else(|| missing("no /energy"))?);

    let radius = 0.5 * p.diameter;
    let mut descent = FirstDescent::new(p.descent);
    let mut replayed = None;
    let mut peak = 0.0f64;
    let (mut speeds, mut decelerations) = (Vec::new(), Vec::new());
    for s in &proj {
        let t = s.time_s - first.time_s;
        let deceleration = s.force_y_n / p.mass - p.gravity;
        peak = peak.max(deceleration);
        let reason = descent.observe(ProjectileProbe {
            time_s: t,
            depth_m: s.depth_m,
            vx_m_per_s: s.vx_m_per_s,
            vy_m_per_s: s.vy_m_per_s,
            lowest_point_m: s.y_m - radius,
            touching: s.contact_count > 0,
        });
        if descent.first_contact_s.is_some() && !descent.is_over() && s.vy_m_per_s < 0.0 {
            speeds.push(-s.vy_m_per_s);
            decelerations.push(deceleration);
        }
        if replayed.is_none() {
            replayed = reason;
            if replayed.is_some() && rejudge.is_some() {
                break;
            }
        }
    }
    let stop_reason = match rejudge {
        // The recording ended before the rule decided: the cap, the floor, a signal or
        // another rule stopped it, so its maximum is at most a lower bound.
        Some(_) => replayed.unwrap_or(match p.outcome {
            Some(StopReason::BottomedOut) => StopReason::BottomedOut,
            Some(StopReason::Interrupted) => StopReason::Interrupted,
            _ => StopReason::NotArrested,
        }),
        None => p.outcome.or(replayed).unwrap_or(StopReason::NotArrested),
    };

    let column = p.grain_diameter;
    // The projectile is the last disc of an impact recording's frames. On the last frame the
    // surface is that of the bed: grains connected to the floor through grains within a tenth
    // of a diameter of touching; ejecta still in flight are not surface.
    let projectile = f0.x_m.len().checked_sub(1);
    let initial = crater::surface_profile(&f0.x_m, &f0.y_m, &f0.radius_m, p.width, column, |i| Some(i) != projectile);
    let projectile = f1.x_m.len().checked_sub(1);
    let bed = crater::grounded(&f1.x_m, &f1.y_m, &f1.radius_m, 0.1 * column, |i| Some(i) != projectile);
    let final_surface = crater::surface_profile(&f1.x_m, &f1.y_m, &f1.radius_m, p.width, column, |i| bed[i]);
    let crater_width_m = crater::crater_width_m(&initial, &final_surface, p.impact_x, column, 0.5 * column);

    let launch = 0.5 * p.mass * p.speed * p.speed;
    let active = |e: &samples::EnergySample| e.kinetic_j + e.rotational_j + e.elastic_j;
    // The projectile's own energy at the end, translation and spin (a disc: I = m r²/2).
    let projectile_end = 0.5 * p.mass * (last.vx_m_per_s.powi(2) + last.vy_m_per_s.powi(2))
        + 0.25 * p.mass * radius * radius * last.omega_rad_per_s.powi(2);
    let max_overlap_ratio = energy.iter().map(|e| e.max_overlap_ratio).fold(0.0, f64::max);
    let stats = RunStats {
        file: rec.path().into(),
        impact_speed_m_per_s: p.speed,
        projectile_diameter_m: p.diameter,
        projectile_density_kg_per_m3: p.density,
        seed: p.seed,
        bed: p.bed.clone(),
        grain_diameter_m: p.grain_diameter,
        surface_height_m: p.surface,
        max_depth_m: descent.max_depth.0,
        max_depth_over_grain_diameter: descent.max_depth.0 / p.grain_diameter,
        time_of_max_depth_s: descent.max_depth.1,
        first_descent_max_depth_m: descent.first_descent_max_depth.0,
        stop_rule: p.descent.rule,
        exit_speed_m_per_s: descent.exit_speed_m_per_s,
        first_contact_s: descent.first_contact_s,
        final_depth_m: last.depth_m,
        final_time_s: last.time_s - first.time_s,
        stop_reason,
        peak_deceleration_m_per_s2: peak,
        crater_width_m,
        launch_energy_j: launch,
        energy_to_normal_damping: (e1.dissipated_normal_j - e0.dissipated_normal_j) / launch,
        energy_to_friction: (e1.dissipated_friction_j - e0.dissipated_friction_j) / launch,
        energy_left_in_bed: (active(e1) - projectile_end - (active(e0) - launch)) / launch,
        energy_balance_error: (e1.balance_error_j - e0.balance_error_j).abs() / launch,
        work_balance_error: work_balance(e1).zip(work_balance(e0)).map(|(b1, b0)| (b1 - b0).abs() / launch),
        contact_integration_error: e1.contact_work_j.zip(e0.contact_work_j).map(|(w1, w0)| {
            let taken = -(w1 - w0) - (e1.elastic_j - e0.elastic_j);
            let dissipated = (e1.dissipated_normal_j - e0.dissipated_normal_j) + (e1.dissipated_friction_j - e0.dissipated_friction_j)
                - (e1.lever_arm_work_j - e0.lever_arm_work_j);
            (taken - dissipated) / launch
        }),
        max_overlap_ratio,
        overlap_beyond_validity: max_overlap_ratio > p.overlap_threshold,
        froude_number: p.speed * p.speed / (p.gravity * p.diameter),
        contact_number: p.contact_time * p.speed / p.grain_diameter,
        drag: drag::fit(&speeds, &decelerations),
    };
    Ok(Analysis { stats, projectile: proj, energy, drag_samples: speeds.into_iter().zip(decelerations).collect() })
}

impl RunStats {
    /// A readable multi-line report.
    pub fn report(&self) -> String {
        let mut out = String::new();
        let mut line = |label: &str, value: String| out.push_str(&format!("{label:<22}{value}\n"));
        line("impact speed", format!("{} m/s (D = {} mm, seed {})", self.impact_speed_m_per_s, self.projectile_diameter_m * 1e3, self.seed));
        line(
            "max depth",
            format!(
                "{:.3} mm = {:.2} d (grain) = {:.2} D (projectile) at {:.4} ms",
                self.max_depth_m * 1e3,
                self.max_depth_over_grain_diameter,
                self.max_depth_m / self.projectile_diameter_m,
                self.time_of_max_depth_s * 1e3
            ),
        );
        if self.stop_rule == StopRule::Rest {
            line("first descent", format!("{:.3} mm (its deepest point)", self.first_descent_max_depth_m * 1e3));
        }
        line("final depth", format!("{:.3} mm at {:.4} ms", self.final_depth_m * 1e3, self.final_time_s * 1e3));
        line(
            "stop",
            match self.exit_speed_m_per_s {
                Some(v) => format!("{} at {v:.3} m/s", self.stop_reason.label()),
                None => self.stop_reason.label().to_string(),
            },
        );
        line("peak deceleration", format!("{:.4e} m/s²", self.peak_deceleration_m_per_s2));
        line("crater width", format!("{:.2} mm", self.crater_width_m * 1e3));
        line(
            "energy",
            format!(
                "{:.1} % dashpots, {:.1} % friction, {:.1} % left in the bed; balance error {:.2e}",
                100.0 * self.energy_to_normal_damping,
                100.0 * self.energy_to_friction,
                100.0 * self.energy_left_in_bed,
                self.energy_balance_error
            ),
        );
        if let (Some(works), Some(contacts)) = (self.work_balance_error, self.contact_integration_error) {
            line(
                "integration",
                format!("the contacts' discrete loss − their laws' dissipation {contacts:+.2e}; booked works against kinetic energy {works:.1e}"),
            );
        }
        line(
            "max overlap ratio",
            format!(
                "{:.3} (δ / smaller radius){}",
                self.max_overlap_ratio,
                if self.overlap_beyond_validity { " — BEYOND the model's validity threshold" } else { "" }
            ),
        );
        line("Fr, M′", format!("{:.1}, {:.3}", self.froude_number, self.contact_number));
        if let Some(d) = &self.drag {
            line(
                "drag fit",
                format!(
                    "−dv/dt = {:.4e}·v² + {:.4e}·v + {:.4e} (residual {:.1} %)",
                    d.alpha_per_m,
                    d.beta_per_s,
                    d.gamma_m_per_s2,
                    100.0 * d.relative_residual
                ),
            );
        }
        out
    }
}
