//! Tests of plunge-schemas: embedded schemas, round trips through the generated
//! code, and the reflection schemas (root tables, layouts, Foxglove wire format).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use flatbuffers::FlatBufferBuilder;
use flatbuffers_reflection::reflection::{self, BaseType};
use plunge_schemas::schema::{self, SchemaInfo};
use plunge_schemas::{foxglove, plunge, topics, MESSAGE_ENCODING, SCHEMA_ENCODING};

fn schemas_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `plunge.ParticleFrame` -> `bfbs/plunge/ParticleFrame.bfbs`.
fn bfbs_path(info: &SchemaInfo) -> PathBuf {
    let (namespace, table) = info.name.split_once('.').expect("qualified name");
    schemas_dir()
        .join("bfbs")
        .join(namespace)
        .join(format!("{table}.bfbs"))
}

fn parse(info: &SchemaInfo) -> reflection::Schema<'static> {
    reflection::root_as_schema(info.bfbs)
        .unwrap_or_else(|e| panic!("{} is not a reflection schema: {e}", info.name))
}

// ---------------------------------------------------------------------------
// (a) embedded schemas

#[test]
fn embedded_bfbs_equal_committed_files() {
    for info in schema::all() {
        let path = bfbs_path(info);
        let on_disk = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            on_disk == info.bfbs,
            "{} differs from {}",
            info.name,
            path.display()
        );
    }
}

#[test]
fn every_committed_bfbs_is_listed() {
    let mut on_disk = BTreeSet::new();
    for namespace in ["plunge", "foxglove"] {
        let dir = schemas_dir().join("bfbs").join(namespace);
        for entry in std::fs::read_dir(&dir).expect("bfbs dir") {
            let path = entry.expect("dir entry").path();
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .expect("file name");
            on_disk.insert(format!("{namespace}.{stem}"));
        }
    }
    let listed: BTreeSet<String> = schema::all().iter().map(|s| s.name.to_owned()).collect();
    assert_eq!(on_disk, listed);
}

#[test]
fn names_encodings_and_topics() {
    let names: Vec<&str> = schema::all().iter().map(|s| s.name).collect();
    assert_eq!(
        names,
        [
            "plunge.ParticleFrame",
            "plunge.ContactEvents",
            "plunge.ContactForces",
            "plunge.ProjectileState",
            "plunge.Energy",
            "plunge.Checkpoint",
            "foxglove.SceneUpdate",
            "foxglove.FrameTransform",
            "foxglove.Log",
        ]
    );
    assert_eq!(MESSAGE_ENCODING, "flatbuffer");
    assert_eq!(SCHEMA_ENCODING, "flatbuffer");
    assert_eq!(
        schema::for_topic(topics::PARTICLES_STATE),
        Some(&schema::PARTICLE_FRAME)
    );
    assert_eq!(
        schema::for_topic(topics::PARTICLES_SCENE),
        Some(&schema::SCENE_UPDATE)
    );
    assert_eq!(
        schema::for_topic(topics::TF),
        Some(&schema::FRAME_TRANSFORM)
    );
    assert_eq!(
        schema::for_topic(topics::CONTACT_FORCES),
        Some(&schema::CONTACT_FORCES)
    );
    assert_eq!(schema::for_topic("/nope"), None);
    let every_topic = || topics::ALL.iter().chain(&topics::OPTIONAL);
    let topic_names: BTreeSet<&str> = every_topic().map(|(t, _)| *t).collect();
    assert_eq!(topic_names.len(), 9, "topics are distinct");
    let topic_schemas: BTreeSet<&str> = every_topic().map(|(_, s)| s.name).collect();
    assert_eq!(
        topic_schemas,
        names.into_iter().collect(),
        "every schema has a topic"
    );
}

// ---------------------------------------------------------------------------
// (b) round trips of the plunge tables

