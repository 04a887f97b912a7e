//! Whether a file agrees with itself: what its CRCs cannot catch, because they were computed
//! over contradicting content (an edited file with every CRC and index recomputed). Each check
//! names the record:
//! - each plunge topic's channel has that topic's schema (a `/particles/scene` payload on the
//!   `/energy` channel was read as energy);
//! - each payload verifies against its channel's schema (the FlatBuffers verifier);
//! - a plunge message's log time is its payload's simulated time × the recording's time scale,
//!   as plunge's writer computes it (`round(t · 1e9 · scale)` ns), so moving a message in time
//!   without its payload, or the reverse, is refused;
//! - a channel's sequence numbers strictly increase in log-time order, so a duplicated or
//!   overlapping run of messages (a chunk copied twice) is refused rather than used twice;
//! - a metadata record's name appears once (a second `outcome` or `scene` silently won);
//! - the metadata agrees with the data ([`check_agreement`]): an outcome's stop reason is one
//!   of its set, an impact's scene speed is its first sample's, the bed count its frames'.
//!
//! The checks apply to files plunge wrote (its header's library), whose writer keeps these
//! rules; another writer's file is read as the MCAP specification allows.

use std::collections::HashMap;

use mcap::{Channel, Message};
use plunge_schemas::foxglove as fg;
use plunge_schemas::plunge as pb;
use plunge_schemas::topics;

use super::file::McapFile;
use super::filter::MessageFilter;
use super::integrity::Damage;

/// Refuses a channel of a plunge topic whose schema is not that topic's, naming both.
pub fn check_channel(channel: &Channel<'_>) -> Result<(), Damage> {
    let expected = topics::ALL.iter().chain(topics::OPTIONAL.iter()).find(|(topic, _)| *topic == channel.topic).map(|(_, schema)| schema.name);
    let actual = channel.schema.as_ref().map(|s| s.name.as_str());
    match expected {
        Some(expected) if actual != Some(expected) => Err(format!(
            "channel {} ({}) has schema {}, not its topic's {expected}: the file contradicts itself",
            channel.id,
            channel.topic,
            actual.unwrap_or("none")
        )),
        _ => Ok(()),
    }
}

/// The simulated time (s) in a payload of a plunge schema, the payload verified first; `None`
/// for a schema without one (the viewer's, verified too) or an unknown schema.
fn payload_time_s(schema: &str, data: &[u8]) -> Result<Option<f64>, flatbuffers::InvalidFlatbuffer> {
    Ok(match schema {
        "plunge.ParticleFrame" => Some(pb::root_as_particle_frame(data)?.time_s()),
        "plunge.ContactEvents" => Some(pb::root_as_contact_events(data)?.time_s()),
        "plunge.ContactForces" => Some(pb::root_as_contact_forces(data)?.time_s()),
        "plunge.ProjectileState" => Some(pb::root_as_projectile_state(data)?.time_s()),
        "plunge.Energy" => Some(pb::root_as_energy(data)?.time_s()),
        "plunge.Checkpoint" => Some(pb::root_as_checkpoint(data)?.time_s()),
        "foxglove.SceneUpdate" => {
            fg::root_as_scene_update_with_opts(&plunge_schemas::viewer::scene_update_verifier_options(), data)?;
            None
        }
        "foxglove.FrameTransform" => {
            fg::root_as_frame_transform(data)?;
            None
        }
        "foxglove.Log" => {
            fg::root_as_log(data)?;
            None
        }
        _ => None,
    })
}

/// Refuses a message whose payload does not verify against its channel's schema, or whose log
/// time is not its payload's time × `time_scale` as plunge's writer computes it.
pub fn check_message(message: &Message<'_>, time_scale: f64) -> Result<(), Damage> {
    let Some(schema) = message.channel.schema.as_ref().map(|s| s.name.as_str()) else { return Ok(()) };
    let what = || format!("message {} on {} (log time {} ns)", message.sequence, message.channel.topic, message.log_time);
    let time_s = payload_time_s(schema, &message.data).map_err(|e| format!("{}: its payload is no {schema}: {e}", what()))?;
    if let Some(time_s) = time_s {
        let expected = time_s * 1e9 * time_scale;
        if !(expected.is_finite() && expected >= 0.0 && expected.round() as u64 == message.log_time) {
            return Err(format!(
                "{}: its payload's time {time_s:e} s × the time scale {time_scale} is {} ns, not its log time: the file contradicts itself",
                what(),
                expected.round()
            ));
        }
    }
    Ok(())
}

