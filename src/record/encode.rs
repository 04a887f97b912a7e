//! FlatBuffers encoding of every recorded message (runs on the writer thread).

use flatbuffers::FlatBufferBuilder;
use plunge_schemas::{foxglove as fg, plunge as pb};

use super::capture::{CheckpointData, ContactBatch, ContactForcesData, EnergyData, FrameData, LogLevel, ProjectileData};
use crate::physics::ContactEventKind;

/// What the viewer scene draws besides the discs.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewerGeometry {
    /// Box width (m).
    pub width_m: f64,
    /// Side-wall height (m).
    pub height_m: f64,
    /// Which walls to draw: (bottom, left, right).
    pub walls: (bool, bool, bool),
    /// Index of the projectile, drawn in its own colour.
    pub projectile: Option<usize>,
    /// Speed that maps to the hottest colour (m/s).
    pub hot_speed_m_per_s: f64,
}

/// A foxglove.Time from nanoseconds.
pub fn foxglove_time(log_time_ns: u64) -> fg::Time {
    fg::Time::new((log_time_ns / 1_000_000_000) as u32, (log_time_ns % 1_000_000_000) as u32)
}

/// `plunge.ParticleFrame` (f32 arrays, ids 0..n).
pub fn particle_frame(fbb: &mut FlatBufferBuilder<'_>, f: &FrameData) -> Vec<u8> {
    fbb.reset();
    let n = f.position_m.len();
    let ids: Vec<u32> = (0..n as u32).collect();
    let id = fbb.create_vector(&ids);
    let mut column = |values: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f32> = values.map(|x| x as f32).collect();
        fbb.create_vector(&v)
    };
    let x_m = column(&mut f.position_m.iter().map(|p| p.x));
    let y_m = column(&mut f.position_m.iter().map(|p| p.y));
    let vx = column(&mut f.velocity_m_per_s.iter().map(|v| v.x));
    let vy = column(&mut f.velocity_m_per_s.iter().map(|v| v.y));
    let angle = column(&mut f.angle_rad.iter().copied());
    let omega = column(&mut f.omega_rad_per_s.iter().copied());
    let radius = column(&mut f.radius_m.iter().copied());
    let root = pb::ParticleFrame::create(
        fbb,
        &pb::ParticleFrameArgs {
            step: f.header.step,
            time_s: f.header.time_s,
            id: Some(id),
            x_m: Some(x_m),
            y_m: Some(y_m),
            vx_m_per_s: Some(vx),
            vy_m_per_s: Some(vy),
            angle_rad: Some(angle),
            omega_rad_per_s: Some(omega),
            radius_m: Some(radius),
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn vector3<'a>(fbb: &mut FlatBufferBuilder<'a>, x: f64, y: f64, z: f64) -> flatbuffers::WIPOffset<fg::Vector3<'a>> {
    fg::Vector3::create(fbb, &fg::Vector3Args { x, y, z })
}

fn pose<'a>(fbb: &mut FlatBufferBuilder<'a>, x: f64, y: f64) -> flatbuffers::WIPOffset<fg::Pose<'a>> {
    let position = vector3(fbb, x, y, 0.0);
    let orientation = fg::Quaternion::create(fbb, &fg::QuaternionArgs { x: 0.0, y: 0.0, z: 0.0, w: 1.0 });
    fg::Pose::create(fbb, &fg::PoseArgs { position: Some(position), orientation: Some(orientation) })
}

/// Blue (at rest) to red (≥ `hot`) through green, in 1/255 steps (a viewer shows no more,
/// and quantised values compress far better).
fn speed_colour(speed: f64, hot: f64) -> fg::ColorArgs {
    let t = ((speed / hot).clamp(0.0, 1.0) * 255.0).round() / 255.0;
    fg::ColorArgs { r: t, g: 1.0 - (2.0 * t - 1.0).abs(), b: 1.0 - t, a: 1.0 }
}