#[test]
fn particle_frame_round_trip() {
    let id = [0u32, 1, 7, 4_000_000_000];
    let x = [0.0f32, 1.5, -2.25, f32::MAX];
    let y = [1.0f32, -0.5, 3.0e-6, f32::MIN_POSITIVE];
    let vx = [0.1f32, 0.2, 0.3, 0.4];
    let vy = [-0.1f32, -0.2, -0.3, -0.4];
    let angle = [0.0f32, 3.0, -1.0, 6.0];
    let omega = [10.0f32, -20.0, 0.0, 1.0e3];
    let radius = [0.001f32, 0.0015, 0.002, 0.0025];

    let mut fbb = FlatBufferBuilder::new();
    let args = plunge::ParticleFrameArgs {
        step: u64::MAX - 3,
        time_s: 0.123_456_789_012_345_6,
        id: Some(fbb.create_vector(&id)),
        x_m: Some(fbb.create_vector(&x)),
        y_m: Some(fbb.create_vector(&y)),
        vx_m_per_s: Some(fbb.create_vector(&vx)),
        vy_m_per_s: Some(fbb.create_vector(&vy)),
        angle_rad: Some(fbb.create_vector(&angle)),
        omega_rad_per_s: Some(fbb.create_vector(&omega)),
        radius_m: Some(fbb.create_vector(&radius)),
    };
    let root = plunge::ParticleFrame::create(&mut fbb, &args);
    plunge::finish_particle_frame_buffer(&mut fbb, root);

    let f = plunge::root_as_particle_frame(fbb.finished_data()).expect("valid ParticleFrame");
    assert_eq!(f.step(), u64::MAX - 3);
    assert_eq!(f.time_s(), 0.123_456_789_012_345_6);
    let get_u32 =
        |v: Option<flatbuffers::Vector<'_, u32>>| v.expect("present").iter().collect::<Vec<_>>();
    let get_f32 =
        |v: Option<flatbuffers::Vector<'_, f32>>| v.expect("present").iter().collect::<Vec<_>>();
    assert_eq!(get_u32(f.id()), id);
    assert_eq!(get_f32(f.x_m()), x);
    assert_eq!(get_f32(f.y_m()), y);
    assert_eq!(get_f32(f.vx_m_per_s()), vx);
    assert_eq!(get_f32(f.vy_m_per_s()), vy);
    assert_eq!(get_f32(f.angle_rad()), angle);
    assert_eq!(get_f32(f.omega_rad_per_s()), omega);
    assert_eq!(get_f32(f.radius_m()), radius);
}

#[test]
fn contact_forces_round_trip() {
    let forces = [
        plunge::ContactForce::new(0.6, -0.8, 1.0e-6, 2.5, -0.125, 3, 9),
        plunge::ContactForce::new(0.0, -1.0, 2.5e-7, 12.5, 0.5, 9, u32::MAX - 2),
    ];
    let mut fbb = FlatBufferBuilder::new();
    let args = plunge::ContactForcesArgs {
        step: 42,
        time_s: 0.75,
        forces: Some(fbb.create_vector(&forces)),
    };
    let root = plunge::ContactForces::create(&mut fbb, &args);
    plunge::finish_contact_forces_buffer(&mut fbb, root);

    let c = plunge::root_as_contact_forces(fbb.finished_data()).expect("valid ContactForces");
    assert_eq!((c.step(), c.time_s()), (42, 0.75));
    let got: Vec<plunge::ContactForce> = c.forces().expect("forces").iter().copied().collect();
    assert_eq!(got, forces);
    let wall = &got[1];
    assert_eq!((wall.first(), wall.second()), (9, u32::MAX - 2));
    assert_eq!((wall.normal_x(), wall.normal_y()), (0.0, -1.0));
    assert_eq!(
        (wall.overlap_m(), wall.normal_force_n(), wall.tangential_force_n()),
        (2.5e-7, 12.5, 0.5)
    );
}

#[test]
fn contact_events_round_trip() {
    let events = [
        plunge::ContactEvent::new(0.5, 0.01, -0.02, 0.6, -0.8, 1.0e-6, 0.0, 3, 9, 0),
        plunge::ContactEvent::new(0.75, 1.0, 2.0, 0.0, 1.0, 2.5e-7, 12.5, 9, u32::MAX - 2, 1),
    ];
    let mut fbb = FlatBufferBuilder::new();
    let args = plunge::ContactEventsArgs {
        step: 42,
        time_s: 0.75,
        events: Some(fbb.create_vector(&events)),
    };
    let root = plunge::ContactEvents::create(&mut fbb, &args);
    plunge::finish_contact_events_buffer(&mut fbb, root);

    let c = plunge::root_as_contact_events(fbb.finished_data()).expect("valid ContactEvents");
    assert_eq!((c.step(), c.time_s()), (42, 0.75));
    let got: Vec<plunge::ContactEvent> = c.events().expect("events").iter().copied().collect();
    assert_eq!(got, events);
    let wall = &got[1];
    assert_eq!(wall.time_s(), 0.75);
    assert_eq!((wall.point_x_m(), wall.point_y_m()), (1.0, 2.0));
    assert_eq!((wall.normal_x(), wall.normal_y()), (0.0, 1.0));
    assert_eq!(
        (wall.overlap_m(), wall.peak_normal_force_n()),
        (2.5e-7, 12.5)
    );
    assert_eq!(
        (wall.first(), wall.second(), wall.kind()),
        (9, 4_294_967_293, 1)
    );
    assert_eq!(u32::MAX - wall.second(), 2, "wall index");
}