/// The sequence numbers seen so far, channel by channel, of a stream in log-time order.
#[derive(Default)]
pub struct SequenceOrder {
    last: HashMap<u16, u32>,
}

impl SequenceOrder {
    /// Refuses a message whose sequence number does not exceed the last one of its channel: a
    /// duplicated or overlapping run of messages.
    pub fn check(&mut self, message: &Message<'_>) -> Result<(), Damage> {
        let id = message.channel.id;
        match self.last.insert(id, message.sequence) {
            Some(last) if message.sequence <= last => Err(format!(
                "message {} on {} (log time {} ns) comes after message {last} of its channel: a duplicated or overlapping run of messages, the file contradicts itself",
                message.sequence, message.channel.topic, message.log_time
            )),
            _ => Ok(()),
        }
    }
}

/// Refuses a recording whose metadata says what its data contradicts: an outcome's stop reason
/// outside its set; an impact's scene speed that is not its first projectile sample's (at
/// launch, step 0); a bed count that is not its first frame's disc count (plus the projectile
/// of an impact). Reads the first chunk of each of the two topics at most.
pub fn check_agreement(file: &McapFile) -> super::error::Result<()> {
    use plunge_schemas::metadata::{OUTCOME, PREPARATION_STOP_REASONS, RUN, SCENE, SCENE_IMPACT_SPEED, STOP_REASON};
    let metadata = file.metadata();
    let contradiction = |what: String| file.damaged(format!("{what}: the file contradicts itself"));
    let kind = metadata.get(RUN).and_then(|r| r.get("kind")).map(String::as_str);
    if let Some(reason) = metadata.get(OUTCOME).and_then(|o| o.get(STOP_REASON)) {
        let (preparation, impact) = (PREPARATION_STOP_REASONS.contains(&reason.as_str()), crate::descent::StopReason::parse(reason).is_some());
        let known = match kind {
            Some("prepare") => preparation,
            Some("impact") => impact,
            _ => preparation || impact,
        };
        if !known {
            return Err(contradiction(format!("metadata outcome.stop_reason = {reason:?} is no stop reason of a {} recording", kind.unwrap_or("plunge"))));
        }
    }
    let scene_number = |key: &str| metadata.get(SCENE).and_then(|s| s.get(key)).and_then(|v| v.parse::<f64>().ok());
    let first = |topic: &str| file.messages(&MessageFilter::exact_topics(&[topic])).next().transpose();
    if kind == Some("impact") {
        if let (Some(speed), Some(sample)) = (scene_number(SCENE_IMPACT_SPEED), first(topics::PROJECTILE_STATE)?) {
            let state = pb::root_as_projectile_state(&sample.data).map_err(|e| file.damaged(format!("/projectile/state message {}: {e}", sample.sequence)))?;
            let launched = state.vx_m_per_s().hypot(state.vy_m_per_s());
            if state.step() == 0 && (launched - speed).abs() > 1e-12 * speed {
                return Err(contradiction(format!(
                    "metadata scene.{SCENE_IMPACT_SPEED} = {speed} m/s, but the first /projectile/state sample (step 0, message {}) moves at {launched} m/s",
                    sample.sequence
                )));
            }
        }
    }
    if let (Some(count), Some(frame)) = (scene_number("bed.count"), first(topics::PARTICLES_STATE)?) {
        let discs = pb::root_as_particle_frame(&frame.data).map_err(|e| file.damaged(format!("/particles/state message {}: {e}", frame.sequence)))?.x_m().map_or(0, |x| x.len());
        let expected = count as usize + usize::from(kind == Some("impact"));
        if discs != expected {
            return Err(contradiction(format!(
                "metadata scene.bed.count = {count}{}, but the first /particles/state frame (message {}) holds {discs} discs",
                if kind == Some("impact") { " (and the projectile)" } else { "" },
                frame.sequence
            )));
        }
    }
    Ok(())
}
