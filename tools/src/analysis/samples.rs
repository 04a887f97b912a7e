//! The samples an analysis reads: projectile states, the energy ledger, particle frames,
//! decoded with the replay decoders (one decoder per table in this crate).

use plunge_schemas::{plunge as pb, topics};

pub use crate::replay::decoded::{Energy as EnergySample, ParticleFrame as Frame, ProjectileState as ProjectileSample};
use plunge_format::recording::{RecordedMessage, Recording, RecordingError};

fn decode_error(rec: &Recording, m: &RecordedMessage, reason: impl ToString) -> RecordingError {
    RecordingError::Read(crate::replay::ReplayError::Decode {
        path: rec.path().into(),
        topic: m.topic.clone(),
        sequence: m.sequence,
        reason: reason.to_string(),
    })
}

/// Every projectile sample, in time order.
pub fn projectile_samples(rec: &Recording) -> Result<Vec<ProjectileSample>, RecordingError> {
    rec.messages(&[topics::PROJECTILE_STATE])?
        .iter()
        .map(|m| {
            let s = pb::root_as_projectile_state(&m.data).map_err(|e| decode_error(rec, m, e))?;
            Ok(crate::replay::decode::projectile_state(&s))
        })
        .collect()
}

/// Every energy sample, in time order.
pub fn energy_samples(rec: &Recording) -> Result<Vec<EnergySample>, RecordingError> {
    rec.messages(&[topics::ENERGY])?
        .iter()
        .map(|m| {
            let e = pb::root_as_energy(&m.data).map_err(|e| decode_error(rec, m, e))?;
            Ok(crate::replay::decode::energy(&e))
        })
        .collect()
}

/// Decodes a `/particles/state` message; positions and radii must be present with equal
/// lengths.
pub fn decode_frame(rec: &Recording, m: &RecordedMessage) -> Result<Frame, RecordingError> {
    let f = pb::root_as_particle_frame(&m.data).map_err(|e| decode_error(rec, m, e))?;
    let frame = crate::replay::decode::particle_frame(&f);
    if frame.x_m.len() == frame.y_m.len() && frame.y_m.len() == frame.radius_m.len() {
        Ok(frame)
    } else {
        Err(decode_error(rec, m, "x_m, y_m and radius_m must have equal lengths"))
    }
}

/// The first and the last particle frame, reading only the chunks that hold them.
pub fn first_and_last_frames(rec: &Recording) -> Result<(Frame, Frame), RecordingError> {
    let (first, last) = rec.first_and_last(topics::PARTICLES_STATE)?;
    Ok((decode_frame(rec, &first)?, decode_frame(rec, &last)?))
}
