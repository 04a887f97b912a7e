//! FlatBuffers payload → [`Decoded`], dispatched on the channel's schema name.

use flatbuffers::{Follow, Vector};
use plunge_schemas::{foxglove as fg, plunge as pb, MESSAGE_ENCODING};

use super::decoded::{
    wall_index, Checkpoint, Color, ContactEvent, ContactEvents, ContactForce, ContactForces, Decoded, DecodedMessage, Duration, Energy, FrameTransform,
    Log, ParticleFrame, Pose, Primitive, ProjectileState, Quaternion, SceneEntity, SceneUpdate, Spring, Time, Undecoded,
    Vector3,
};
use super::{ReplayError, Result};

/// How much of each message to decode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecodeOptions {
    /// Decode every sphere and cube of a `foxglove.SceneUpdate` (otherwise only counts).
    pub full_scene: bool,
}

/// Decodes one MCAP message; errors name `file`, the topic and the sequence number.
pub fn decode_message(file: &str, message: &mcap::Message<'_>, options: DecodeOptions) -> Result<DecodedMessage> {
    let decoded = decode_payload(message, options).map_err(|reason| ReplayError::Decode {
        path: file.to_string(),
        topic: message.channel.topic.clone(),
        sequence: message.sequence,
        reason,
    })?;
    Ok(DecodedMessage {
        topic: message.channel.topic.clone(),
        sequence: message.sequence,
        log_time_ns: message.log_time,
        publish_time_ns: message.publish_time,
        message: decoded,
    })
}

/// Decodes the payload of `message` by its channel's schema name; an unknown schema or
/// encoding gives [`Decoded::Undecoded`], a malformed payload an error text.
pub fn decode_payload(message: &mcap::Message<'_>, options: DecodeOptions) -> Result<Decoded, String> {
    let schema = message.channel.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("");
    let data: &[u8] = &message.data;
    if message.channel.message_encoding != MESSAGE_ENCODING {
        return Ok(undecoded(message, schema));
    }
    let bad = |e: flatbuffers::InvalidFlatbuffer| format!("invalid {schema} flatbuffer: {e}");
    Ok(match schema {
        "plunge.ParticleFrame" => Decoded::ParticleFrame(particle_frame(&pb::root_as_particle_frame(data).map_err(bad)?)),
        "plunge.ContactEvents" => Decoded::ContactEvents(contact_events(&pb::root_as_contact_events(data).map_err(bad)?)),
        "plunge.ContactForces" => Decoded::ContactForces(contact_forces(&pb::root_as_contact_forces(data).map_err(bad)?)),
        "plunge.ProjectileState" => {
            Decoded::ProjectileState(projectile_state(&pb::root_as_projectile_state(data).map_err(bad)?))
        }
        "plunge.Energy" => Decoded::Energy(energy(&pb::root_as_energy(data).map_err(bad)?)),
        "plunge.Checkpoint" => Decoded::Checkpoint(checkpoint(&pb::root_as_checkpoint(data).map_err(bad)?)),
        "foxglove.SceneUpdate" => {
            let opts = plunge_schemas::viewer::scene_update_verifier_options();
            let update = fg::root_as_scene_update_with_opts(&opts, data).map_err(bad)?;
            Decoded::SceneUpdate(scene_update(&update, options.full_scene))
        }
        "foxglove.FrameTransform" => {
            Decoded::FrameTransform(frame_transform(&fg::root_as_frame_transform(data).map_err(bad)?))
        }
        "foxglove.Log" => Decoded::Log(log(&fg::root_as_log(data).map_err(bad)?)),
        _ => undecoded(message, schema),
    })
}

fn undecoded(message: &mcap::Message<'_>, schema: &str) -> Decoded {
    Decoded::Undecoded(Undecoded {
        schema: schema.to_string(),
        message_encoding: message.channel.message_encoding.clone(),
        size_bytes: message.data.len(),
    })
}

/// A scalar vector as a `Vec` (empty if the field is absent).
fn column<'a, T: Follow<'a> + 'a>(v: Option<Vector<'a, T>>) -> Vec<T::Inner> {
    v.map(|v| v.iter().collect()).unwrap_or_default()
}

