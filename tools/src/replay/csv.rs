//! CSV output of one topic: a header, then one row per array element (disc, event, body)
//! or per message for scalar tables.
//!
//! CSV needs one table shape, so it takes exactly one topic (select it with `-y '^/energy$'`).
//! Every row starts with `log_time_ns,sequence`. Rows per schema:
//!
//! | schema | one row per | columns after the envelope |
//! |---|---|---|
//! | `plunge.ParticleFrame` | disc | `step,time_s,id,x_m,…,radius_m` |
//! | `plunge.ContactEvents` | event | `step,time_s,event_time_s,point_x_m,…,first,second,wall,kind` |
//! | `plunge.ContactForces` | contact | `step,time_s,first,second,wall,normal_x,…,tangential_force_n` |
//! | `plunge.ProjectileState`, `plunge.Energy` | message | every field |
//! | `plunge.Checkpoint` | body | `step,time_s,dt_s,projectile_index,body,x_m,…,torque_n_m` (springs and ledger: JSON only) |
//! | `foxglove.SceneUpdate` | entity | `entity,frame_id,sphere_count,cube_count,other_primitive_count` |
//! | `foxglove.FrameTransform`, `foxglove.Log` | message | every field, time stamps as `_sec,_nsec` |
//!
//! Numbers use Rust's shortest round-trip text (`{:?}`: f32 columns as the shortest text that
//! reads back to the same f32, exponents for very small or large values, `NaN`, `inf`); text
//! fields are quoted when needed (RFC 4180, by the `csv` crate's writer).

use std::io::Write;

use super::decoded::{Decoded, DecodedMessage, Time};
use super::{ReplayError, Result};

/// Writes decoded messages of a single topic as one CSV table.
#[derive(Debug, Default)]
pub struct CsvWriter {
    topic: Option<String>,
}