#[test]
fn projectile_state_round_trip() {
    let mut fbb = FlatBufferBuilder::new();
    let args = plunge::ProjectileStateArgs {
        step: 1000,
        time_s: 1.0e-3,
        x_m: 0.05,
        y_m: 0.2,
        vx_m_per_s: 0.01,
        vy_m_per_s: -3.0,
        angle_rad: 0.25,
        omega_rad_per_s: -4.5,
        force_x_n: 0.125,
        force_y_n: 7.75,
        torque_n_m: -1.0e-4,
        contact_count: 6,
        depth_m: 0.012,
    };
    let root = plunge::ProjectileState::create(&mut fbb, &args);
    plunge::finish_projectile_state_buffer(&mut fbb, root);

    let p = plunge::root_as_projectile_state(fbb.finished_data()).expect("valid ProjectileState");
    assert_eq!((p.step(), p.time_s()), (1000, 1.0e-3));
    assert_eq!((p.x_m(), p.y_m()), (0.05, 0.2));
    assert_eq!((p.vx_m_per_s(), p.vy_m_per_s()), (0.01, -3.0));
    assert_eq!((p.angle_rad(), p.omega_rad_per_s()), (0.25, -4.5));
    assert_eq!(
        (p.force_x_n(), p.force_y_n(), p.torque_n_m()),
        (0.125, 7.75, -1.0e-4)
    );
    assert_eq!((p.contact_count(), p.depth_m()), (6, 0.012));
}

#[test]
fn energy_round_trip() {
    let mut fbb = FlatBufferBuilder::new();
    let args = plunge::EnergyArgs {
        step: 5,
        time_s: 2.5e-5,
        kinetic_j: 1.25,
        rotational_j: 0.5,
        gravitational_j: -3.75,
        elastic_j: 1.0e-3,
        dissipated_normal_j: 0.2,
        dissipated_friction_j: 0.3,
        balance_error_j: -1.0e-12,
        max_overlap_ratio: 0.01,
        contact_count: 1234,
        slept_j: 2.0e-9,
        lever_arm_work_j: -3.5e-8,
        contact_work_j: Some(-0.75),
        gravity_work_j: Some(1.0 / 3.0),
        half_kick_j: None,
    };
    let root = plunge::Energy::create(&mut fbb, &args);
    plunge::finish_energy_buffer(&mut fbb, root);

    let e = plunge::root_as_energy(fbb.finished_data()).expect("valid Energy");
    assert_eq!((e.step(), e.time_s()), (5, 2.5e-5));
    assert_eq!((e.kinetic_j(), e.rotational_j()), (1.25, 0.5));
    assert_eq!((e.gravitational_j(), e.elastic_j()), (-3.75, 1.0e-3));
    assert_eq!(
        (e.dissipated_normal_j(), e.dissipated_friction_j()),
        (0.2, 0.3)
    );
    assert_eq!(
        (e.balance_error_j(), e.max_overlap_ratio()),
        (-1.0e-12, 0.01)
    );
    assert_eq!((e.contact_count(), e.slept_j(), e.lever_arm_work_j()), (1234, 2.0e-9, -3.5e-8));
    assert_eq!((e.contact_work_j(), e.gravity_work_j(), e.half_kick_j()), (Some(-0.75), Some(1.0 / 3.0), None));
}

