//! Decoded samples of a recording: the projectile, the energy ledger, particle frames.

use plunge_schemas::{plunge as pb, topics};

use crate::recording::{RecordedMessage, Recording, RecordingError};

/// One `/projectile/state` sample.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ProjectileSample {
    /// Step index.
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Centre x (m).
    pub x_m: f64,
    /// Centre y (m).
    pub y_m: f64,
    /// Velocity x (m/s).
    pub vx_m_per_s: f64,
    /// Velocity y (m/s).
    pub vy_m_per_s: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_per_s: f64,
    /// Net contact force x (N).
    pub force_x_n: f64,
    /// Net contact force y (N).
    pub force_y_n: f64,
    /// Touching bed discs.
    pub contact_count: u32,
    /// Depth of the lowest point below the surface (m).
    pub depth_m: f64,
}

/// One `/energy` sample.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EnergySample {
    /// Simulated time (s).
    pub time_s: f64,
    /// Translational kinetic energy (J).
    pub kinetic_j: f64,
    /// Rotational kinetic energy (J).
    pub rotational_j: f64,
    /// Elastic energy in the contacts (J).
    pub elastic_j: f64,
    /// Dissipated by normal dashpots so far (J).
    pub dissipated_normal_j: f64,
    /// Dissipated by friction so far (J).
    pub dissipated_friction_j: f64,
    /// Total energy minus at the start of the recording (J).
    pub balance_error_j: f64,
    /// Largest overlap / smaller radius since the previous sample.
    pub max_overlap_ratio: f64,
}

/// One `/particles/state` frame (f32 values widened).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Simulated time (s).
    pub time_s: f64,
    /// x (m).
    pub x_m: Vec<f64>,
    /// y (m).
    pub y_m: Vec<f64>,
    /// Radius (m).
    pub radius_m: Vec<f64>,
}

fn decode_error(rec: &Recording, m: &RecordedMessage, reason: impl ToString) -> RecordingError {
    RecordingError::Decode { path: rec.path().into(), topic: m.topic.clone(), sequence: m.sequence, reason: reason.to_string() }
}

/// Every projectile sample, in time order.
pub fn projectile_samples(rec: &Recording) -> Result<Vec<ProjectileSample>, RecordingError> {
    rec.messages(&[topics::PROJECTILE_STATE])?
        .iter()
        .map(|m| {
            let s = pb::root_as_projectile_state(&m.data).map_err(|e| decode_error(rec, m, e))?;
            Ok(ProjectileSample {
                step: s.step(),
                time_s: s.time_s(),
                x_m: s.x_m(),
                y_m: s.y_m(),
                vx_m_per_s: s.vx_m_per_s(),
                vy_m_per_s: s.vy_m_per_s(),
                omega_rad_per_s: s.omega_rad_per_s(),
                force_x_n: s.force_x_n(),
                force_y_n: s.force_y_n(),
                contact_count: s.contact_count(),
                depth_m: s.depth_m(),
            })
        })
        .collect()
}

/// Every energy sample, in time order.
pub fn energy_samples(rec: &Recording) -> Result<Vec<EnergySample>, RecordingError> {
    rec.messages(&[topics::ENERGY])?
        .iter()
        .map(|m| {
            let e = pb::root_as_energy(&m.data).map_err(|e| decode_error(rec, m, e))?;
            Ok(EnergySample {
                time_s: e.time_s(),
                kinetic_j: e.kinetic_j(),
                rotational_j: e.rotational_j(),
                elastic_j: e.elastic_j(),
                dissipated_normal_j: e.dissipated_normal_j(),
                dissipated_friction_j: e.dissipated_friction_j(),
                balance_error_j: e.balance_error_j(),
                max_overlap_ratio: e.max_overlap_ratio(),
            })
        })
        .collect()
}

/// Decodes a `/particles/state` message.
pub fn decode_frame(rec: &Recording, m: &RecordedMessage) -> Result<Frame, RecordingError> {
    let f = pb::root_as_particle_frame(&m.data).map_err(|e| decode_error(rec, m, e))?;
    let widen = |v: Option<flatbuffers::Vector<'_, f32>>| v.map(|v| v.iter().map(f64::from).collect::<Vec<f64>>());
    match (widen(f.x_m()), widen(f.y_m()), widen(f.radius_m())) {
        (Some(x_m), Some(y_m), Some(radius_m)) if x_m.len() == y_m.len() && y_m.len() == radius_m.len() => {
            Ok(Frame { time_s: f.time_s(), x_m, y_m, radius_m })
        }
        _ => Err(decode_error(rec, m, "x_m, y_m and radius_m must be present with equal lengths")),
    }
}

/// The first and the last particle frame, reading only the chunks that hold them.
pub fn first_and_last_frames(rec: &Recording) -> Result<(Frame, Frame), RecordingError> {
    let (first, last) = rec.first_and_last(topics::PARTICLES_STATE)?;
    Ok((decode_frame(rec, &first)?, decode_frame(rec, &last)?))
}