/// A CSV table fragment: its column names and rows.
type Table = (Vec<&'static str>, Vec<Vec<String>>);

fn num(v: impl std::fmt::Debug) -> String {
    format!("{v:?}")
}

/// A number, or an empty field when the recording has none.
fn opt_num(v: Option<f64>) -> String {
    v.map_or(String::new(), num)
}

fn int(v: impl std::fmt::Display) -> String {
    v.to_string()
}

/// A text field (the writer quotes it if it needs it).
fn text(v: &str) -> String {
    v.to_string()
}

fn opt_text(v: &Option<String>) -> String {
    text(v.as_deref().unwrap_or(""))
}

fn stamp(t: Option<Time>) -> [String; 2] {
    t.map_or([String::new(), String::new()], |t| [int(t.sec), int(t.nsec)])
}

/// The columns and rows of one message (without the envelope columns).
pub fn table(message: &Decoded) -> Table {
    match message {
        Decoded::ParticleFrame(f) => (
            vec!["step", "time_s", "id", "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s", "radius_m"],
            (0..f.len())
                .map(|i| {
                    let col = |c: &[f32]| c.get(i).map_or_else(String::new, |v| num(*v));
                    vec![
                        int(f.step),
                        num(f.time_s),
                        int(f.id[i]),
                        col(&f.x_m),
                        col(&f.y_m),
                        col(&f.vx_m_per_s),
                        col(&f.vy_m_per_s),
                        col(&f.angle_rad),
                        col(&f.omega_rad_per_s),
                        col(&f.radius_m),
                    ]
                })
                .collect(),
        ),
        Decoded::ContactEvents(c) => (
            vec![
                "step",
                "time_s",
                "event_time_s",
                "point_x_m",
                "point_y_m",
                "normal_x",
                "normal_y",
                "overlap_m",
                "peak_normal_force_n",
                "first",
                "second",
                "wall",
                "kind",
            ],
            c.events
                .iter()
                .map(|e| {
                    vec![
                        int(c.step),
                        num(c.time_s),
                        num(e.time_s),
                        num(e.point_x_m),
                        num(e.point_y_m),
                        num(e.normal_x),
                        num(e.normal_y),
                        num(e.overlap_m),
                        num(e.peak_normal_force_n),
                        int(e.first),
                        int(e.second),
                        e.wall.map_or_else(String::new, int),
                        e.kind.to_string(),
                    ]
                })
                .collect(),
        ),
        Decoded::ContactForces(c) => (
            vec![
                "step",
                "time_s",
                "first",
                "second",
                "wall",
                "normal_x",
                "normal_y",
                "overlap_m",
                "normal_force_n",
                "tangential_force_n",
            ],
            c.forces
                .iter()
                .map(|f| {
                    vec![
                        int(c.step),
                        num(c.time_s),
                        int(f.first),
                        int(f.second),
                        f.wall.map_or_else(String::new, int),
                        num(f.normal_x),
                        num(f.normal_y),
                        num(f.overlap_m),
                        num(f.normal_force_n),
                        num(f.tangential_force_n),
                    ]
                })
                .collect(),
        ),
        Decoded::ProjectileState(s) => (
            vec![
                "step",
                "time_s",
                "x_m",
                "y_m",
                "vx_m_per_s",
                "vy_m_per_s",
                "angle_rad",
                "omega_rad_per_s",
                "force_x_n",
                "force_y_n",
                "torque_n_m",
                "contact_count",
                "depth_m",
            ],
            vec![vec![
                int(s.step),
                num(s.time_s),
                num(s.x_m),
                num(s.y_m),
                num(s.vx_m_per_s),
                num(s.vy_m_per_s),
                num(s.angle_rad),
                num(s.omega_rad_per_s),
                num(s.force_x_n),
                num(s.force_y_n),
                num(s.torque_n_m),
                int(s.contact_count),
                num(s.depth_m),
            ]],
        ),
        Decoded::Energy(e) => (
            vec![
                "step",
                "time_s",
                "kinetic_j",
                "rotational_j",
                "gravitational_j",
                "elastic_j",
                "dissipated_normal_j",
                "dissipated_friction_j",
                "slept_j",
                "lever_arm_work_j",
                "balance_error_j",
                "max_overlap_ratio",
                "contact_count",
                "contact_work_j",
                "gravity_work_j",
                "half_kick_j",
            ],
            vec![vec![
                int(e.step),
                num(e.time_s),
                num(e.kinetic_j),
                num(e.rotational_j),
                num(e.gravitational_j),
                num(e.elastic_j),
                num(e.dissipated_normal_j),
                num(e.dissipated_friction_j),
                num(e.slept_j),
                num(e.lever_arm_work_j),
                num(e.balance_error_j),
                num(e.max_overlap_ratio),
                int(e.contact_count),
                opt_num(e.contact_work_j),
                opt_num(e.gravity_work_j),
                opt_num(e.half_kick_j),
            ]],
        ),
        Decoded::Checkpoint(c) => (
            vec![
                "step",
                "time_s",
                "dt_s",
                "projectile_index",
                "body",
                "x_m",
                "y_m",
                "vx_m_per_s",
                "vy_m_per_s",
                "angle_rad",
                "omega_rad_per_s",
                "radius_m",
                "mass_kg",
                "force_x_n",
                "force_y_n",
                "torque_n_m",
            ],
            (0..c.x_m.len())
                .map(|i| {
                    let col = |v: &[f64]| v.get(i).map_or_else(String::new, |v| num(*v));
                    vec![
                        int(c.step),
                        num(c.time_s),
                        num(c.dt_s),
                        int(c.projectile_index),
                        int(i),
                        col(&c.x_m),
                        col(&c.y_m),
                        col(&c.vx_m_per_s),
                        col(&c.vy_m_per_s),
                        col(&c.angle_rad),
                        col(&c.omega_rad_per_s),
                        col(&c.radius_m),
                        col(&c.mass_kg),
                        col(&c.force_x_n),
                        col(&c.force_y_n),
                        col(&c.torque_n_m),
                    ]
                })
                .collect(),
        ),
        Decoded::SceneUpdate(u) => (
            vec!["entity", "frame_id", "sphere_count", "cube_count", "other_primitive_count"],
            u.entities
                .iter()
                .map(|e| {
                    vec![
                        opt_text(&e.id),
                        opt_text(&e.frame_id),
                        int(e.sphere_count),
                        int(e.cube_count),
                        int(e.other_primitive_count),
                    ]
                })
                .collect(),
        ),
        Decoded::FrameTransform(t) => {
            let tr = t.translation.unwrap_or_default();
            let q = t.rotation.unwrap_or_default();
            let [sec, nsec] = stamp(t.timestamp);
            (
                vec![
                    "timestamp_sec",
                    "timestamp_nsec",
                    "parent_frame_id",
                    "child_frame_id",
                    "translation_x",
                    "translation_y",
                    "translation_z",
                    "rotation_x",
                    "rotation_y",
                    "rotation_z",
                    "rotation_w",
                ],
                vec![vec![
                    sec,
                    nsec,
                    opt_text(&t.parent_frame_id),
                    opt_text(&t.child_frame_id),
                    num(tr.x),
                    num(tr.y),
                    num(tr.z),
                    num(q.x),
                    num(q.y),
                    num(q.z),
                    num(q.w),
                ]],
            )
        }
        Decoded::Log(l) => {
            let [sec, nsec] = stamp(l.timestamp);
            (
                vec!["timestamp_sec", "timestamp_nsec", "level", "name", "message", "file", "line"],
                vec![vec![
                    sec,
                    nsec,
                    l.level.clone(),
                    opt_text(&l.name),
                    opt_text(&l.message),
                    opt_text(&l.file),
                    int(l.line),
                ]],
            )
        }
        Decoded::Undecoded(u) => (
            vec!["schema", "message_encoding", "size_bytes"],
            vec![vec![text(&u.schema), text(&u.message_encoding), int(u.size_bytes)]],
        ),
    }
}

impl CsvWriter {
    /// A writer that has written nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes `message`'s rows, preceded by the header for the first message; fails on a
    /// message from a second topic.
    pub fn write(&mut self, out: &mut impl Write, message: &DecodedMessage) -> Result<()> {
        let io = |source| ReplayError::Io { path: "output".into(), source };
        let csv_error = |e: csv::Error| match e.into_kind() {
            csv::ErrorKind::Io(source) => io(source),
            other => ReplayError::Invalid(format!("writing CSV: {other:?}")),
        };
        let (columns, rows) = table(&message.message);
        let mut writer = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(&mut *out);
        match &self.topic {
            Some(topic) if *topic != message.topic => {
                return Err(ReplayError::Invalid(format!(
                    "--csv takes a single topic, but the selection holds {topic} and {}: select one with -y '^{}$'",
                    message.topic, topic
                )))
            }
            Some(_) => {}
            None => {
                writer.write_record(["log_time_ns", "sequence"].into_iter().chain(columns.iter().copied())).map_err(csv_error)?;
                self.topic = Some(message.topic.clone());
            }
        }
        let envelope = [message.log_time_ns.to_string(), message.sequence.to_string()];
        for row in rows {
            writer.write_record(envelope.iter().chain(&row)).map_err(csv_error)?;
        }
        writer.flush().map_err(io)
    }
}