#[test]
fn checkpoint_round_trip_is_bit_exact() {
    // Values that f32 cannot hold, and signed zero / subnormal bit patterns.
    let col = |k: f64| -> Vec<f64> {
        vec![
            0.1 * k,
            -1.0 / 3.0 * k,
            1.0e-300 * k,
            -0.0,
            f64::MIN_POSITIVE / 4.0,
        ]
    };
    let springs = [
        plunge::Spring::new(0, 1, 1.0e-7),
        plunge::Spring::new(2, u32::MAX, -2.0e-9),
    ];
    let mut fbb = FlatBufferBuilder::new();
    // As plunge's encoder: a −0.0 equals a field's default 0.0, and left out it reads back +0.0.
    fbb.force_defaults(true);
    let open = [plunge::OpenContact::new(1, 3, 2.5e-3), plunge::OpenContact::new(2, u32::MAX - 1, f64::MIN_POSITIVE)];
    let open_contacts = Some(fbb.create_vector(&open));
    let impact = Some(plunge::ImpactMonitors::create(
        &mut fbb,
        &plunge::ImpactMonitorsArgs {
            first_contact_s: Some(1.0e-5),
            arrest_since_s: None,
            descent_over: true,
            max_depth_m: f64::NEG_INFINITY,
            time_of_max_depth_s: -0.0,
            peak_deceleration_m_per_s2: 1.0 / 3.0,
            max_overlap_ratio: 0.07,
            launch_total_energy_j: -1.0e-300,
            asleep_disc_steps: u64::MAX,
            rest_since_s: Some(2.5e-3),
            first_descent_max_depth_m: Some(-0.0),
            time_of_first_descent_max_depth_s: None,
        },
    ));
    let args = plunge::CheckpointArgs {
        step: 77,
        time_s: 7.7e-4,
        dt_s: 1.0e-5,
        projectile_index: 4,
        x_m: Some(fbb.create_vector(&col(1.0))),
        y_m: Some(fbb.create_vector(&col(2.0))),
        vx_m_per_s: Some(fbb.create_vector(&col(3.0))),
        vy_m_per_s: Some(fbb.create_vector(&col(4.0))),
        angle_rad: Some(fbb.create_vector(&col(5.0))),
        omega_rad_per_s: Some(fbb.create_vector(&col(6.0))),
        radius_m: Some(fbb.create_vector(&col(7.0))),
        mass_kg: Some(fbb.create_vector(&col(8.0))),
        force_x_n: Some(fbb.create_vector(&col(9.0))),
        force_y_n: Some(fbb.create_vector(&col(10.0))),
        torque_n_m: Some(fbb.create_vector(&col(11.0))),
        springs: Some(fbb.create_vector(&springs)),
        kinetic_j: 0.1,
        rotational_j: 0.2,
        gravitational_j: -0.3,
        elastic_j: 0.4,
        dissipated_normal_j: 0.5,
        dissipated_friction_j: 0.6,
        asleep: Some(fbb.create_vector(&[true, false, true, false, false])),
        calm_steps: Some(fbb.create_vector(&[0u32, 7, 0, u32::MAX, 1])),
        slept_j: 0.7,
        lever_arm_work_j: 0.25,
        impact,
        open_contacts,
        contact_work_j: Some(-0.0),
        gravity_work_j: Some(f64::MIN_POSITIVE / 4.0),
        half_kick_j: Some(1.0e-300),
    };
    let root = plunge::Checkpoint::create(&mut fbb, &args);
    plunge::finish_checkpoint_buffer(&mut fbb, root);

    let c = plunge::root_as_checkpoint(fbb.finished_data()).expect("valid Checkpoint");
    assert_eq!(
        (c.step(), c.time_s(), c.dt_s(), c.projectile_index()),
        (77, 7.7e-4, 1.0e-5, 4)
    );
    let bits = |v: Option<flatbuffers::Vector<'_, f64>>| -> Vec<u64> {
        v.expect("present").iter().map(f64::to_bits).collect()
    };
    let want = |k: f64| -> Vec<u64> { col(k).into_iter().map(f64::to_bits).collect() };
    assert_eq!(bits(c.x_m()), want(1.0));
    assert_eq!(bits(c.y_m()), want(2.0));
    assert_eq!(bits(c.vx_m_per_s()), want(3.0));
    assert_eq!(bits(c.vy_m_per_s()), want(4.0));
    assert_eq!(bits(c.angle_rad()), want(5.0));
    assert_eq!(bits(c.omega_rad_per_s()), want(6.0));
    assert_eq!(bits(c.radius_m()), want(7.0));
    assert_eq!(bits(c.mass_kg()), want(8.0));
    assert_eq!(bits(c.force_x_n()), want(9.0));
    assert_eq!(bits(c.force_y_n()), want(10.0));
    assert_eq!(bits(c.torque_n_m()), want(11.0));
    let got: Vec<(u32, u32, f64)> = c
        .springs()
        .expect("springs")
        .iter()
        .map(|s| (s.first(), s.second(), s.spring_m()))
        .collect();
    assert_eq!(got, [(0, 1, 1.0e-7), (2, u32::MAX, -2.0e-9)]);
    assert_eq!(
        (c.kinetic_j(), c.rotational_j(), c.gravitational_j()),
        (0.1, 0.2, -0.3)
    );
    assert_eq!(
        (
            c.elastic_j(),
            c.dissipated_normal_j(),
            c.dissipated_friction_j()
        ),
        (0.4, 0.5, 0.6)
    );
    let asleep: Vec<bool> = c.asleep().expect("asleep").iter().collect();
    let calm: Vec<u32> = c.calm_steps().expect("calm_steps").iter().collect();
    assert_eq!((asleep, calm, c.slept_j()), (vec![true, false, true, false, false], vec![0, 7, 0, u32::MAX, 1], 0.7));
    assert_eq!(c.lever_arm_work_j(), 0.25);
    let works = [c.contact_work_j(), c.gravity_work_j(), c.half_kick_j()].map(|x| x.map(f64::to_bits));
    assert_eq!(works, [Some((-0.0f64).to_bits()), Some((f64::MIN_POSITIVE / 4.0).to_bits()), Some(1.0e-300f64.to_bits())]);
    let open: Vec<(u32, u32, u64)> = c.open_contacts().expect("open contacts").iter().map(|o| (o.first(), o.second(), o.peak_normal_force_n().to_bits())).collect();
    assert_eq!(open, [(1, 3, 2.5e-3f64.to_bits()), (2, u32::MAX - 1, f64::MIN_POSITIVE.to_bits())]);
    let m = c.impact().expect("impact monitors");
    assert_eq!((m.first_contact_s(), m.arrest_since_s(), m.descent_over()), (Some(1.0e-5), None, true));
    let bits = [m.max_depth_m(), m.time_of_max_depth_s(), m.peak_deceleration_m_per_s2(), m.max_overlap_ratio(), m.launch_total_energy_j()].map(f64::to_bits);
    assert_eq!(bits, [f64::NEG_INFINITY, -0.0, 1.0 / 3.0, 0.07, -1.0e-300].map(f64::to_bits));
    assert_eq!(m.asleep_disc_steps(), u64::MAX);
    assert_eq!((m.rest_since_s(), m.first_descent_max_depth_m().map(f64::to_bits), m.time_of_first_descent_max_depth_s()), (Some(2.5e-3), Some((-0.0f64).to_bits()), None));
}