/// `plunge.ParticleFrame` → [`ParticleFrame`].
pub fn particle_frame(f: &pb::ParticleFrame<'_>) -> ParticleFrame {
    ParticleFrame {
        step: f.step(),
        time_s: f.time_s(),
        id: column(f.id()),
        x_m: column(f.x_m()),
        y_m: column(f.y_m()),
        vx_m_per_s: column(f.vx_m_per_s()),
        vy_m_per_s: column(f.vy_m_per_s()),
        angle_rad: column(f.angle_rad()),
        omega_rad_per_s: column(f.omega_rad_per_s()),
        radius_m: column(f.radius_m()),
    }
}

fn contact_events(c: &pb::ContactEvents<'_>) -> ContactEvents {
    let events = c
        .events()
        .map(|events| {
            events
                .iter()
                .map(|e| ContactEvent {
                    time_s: e.time_s(),
                    point_x_m: e.point_x_m(),
                    point_y_m: e.point_y_m(),
                    normal_x: e.normal_x(),
                    normal_y: e.normal_y(),
                    overlap_m: e.overlap_m(),
                    peak_normal_force_n: e.peak_normal_force_n(),
                    first: e.first(),
                    second: e.second(),
                    wall: wall_index(e.second()),
                    kind: match e.kind() {
                        0 => "begin",
                        1 => "end",
                        _ => "unknown",
                    },
                    kind_code: e.kind(),
                })
                .collect()
        })
        .unwrap_or_default();
    ContactEvents { step: c.step(), time_s: c.time_s(), events }
}

fn contact_forces(c: &pb::ContactForces<'_>) -> ContactForces {
    let forces = c
        .forces()
        .map(|forces| {
            forces
                .iter()
                .map(|f| ContactForce {
                    first: f.first(),
                    second: f.second(),
                    wall: wall_index(f.second()),
                    normal_x: f.normal_x(),
                    normal_y: f.normal_y(),
                    overlap_m: f.overlap_m(),
                    normal_force_n: f.normal_force_n(),
                    tangential_force_n: f.tangential_force_n(),
                })
                .collect()
        })
        .unwrap_or_default();
    ContactForces { step: c.step(), time_s: c.time_s(), forces }
}

pub(crate) fn projectile_state(s: &pb::ProjectileState<'_>) -> ProjectileState {
    ProjectileState {
        step: s.step(),
        time_s: s.time_s(),
        x_m: s.x_m(),
        y_m: s.y_m(),
        vx_m_per_s: s.vx_m_per_s(),
        vy_m_per_s: s.vy_m_per_s(),
        angle_rad: s.angle_rad(),
        omega_rad_per_s: s.omega_rad_per_s(),
        force_x_n: s.force_x_n(),
        force_y_n: s.force_y_n(),
        torque_n_m: s.torque_n_m(),
        contact_count: s.contact_count(),
        depth_m: s.depth_m(),
    }
}

pub(crate) fn energy(e: &pb::Energy<'_>) -> Energy {
    Energy {
        step: e.step(),
        time_s: e.time_s(),
        kinetic_j: e.kinetic_j(),
        rotational_j: e.rotational_j(),
        gravitational_j: e.gravitational_j(),
        elastic_j: e.elastic_j(),
        dissipated_normal_j: e.dissipated_normal_j(),
        dissipated_friction_j: e.dissipated_friction_j(),
        slept_j: e.slept_j(),
        lever_arm_work_j: e.lever_arm_work_j(),
        balance_error_j: e.balance_error_j(),
        max_overlap_ratio: e.max_overlap_ratio(),
        contact_count: e.contact_count(),
        contact_work_j: e.contact_work_j(),
        gravity_work_j: e.gravity_work_j(),
        half_kick_j: e.half_kick_j(),
    }
}

