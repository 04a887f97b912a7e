//! Scenes whose cost or kinematics are absurd are refused before anything runs, naming the
//! field and the estimate: a step count beyond any machine's patience, a pour that cannot reach
//! the floor in the settling time, a projectile that would cross its own radius in one step.

use super::error::{invalid, SceneError};
use super::Scene;

/// Most steps one run may take (impact or settling): about a day at the reference bed's
/// ~12,000 steps/s on one core.
pub const MAX_STEPS: f64 = 1e9;

/// Standard gravity (m/s²), to tell a weak gravity from a tall column.
const STANDARD_GRAVITY_M_PER_S2: f64 = 9.80665;

/// Refuses `scene` if a run of it could not finish, or could not be right.
pub(super) fn check(scene: &Scene) -> Result<(), SceneError> {
    let steps = |time_s: f64, dt_s: f64| time_s / dt_s;
    let impact_steps = steps(scene.stop.time_cap_s, scene.time.dt_s);
    if impact_steps > MAX_STEPS {
        return Err(invalid(
            "stop.time_cap_s",
            format!(
                "{} s at dt = {:e} s is {impact_steps:.3e} steps (more than {MAX_STEPS:e}, about a day of computing): \
                 shorten the cap or raise time.dt_s / lower time.steps_per_contact",
                scene.stop.time_cap_s, scene.time.dt_s
            ),
        ));
    }
    let settle_steps = steps(scene.settle.max_time_s, scene.settle.step.dt_s);
    if settle_steps > MAX_STEPS {
        return Err(invalid(
            "settle.max_time_s",
            format!(
                "{} s at the settling dt = {:e} s is {settle_steps:.3e} steps (more than {MAX_STEPS:e}): \
                 shorten it or lower settle.steps_per_contact",
                scene.settle.max_time_s, scene.settle.step.dt_s
            ),
        ));
    }
    let per_step_m = scene.projectile.impact_speed_m_per_s * scene.time.dt_s;
    if per_step_m > scene.projectile.radius_m {
        return Err(invalid(
            "projectile.impact_speed_m_per_s",
            format!(
                "{} m/s moves the projectile {per_step_m:e} m in one step of {:e} s, more than its radius {} m: \
                 it would pass through grains unseen; lower the speed or the time step",
                scene.projectile.impact_speed_m_per_s, scene.time.dt_s, scene.projectile.radius_m
            ),
        ));
    }
    // What drops the bed is gravity's downward component (validation makes it negative);
    // its square is not taken, so 1e-300 m/s² does not underflow to "no gravity".
    let down = -scene.gravity_m_per_s2.y;
    let pour_height_m = scene.pour_height_m();
    let fall_s = (2.0 * pour_height_m / down).sqrt();
    if fall_s.is_nan() || fall_s > scene.settle.max_time_s {
        // The column's height or gravity's weakness: named by which one is out of the ordinary.
        let (field, cause) = if fall_s * (down / STANDARD_GRAVITY_M_PER_S2).sqrt() <= scene.settle.max_time_s {
            ("gravity.acceleration_m_per_s2", format!("gravity's downward {down:e} m/s²"))
        } else {
            ("settle.pour_packing_fraction", format!("{} starts the bed ({})", scene.settle.pour_packing_fraction, scene.settle.protocol.name()))
        };
        return Err(invalid(
            field,
            format!(
                "{cause}: the bed's top discs, {pour_height_m:.3e} m high, need {fall_s:.3e} s to fall to the floor, \
                 more than settle.max_time_s = {} s, so the bed could never settle",
                scene.settle.max_time_s
            ),
        ));
    }
    Ok(())
}