#[test]
fn checkpoint_without_projectile_reads_minus_one() {
    let mut fbb = FlatBufferBuilder::new();
    let root = plunge::Checkpoint::create(&mut fbb, &plunge::CheckpointArgs::default());
    fbb.finish(root, None);
    let c = plunge::root_as_checkpoint(fbb.finished_data()).expect("valid Checkpoint");
    assert_eq!(c.projectile_index(), -1);
    assert!(c.x_m().is_none());
}

// ---------------------------------------------------------------------------
// (c) a Foxglove SceneUpdate with two spheres

fn sphere<'a>(
    fbb: &mut FlatBufferBuilder<'a>,
    (x, y, d): (f64, f64, f64),
    (r, g, b, a): (f64, f64, f64, f64),
) -> flatbuffers::WIPOffset<foxglove::SpherePrimitive<'a>> {
    let position = foxglove::Vector3::create(fbb, &foxglove::Vector3Args { x, y, z: 0.0 });
    let orientation = foxglove::Quaternion::create(fbb, &foxglove::QuaternionArgs::default());
    let pose = foxglove::Pose::create(
        fbb,
        &foxglove::PoseArgs {
            position: Some(position),
            orientation: Some(orientation),
        },
    );
    let size = foxglove::Vector3::create(fbb, &foxglove::Vector3Args { x: d, y: d, z: d });
    let color = foxglove::Color::create(fbb, &foxglove::ColorArgs { r, g, b, a });
    foxglove::SpherePrimitive::create(
        fbb,
        &foxglove::SpherePrimitiveArgs {
            pose: Some(pose),
            size: Some(size),
            color: Some(color),
        },
    )
}

#[test]
fn scene_update_with_two_spheres_round_trip() {
    let mut fbb = FlatBufferBuilder::new();
    let s0 = sphere(&mut fbb, (0.01, 0.02, 0.002), (1.0, 0.5, 0.0, 1.0));
    let s1 = sphere(&mut fbb, (-0.03, 0.04, 0.003), (0.0, 0.0, 1.0, 0.25));
    let spheres = fbb.create_vector(&[s0, s1]);
    let frame_id = fbb.create_string("world");
    let id = fbb.create_string("particles");
    let key = fbb.create_string("count");
    let value = fbb.create_string("2");
    let kv = foxglove::KeyValuePair::create(
        &mut fbb,
        &foxglove::KeyValuePairArgs {
            key: Some(key),
            value: Some(value),
        },
    );
    let metadata = fbb.create_vector(&[kv]);
    let timestamp = foxglove::Time::new(12, 500_000_000);
    let lifetime = foxglove::Duration::new(0, 0);
    let entity = foxglove::SceneEntity::create(
        &mut fbb,
        &foxglove::SceneEntityArgs {
            timestamp: Some(&timestamp),
            frame_id: Some(frame_id),
            id: Some(id),
            lifetime: Some(&lifetime),
            frame_locked: true,
            metadata: Some(metadata),
            spheres: Some(spheres),
            ..Default::default()
        },
    );
    let deletion = foxglove::SceneEntityDeletion::create(
        &mut fbb,
        &foxglove::SceneEntityDeletionArgs {
            timestamp: Some(&timestamp),
            type_: foxglove::SceneEntityDeletionType::ALL,
            id: None,
        },
    );
    let deletions = fbb.create_vector(&[deletion]);
    let entities = fbb.create_vector(&[entity]);
    let root = foxglove::SceneUpdate::create(
        &mut fbb,
        &foxglove::SceneUpdateArgs {
            deletions: Some(deletions),
            entities: Some(entities),
        },
    );
    foxglove::finish_scene_update_buffer(&mut fbb, root);

    let update = foxglove::root_as_scene_update(fbb.finished_data()).expect("valid SceneUpdate");
    let deletions = update.deletions().expect("deletions");
    assert_eq!(deletions.len(), 1);
    assert_eq!(
        deletions.get(0).type_(),
        foxglove::SceneEntityDeletionType::ALL
    );
    let entities = update.entities().expect("entities");
    assert_eq!(entities.len(), 1);
    let e = entities.get(0);
    let t = e.timestamp().expect("timestamp");
    assert_eq!((t.sec(), t.nsec()), (12, 500_000_000));
    assert_eq!(
        (e.frame_id(), e.id(), e.frame_locked()),
        (Some("world"), Some("particles"), true)
    );
    let kv = e.metadata().expect("metadata").get(0);
    assert_eq!((kv.key(), kv.value()), (Some("count"), Some("2")));
    assert!(e.cubes().is_none() && e.lines().is_none());
    let spheres = e.spheres().expect("spheres");
    assert_eq!(spheres.len(), 2);
    let read = |s: foxglove::SpherePrimitive<'_>| {
        let pose = s.pose().expect("pose");
        let p = pose.position().expect("position");
        let q = pose.orientation().expect("orientation");
        let size = s.size().expect("size");
        let c = s.color().expect("color");
        (
            (p.x(), p.y(), p.z()),
            (q.x(), q.y(), q.z(), q.w()),
            (size.x(), size.y(), size.z()),
            (c.r(), c.g(), c.b(), c.a()),
        )
    };
    assert_eq!(
        read(spheres.get(0)),
        (
            (0.01, 0.02, 0.0),
            (0.0, 0.0, 0.0, 1.0),
            (0.002, 0.002, 0.002),
            (1.0, 0.5, 0.0, 1.0)
        )
    );
    assert_eq!(
        read(spheres.get(1)),
        (
            (-0.03, 0.04, 0.0),
            (0.0, 0.0, 0.0, 1.0),
            (0.003, 0.003, 0.003),
            (0.0, 0.0, 1.0, 0.25)
        )
    );
}