/// `foxglove.SceneUpdate`: one entity "bed" of spheres (world-size diameters, coloured by
/// speed; the projectile orange) and the walls as thin grey cubes, in frame `world`.
pub fn scene_update(fbb: &mut FlatBufferBuilder<'_>, f: &FrameData, log_time_ns: u64, g: &ViewerGeometry) -> Vec<u8> {
    fbb.reset();
    let mut spheres = Vec::with_capacity(f.position_m.len());
    for (i, (p, r)) in f.position_m.iter().zip(&f.radius_m).enumerate() {
        // f32 precision (0.004 µm at 5 cm) is plenty for a picture and compresses well.
        let pose = pose(fbb, p.x as f32 as f64, p.y as f32 as f64);
        let size = vector3(fbb, 2.0 * r, 2.0 * r, 2.0 * r);
        let colour = if Some(i) == g.projectile {
            let [r, g, b] = plunge_schemas::viewer::PROJECTILE_RGB;
            fg::ColorArgs { r, g, b, a: 1.0 }
        } else {
            speed_colour(f.velocity_m_per_s[i].length(), 0.1 * g.hot_speed_m_per_s)
        };
        let color = fg::Color::create(fbb, &colour);
        spheres.push(fg::SpherePrimitive::create(
            fbb,
            &fg::SpherePrimitiveArgs { pose: Some(pose), size: Some(size), color: Some(color) },
        ));
    }
    let t = 0.2e-3;
    let (w, h) = (g.width_m, g.height_m);
    let mut boxes = Vec::new();
    let (bottom, left, right) = g.walls;
    let shown = [
        (bottom, (0.5 * w, -0.5 * t), (w + 2.0 * t, t)),
        (left, (-0.5 * t, 0.5 * h), (t, h)),
        (right, (w + 0.5 * t, 0.5 * h), (t, h)),
    ];
    for (present, (cx, cy), (sx, sy)) in shown {
        if present {
            let pose = pose(fbb, cx, cy);
            let size = vector3(fbb, sx, sy, t);
            let color = fg::Color::create(fbb, &fg::ColorArgs { r: 0.6, g: 0.6, b: 0.6, a: 0.6 });
            boxes.push(fg::CubePrimitive::create(
                fbb,
                &fg::CubePrimitiveArgs { pose: Some(pose), size: Some(size), color: Some(color) },
            ));
        }
    }
    let spheres = fbb.create_vector(&spheres);
    let cubes = fbb.create_vector(&boxes);
    let frame_id = fbb.create_string("world");
    let id = fbb.create_string("bed");
    let time = foxglove_time(log_time_ns);
    let lifetime = fg::Duration::new(0, 0);
    let entity = fg::SceneEntity::create(
        fbb,
        &fg::SceneEntityArgs {
            timestamp: Some(&time),
            frame_id: Some(frame_id),
            id: Some(id),
            lifetime: Some(&lifetime),
            frame_locked: false,
            spheres: Some(spheres),
            cubes: Some(cubes),
            ..Default::default()
        },
    );
    let entities = fbb.create_vector(&[entity]);
    let root = fg::SceneUpdate::create(fbb, &fg::SceneUpdateArgs { deletions: None, entities: Some(entities) });
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `foxglove.FrameTransform`: the static identity `world` → `bed`.
pub fn static_transform(fbb: &mut FlatBufferBuilder<'_>) -> Vec<u8> {
    fbb.reset();
    let time = foxglove_time(0);
    let parent = fbb.create_string("world");
    let child = fbb.create_string("bed");
    let translation = vector3(fbb, 0.0, 0.0, 0.0);
    let rotation = fg::Quaternion::create(fbb, &fg::QuaternionArgs { x: 0.0, y: 0.0, z: 0.0, w: 1.0 });
    let root = fg::FrameTransform::create(
        fbb,
        &fg::FrameTransformArgs {
            timestamp: Some(&time),
            parent_frame_id: Some(parent),
            child_frame_id: Some(child),
            translation: Some(translation),
            rotation: Some(rotation),
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `foxglove.Log`.
pub fn log(fbb: &mut FlatBufferBuilder<'_>, log_time_ns: u64, level: LogLevel, message: &str) -> Vec<u8> {
    fbb.reset();
    let time = foxglove_time(log_time_ns);
    let message = fbb.create_string(message);
    let name = fbb.create_string("plunge");
    let level = match level {
        LogLevel::Info => fg::LogLevel::INFO,
        LogLevel::Warning => fg::LogLevel::WARNING,
        LogLevel::Error => fg::LogLevel::ERROR,
    };
    let root = fg::Log::create(
        fbb,
        &fg::LogArgs { timestamp: Some(&time), level, message: Some(message), name: Some(name), file: None, line: 0 },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `plunge.ProjectileState`.
pub fn projectile(fbb: &mut FlatBufferBuilder<'_>, s: &ProjectileData) -> Vec<u8> {
    fbb.reset();
    let root = pb::ProjectileState::create(
        fbb,
        &pb::ProjectileStateArgs {
            step: s.header.step,
            time_s: s.header.time_s,
            x_m: s.position_m.x,
            y_m: s.position_m.y,
            vx_m_per_s: s.velocity_m_per_s.x,
            vy_m_per_s: s.velocity_m_per_s.y,
            angle_rad: s.angle_rad,
            omega_rad_per_s: s.omega_rad_per_s,
            force_x_n: s.force_n.x,
            force_y_n: s.force_n.y,
            torque_n_m: s.torque_n_m,
            contact_count: s.contact_count,
            depth_m: s.depth_m,
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `plunge.Energy`.
pub fn energy(fbb: &mut FlatBufferBuilder<'_>, e: &EnergyData) -> Vec<u8> {
    fbb.reset();
    let l = &e.ledger;
    let root = pb::Energy::create(
        fbb,
        &pb::EnergyArgs {
            step: e.header.step,
            time_s: e.header.time_s,
            kinetic_j: l.kinetic_j,
            rotational_j: l.rotational_j,
            gravitational_j: l.gravitational_j,
            elastic_j: l.elastic_j,
            dissipated_normal_j: l.dissipated_normal_j,
            dissipated_friction_j: l.dissipated_friction_j,
            balance_error_j: e.balance_error_j,
            max_overlap_ratio: e.max_overlap_ratio,
            contact_count: e.contact_count,
            slept_j: l.slept_j,
            lever_arm_work_j: l.lever_arm_work_j,
            contact_work_j: Some(l.contact_work_j),
            gravity_work_j: Some(l.gravity_work_j),
            half_kick_j: Some(l.half_kick_j),
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `plunge.ContactEvents`.
pub fn contacts(fbb: &mut FlatBufferBuilder<'_>, batch: &ContactBatch) -> Vec<u8> {
    fbb.reset();
    let events: Vec<pb::ContactEvent> = batch
        .events
        .iter()
        .map(|(time_s, e)| {
            pb::ContactEvent::new(
                *time_s,
                e.point_m.x,
                e.point_m.y,
                e.normal.x,
                e.normal.y,
                e.overlap_m,
                e.peak_normal_force_n,
                e.first,
                e.second,
                match e.kind {
                    ContactEventKind::Begin => 0,
                    ContactEventKind::End => 1,
                },
            )
        })
        .collect();
    let events = fbb.create_vector(&events);
    let root = pb::ContactEvents::create(
        fbb,
        &pb::ContactEventsArgs { step: batch.header.step, time_s: batch.header.time_s, events: Some(events) },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `plunge.ContactForces`.
pub fn contact_forces(fbb: &mut FlatBufferBuilder<'_>, c: &ContactForcesData) -> Vec<u8> {
    fbb.reset();
    let forces: Vec<pb::ContactForce> = c
        .forces
        .iter()
        .map(|f| pb::ContactForce::new(f.normal.x, f.normal.y, f.overlap_m, f.normal_force_n, f.tangential_force_n, f.first, f.second))
        .collect();
    let forces = fbb.create_vector(&forces);
    let root = pb::ContactForces::create(
        fbb,
        &pb::ContactForcesArgs { step: c.header.step, time_s: c.header.time_s, forces: Some(forces) },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

/// `plunge.Checkpoint` (exact f64).
pub fn checkpoint(fbb: &mut FlatBufferBuilder<'_>, c: &CheckpointData) -> Vec<u8> {
    fbb.reset();
    // Every scalar written, even one equal to its default: a −0.0 equals the default 0.0, and
    // left out it would read back as +0.0 (a restart is bit for bit only with its sign). Only here: the
    // builder is shared with the other messages' encoders.
    fbb.force_defaults(true);
    let p = &c.particles;
    let mut column = |values: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = values.collect();
        fbb.create_vector(&v)
    };
    let x_m = column(&mut p.position_m.iter().map(|v| v.x));
    let y_m = column(&mut p.position_m.iter().map(|v| v.y));
    let vx = column(&mut p.velocity_m_per_s.iter().map(|v| v.x));
    let vy = column(&mut p.velocity_m_per_s.iter().map(|v| v.y));
    let angle = column(&mut p.angle_rad.iter().copied());
    let omega = column(&mut p.omega_rad_per_s.iter().copied());
    let radius = column(&mut p.radius_m.iter().copied());
    let mass = column(&mut p.mass_kg.iter().copied());
    let fx = column(&mut p.contact_force_n.iter().map(|v| v.x));
    let fy = column(&mut p.contact_force_n.iter().map(|v| v.y));
    let torque = column(&mut p.contact_torque_n_m.iter().copied());
    let springs: Vec<pb::Spring> = c.springs.iter().map(|(a, b, s)| pb::Spring::new(*a, *b, *s)).collect();
    let springs = fbb.create_vector(&springs);
    let open_contacts = (!c.open_contacts.is_empty()).then(|| {
        let open: Vec<pb::OpenContact> = c.open_contacts.iter().map(|(a, b, f)| pb::OpenContact::new(*a, *b, *f)).collect();
        fbb.create_vector(&open)
    });
    let sleeping = !c.calm_steps.is_empty();
    let asleep = sleeping.then(|| fbb.create_vector(&p.asleep));
    let calm_steps = sleeping.then(|| fbb.create_vector(&c.calm_steps));
    let impact = c.impact.map(|m| {
        pb::ImpactMonitors::create(
            fbb,
            &pb::ImpactMonitorsArgs {
                first_contact_s: m.descent.first_contact_s,
                arrest_since_s: m.descent.arrest_since_s,
                descent_over: m.descent.over,
                max_depth_m: m.descent.max_depth_m,
                time_of_max_depth_s: m.descent.time_of_max_depth_s,
                peak_deceleration_m_per_s2: m.since_launch.peak_deceleration_m_per_s2,
                max_overlap_ratio: m.since_launch.max_overlap_ratio,
                launch_total_energy_j: m.since_launch.launch_total_energy_j,
                asleep_disc_steps: m.since_launch.asleep_disc_steps,
                rest_since_s: m.descent.rest_since_s,
                first_descent_max_depth_m: Some(m.descent.first_descent_max_depth_m),
                time_of_first_descent_max_depth_s: Some(m.descent.time_of_first_descent_max_depth_s),
            },
        )
    });
    let l = &c.ledger;
    let root = pb::Checkpoint::create(
        fbb,
        &pb::CheckpointArgs {
            step: c.header.step,
            time_s: c.header.time_s,
            dt_s: c.dt_s,
            projectile_index: p.projectile().map_or(-1, |i| i as i32),
            x_m: Some(x_m),
            y_m: Some(y_m),
            vx_m_per_s: Some(vx),
            vy_m_per_s: Some(vy),
            angle_rad: Some(angle),
            omega_rad_per_s: Some(omega),
            radius_m: Some(radius),
            mass_kg: Some(mass),
            force_x_n: Some(fx),
            force_y_n: Some(fy),
            torque_n_m: Some(torque),
            springs: Some(springs),
            kinetic_j: l.kinetic_j,
            rotational_j: l.rotational_j,
            gravitational_j: l.gravitational_j,
            elastic_j: l.elastic_j,
            dissipated_normal_j: l.dissipated_normal_j,
            dissipated_friction_j: l.dissipated_friction_j,
            asleep,
            calm_steps,
            slept_j: l.slept_j,
            lever_arm_work_j: l.lever_arm_work_j,
            impact,
            open_contacts,
            contact_work_j: Some(l.contact_work_j),
            gravity_work_j: Some(l.gravity_work_j),
            half_kick_j: Some(l.half_kick_j),
        },
    );
    fbb.finish(root, None);
    fbb.force_defaults(false);
    fbb.finished_data().to_vec()
}