fn checkpoint(c: &pb::Checkpoint<'_>) -> Checkpoint {
    Checkpoint {
        step: c.step(),
        time_s: c.time_s(),
        dt_s: c.dt_s(),
        projectile_index: c.projectile_index(),
        x_m: column(c.x_m()),
        y_m: column(c.y_m()),
        vx_m_per_s: column(c.vx_m_per_s()),
        vy_m_per_s: column(c.vy_m_per_s()),
        angle_rad: column(c.angle_rad()),
        omega_rad_per_s: column(c.omega_rad_per_s()),
        radius_m: column(c.radius_m()),
        mass_kg: column(c.mass_kg()),
        force_x_n: column(c.force_x_n()),
        force_y_n: column(c.force_y_n()),
        torque_n_m: column(c.torque_n_m()),
        springs: c
            .springs()
            .map(|s| {
                s.iter()
                    .map(|s| Spring { first: s.first(), second: s.second(), wall: wall_index(s.second()), spring_m: s.spring_m() })
                    .collect()
            })
            .unwrap_or_default(),
        kinetic_j: c.kinetic_j(),
        rotational_j: c.rotational_j(),
        gravitational_j: c.gravitational_j(),
        elastic_j: c.elastic_j(),
        dissipated_normal_j: c.dissipated_normal_j(),
        dissipated_friction_j: c.dissipated_friction_j(),
    }
}

fn time(t: Option<&fg::Time>) -> Option<Time> {
    t.map(|t| Time { sec: t.sec(), nsec: t.nsec() })
}

fn vector3(v: Option<fg::Vector3<'_>>) -> Option<Vector3> {
    v.map(|v| Vector3 { x: v.x(), y: v.y(), z: v.z() })
}

fn quaternion(q: Option<fg::Quaternion<'_>>) -> Option<Quaternion> {
    q.map(|q| Quaternion { x: q.x(), y: q.y(), z: q.z(), w: q.w() })
}

fn primitive(pose: Option<fg::Pose<'_>>, size: Option<fg::Vector3<'_>>, color: Option<fg::Color<'_>>) -> Primitive {
    Primitive {
        pose: pose.map(|p| Pose { position: vector3(p.position()), orientation: quaternion(p.orientation()) }),
        size: vector3(size),
        color: color.map(|c| Color { r: c.r(), g: c.g(), b: c.b(), a: c.a() }),
    }
}

fn scene_update(u: &fg::SceneUpdate<'_>, full: bool) -> SceneUpdate {
    let deletions =
        u.deletions().map(|d| d.iter().map(|d| d.id().unwrap_or("").to_string()).collect()).unwrap_or_default();
    let entities = u
        .entities()
        .map(|entities| {
            entities
                .iter()
                .map(|e| {
                    let count = |n: Option<usize>| n.unwrap_or(0);
                    let other = count(e.arrows().map(|v| v.len()))
                        + count(e.cylinders().map(|v| v.len()))
                        + count(e.lines().map(|v| v.len()))
                        + count(e.triangles().map(|v| v.len()))
                        + count(e.texts().map(|v| v.len()))
                        + count(e.models().map(|v| v.len()));
                    SceneEntity {
                        timestamp: time(e.timestamp()),
                        frame_id: e.frame_id().map(str::to_string),
                        id: e.id().map(str::to_string),
                        lifetime: e.lifetime().map(|d| Duration { sec: d.sec(), nsec: d.nsec() }),
                        frame_locked: e.frame_locked(),
                        sphere_count: count(e.spheres().map(|v| v.len())),
                        cube_count: count(e.cubes().map(|v| v.len())),
                        other_primitive_count: other,
                        spheres: full.then(|| {
                            e.spheres()
                                .map(|v| v.iter().map(|s| primitive(s.pose(), s.size(), s.color())).collect())
                                .unwrap_or_default()
                        }),
                        cubes: full.then(|| {
                            e.cubes()
                                .map(|v| v.iter().map(|c| primitive(c.pose(), c.size(), c.color())).collect())
                                .unwrap_or_default()
                        }),
                    }
                })
                .collect()
        })
        .unwrap_or_default();
    SceneUpdate { deletions, entities }
}

fn frame_transform(t: &fg::FrameTransform<'_>) -> FrameTransform {
    FrameTransform {
        timestamp: time(t.timestamp()),
        parent_frame_id: t.parent_frame_id().map(str::to_string),
        child_frame_id: t.child_frame_id().map(str::to_string),
        translation: vector3(t.translation()),
        rotation: quaternion(t.rotation()),
    }
}

fn log(l: &fg::Log<'_>) -> Log {
    let level = l.level();
    Log {
        timestamp: time(l.timestamp()),
        level: level.variant_name().map_or_else(|| format!("UNKNOWN({})", level.0), str::to_string),
        message: l.message().map(str::to_string),
        name: l.name().map(str::to_string),
        file: l.file().map(str::to_string),
        line: l.line(),
    }
}