// ---------------------------------------------------------------------------
// (d) the .bfbs files as reflection schemas

#[test]
fn bfbs_root_table_is_the_schema_name() {
    for info in schema::all() {
        assert!(
            reflection::schema_buffer_has_identifier(info.bfbs),
            "{}: no BFBS identifier",
            info.name
        );
        let s = parse(info);
        let root = s
            .root_table()
            .unwrap_or_else(|| panic!("{}: no root table", info.name));
        assert_eq!(root.name(), info.name);
        assert!(!root.is_struct());
    }
}

/// A scalar base type in .fbs spelling.
fn base_name(b: BaseType) -> &'static str {
    match b {
        BaseType::Bool => "bool",
        BaseType::Byte => "int8",
        BaseType::UByte => "uint8",
        BaseType::Short => "int16",
        BaseType::UShort => "uint16",
        BaseType::Int => "int32",
        BaseType::UInt => "uint32",
        BaseType::Long => "int64",
        BaseType::ULong => "uint64",
        BaseType::Float => "float",
        BaseType::Double => "double",
        BaseType::String => "string",
        other => panic!("unexpected base type {other:?}"),
    }
}

/// A field's type in .fbs spelling, e.g. `double`, `[uint32]`, `foxglove.Pose`, `foxglove.LogLevel`.
fn type_name(s: &reflection::Schema<'_>, t: reflection::Type<'_>) -> String {
    let one = |b: BaseType| -> String {
        match (b, usize::try_from(t.index())) {
            (BaseType::Obj, Ok(i)) => s.objects().get(i).name().to_owned(),
            (_, Ok(i)) => s.enums().get(i).name().to_owned(),
            (_, Err(_)) => base_name(b).to_owned(),
        }
    };
    match t.base_type() {
        BaseType::Vector => format!("[{}]", one(t.element())),
        b => one(b),
    }
}

/// `name:type` (with ` = default` for a non-zero scalar default) of each field, in id order.
fn describe(s: &reflection::Schema<'_>, o: &reflection::Object<'_>) -> Vec<String> {
    let mut fields: Vec<_> = o.fields().iter().collect();
    fields.sort_by_key(|f| f.id());
    fields
        .iter()
        .enumerate()
        .map(|(i, f)| {
            assert_eq!(
                usize::from(f.id()),
                i,
                "{}: field ids are not dense",
                o.name()
            );
            let t = type_name(s, f.type_());
            let default = match f.type_().base_type() {
                BaseType::Float | BaseType::Double if f.default_real() != 0.0 => {
                    format!(" = {:?}", f.default_real())
                }
                BaseType::Vector | BaseType::Obj | BaseType::String => String::new(),
                _ if f.default_integer() != 0 => format!(" = {}", f.default_integer()),
                _ => String::new(),
            };
            format!("{}:{t}{default}", f.name())
        })
        .collect()
}

fn objects_of(info: &SchemaInfo, namespace: &str) -> BTreeMap<String, Vec<String>> {
    let s = parse(info);
    s.objects()
        .iter()
        .filter(|o| o.name().starts_with(namespace))
        .map(|o| (o.name().to_owned(), describe(&s, &o)))
        .collect()
}

fn enums_of(info: &SchemaInfo) -> BTreeMap<String, Vec<String>> {
    let s = parse(info);
    s.enums()
        .iter()
        .map(|e| {
            // The underlying type's index names the enum itself: take its base type only.
            let underlying = base_name(e.underlying_type().base_type());
            let mut values: Vec<String> = vec![format!(": {underlying}")];
            values.extend(
                e.values()
                    .iter()
                    .map(|v| format!("{}={}", v.name(), v.value())),
            );
            (e.name().to_owned(), values)
        })
        .collect()
}

/// Foxglove's published FlatBuffers schemas (foxglove/foxglove-sdk,
/// schemas/flatbuffer/*.fbs): field names, types and defaults in vtable-id order.
/// A mismatch here means Foxglove could no longer read our messages.
const FOXGLOVE_OBJECTS: &[(&str, &[&str])] = &[
    ("foxglove.Time", &["sec:uint32", "nsec:uint32"]),
    ("foxglove.Duration", &["sec:int32", "nsec:int32"]),
    ("foxglove.Vector3", &["x:double", "y:double", "z:double"]),
    ("foxglove.Point3", &["x:double", "y:double", "z:double"]),
    (
        "foxglove.Quaternion",
        &["x:double", "y:double", "z:double", "w:double = 1.0"],
    ),
    (
        "foxglove.Pose",
        &[
            "position:foxglove.Vector3",
            "orientation:foxglove.Quaternion",
        ],
    ),
    (
        "foxglove.Color",
        &[
            "r:double = 1.0",
            "g:double = 1.0",
            "b:double = 1.0",
            "a:double = 1.0",
        ],
    ),
    ("foxglove.KeyValuePair", &["key:string", "value:string"]),
    (
        "foxglove.ArrowPrimitive",
        &[
            "pose:foxglove.Pose",
            "shaft_length:double",
            "shaft_diameter:double",
            "head_length:double",
            "head_diameter:double",
            "color:foxglove.Color",
        ],
    ),
    (
        "foxglove.CubePrimitive",
        &[
            "pose:foxglove.Pose",
            "size:foxglove.Vector3",
            "color:foxglove.Color",
        ],
    ),
    (
        "foxglove.SpherePrimitive",
        &[
            "pose:foxglove.Pose",
            "size:foxglove.Vector3",
            "color:foxglove.Color",
        ],
    ),
    (
        "foxglove.CylinderPrimitive",
        &[
            "pose:foxglove.Pose",
            "size:foxglove.Vector3",
            "bottom_scale:double",
            "top_scale:double",
            "color:foxglove.Color",
        ],
    ),
    (
        "foxglove.LinePrimitive",
        &[
            "type:foxglove.LineType",
            "pose:foxglove.Pose",
            "thickness:double",
            "scale_invariant:bool",
            "points:[foxglove.Point3]",
            "color:foxglove.Color",
            "colors:[foxglove.Color]",
            "indices:[uint32]",
        ],
    ),
    (
        "foxglove.TriangleListPrimitive",
        &[
            "pose:foxglove.Pose",
            "points:[foxglove.Point3]",
            "color:foxglove.Color",
            "colors:[foxglove.Color]",
            "indices:[uint32]",
        ],
    ),
    (
        "foxglove.TextPrimitive",
        &[
            "pose:foxglove.Pose",
            "billboard:bool",
            "font_size:double",
            "scale_invariant:bool",
            "color:foxglove.Color",
            "text:string",
        ],
    ),
    (
        "foxglove.ModelPrimitive",
        &[
            "pose:foxglove.Pose",
            "scale:foxglove.Vector3",
            "color:foxglove.Color",
            "override_color:bool",
            "url:string",
            "media_type:string",
            "data:[uint8]",
        ],
    ),
    (
        "foxglove.SceneEntityDeletion",
        &[
            "timestamp:foxglove.Time",
            "type:foxglove.SceneEntityDeletionType",
            "id:string",
        ],
    ),
    (
        "foxglove.SceneEntity",
        &[
            "timestamp:foxglove.Time",
            "frame_id:string",
            "id:string",
            "lifetime:foxglove.Duration",
            "frame_locked:bool",
            "metadata:[foxglove.KeyValuePair]",
            "arrows:[foxglove.ArrowPrimitive]",
            "cubes:[foxglove.CubePrimitive]",
            "spheres:[foxglove.SpherePrimitive]",
            "cylinders:[foxglove.CylinderPrimitive]",
            "lines:[foxglove.LinePrimitive]",
            "triangles:[foxglove.TriangleListPrimitive]",
            "texts:[foxglove.TextPrimitive]",
            "models:[foxglove.ModelPrimitive]",
        ],
    ),
    (
        "foxglove.SceneUpdate",
        &[
            "deletions:[foxglove.SceneEntityDeletion]",
            "entities:[foxglove.SceneEntity]",
        ],
    ),
    (
        "foxglove.FrameTransform",
        &[
            "timestamp:foxglove.Time",
            "parent_frame_id:string",
            "child_frame_id:string",
            "translation:foxglove.Vector3",
            "rotation:foxglove.Quaternion",
        ],
    ),
    (
        "foxglove.Log",
        &[
            "timestamp:foxglove.Time",
            "level:foxglove.LogLevel",
            "message:string",
            "name:string",
            "file:string",
            "line:uint32",
        ],
    ),
];

const FOXGLOVE_ENUMS: &[(&str, &[&str])] = &[
    (
        "foxglove.LineType",
        &[": uint8", "LINE_STRIP=0", "LINE_LOOP=1", "LINE_LIST=2"],
    ),
    (
        "foxglove.SceneEntityDeletionType",
        &[": uint8", "MATCHING_ID=0", "ALL=1"],
    ),
    (
        "foxglove.LogLevel",
        &[
            ": uint8",
            "UNKNOWN=0",
            "DEBUG=1",
            "INFO=2",
            "WARNING=3",
            "ERROR=4",
            "FATAL=5",
        ],
    ),
];

#[test]
fn foxglove_schemas_match_the_published_ones() {
    let expected: BTreeMap<String, Vec<String>> = FOXGLOVE_OBJECTS
        .iter()
        .map(|(n, f)| ((*n).to_owned(), f.iter().map(|s| (*s).to_owned()).collect()))
        .collect();
    let expected_enums: BTreeMap<String, Vec<String>> = FOXGLOVE_ENUMS
        .iter()
        .map(|(n, v)| ((*n).to_owned(), v.iter().map(|s| (*s).to_owned()).collect()))
        .collect();
    let mut seen = BTreeSet::new();
    for info in [schema::SCENE_UPDATE, schema::FRAME_TRANSFORM, schema::LOG] {
        for (name, fields) in objects_of(&info, "foxglove.") {
            let want = expected
                .get(&name)
                .unwrap_or_else(|| panic!("{}: unexpected object {name}", info.name));
            assert_eq!(&fields, want, "{}: fields of {name}", info.name);
            seen.insert(name);
        }
        for (name, values) in enums_of(&info) {
            let want = expected_enums
                .get(&name)
                .unwrap_or_else(|| panic!("{}: unexpected enum {name}", info.name));
            assert_eq!(&values, want, "{}: enum {name}", info.name);
        }
    }
    let all: BTreeSet<String> = expected.keys().cloned().collect();
    assert_eq!(seen, all, "every Foxglove type we need is in some .bfbs");

    // Time and Duration are structs (8 bytes), the rest tables.
    let s = parse(&schema::SCENE_UPDATE);
    for o in s.objects().iter() {
        let is_struct = matches!(o.name(), "foxglove.Time" | "foxglove.Duration");
        assert_eq!(o.is_struct(), is_struct, "{}", o.name());
        if is_struct {
            assert_eq!(o.bytesize(), 8, "{}", o.name());
        }
    }
}

#[test]
fn plunge_struct_layouts() {
    let events = parse(&schema::CONTACT_EVENTS);
    let event = events
        .objects()
        .iter()
        .find(|o| o.name() == "plunge.ContactEvent")
        .expect("ContactEvent");
    assert!(event.is_struct());
    // 7 doubles, 2 uint32, 1 ubyte, padded to a multiple of 8.
    assert_eq!(event.bytesize(), 72);
    assert_eq!(std::mem::size_of::<plunge::ContactEvent>(), 72);

    let forces = parse(&schema::CONTACT_FORCES);
    let force = forces
        .objects()
        .iter()
        .find(|o| o.name() == "plunge.ContactForce")
        .expect("ContactForce");
    assert!(force.is_struct());
    // 5 doubles and 2 uint32, no padding.
    assert_eq!(force.bytesize(), 48);
    assert_eq!(std::mem::size_of::<plunge::ContactForce>(), 48);

    let checkpoint = parse(&schema::CHECKPOINT);
    let spring = checkpoint
        .objects()
        .iter()
        .find(|o| o.name() == "plunge.Spring")
        .expect("Spring");
    assert!(spring.is_struct());
    assert_eq!(spring.bytesize(), 16);
    assert_eq!(std::mem::size_of::<plunge::Spring>(), 16);
}

#[test]
fn plunge_fields_are_documented_with_units() {
    for info in &schema::all()[..6] {
        let s = parse(info);
        for o in s.objects().iter() {
            assert!(
                o.name().starts_with("plunge."),
                "{}: {}",
                info.name,
                o.name()
            );
            assert!(
                o.documentation().is_some_and(|d| !d.is_empty()),
                "{} has no doc comment",
                o.name()
            );
            for f in o.fields().iter() {
                let doc: Vec<&str> = f
                    .documentation()
                    .map(|d| d.iter().collect())
                    .unwrap_or_default();
                let doc = doc.join(" ");
                assert!(
                    !doc.trim().is_empty(),
                    "{}.{} has no doc comment",
                    o.name(),
                    f.name()
                );
                let t = f.type_();
                let numeric = match t.base_type() {
                    BaseType::Vector => t.element() != BaseType::Obj,
                    b => b != BaseType::Obj && b != BaseType::String,
                };
                if numeric {
                    assert!(
                        doc.trim_end().ends_with(").") && doc.contains('('),
                        "{}.{}: doc comment does not end with its unit in parentheses: {doc:?}",
                        o.name(),
                        f.name()
                    );
                }
            }
        }
    }
}

#[test]
fn schema_files_exist_where_documented() {
    for f in [
        "generate.sh",
        "README.md",
        ".gitattributes",
        "fbs/plunge/ParticleFrame.fbs",
    ] {
        assert!(Path::new(&schemas_dir().join(f)).exists(), "{f}");
    }
}
