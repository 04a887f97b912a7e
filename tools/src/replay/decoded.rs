//! Decoded messages: owned copies of every recorded table, with the schemas' field names.
//!
//! Serialised to JSON (see [`super::jsonl`]) these keep the schema's field names; f64 values
//! are exact, f32 arrays are widened to f64 (the exact value stored, e.g. `0.1f32` prints as
//! `0.10000000149011612`), and non-finite numbers become `null` (JSON has no NaN).

use serde::{Serialize, Serializer};

/// Serialises f32 values as the f64 they widen to (exact), not as their shortest f32 text.
fn widen<S: Serializer>(values: &[f32], serializer: S) -> Result<S::Ok, S::Error> {
    serializer.collect_seq(values.iter().map(|v| f64::from(*v)))
}

/// `second` values at or above this are walls (`4294967295 − wall_index`); no bed has this
/// many particles, and no box that many walls.
pub const FIRST_WALL_CODE: u32 = u32::MAX - 1023;

/// The wall index encoded in a `second` body index, if it names a wall.
pub fn wall_index(second: u32) -> Option<u32> {
    (second >= FIRST_WALL_CODE).then(|| u32::MAX - second)
}

/// Serialises a time in ns as `mcap cat --json` does: decimal seconds with all nine digits
/// of the nanoseconds (`1.000250000`), exact.
fn decimal_seconds<S: Serializer>(ns: &u64, serializer: S) -> Result<S::Ok, S::Error> {
    let text = format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000);
    serde_json::value::RawValue::from_string(text).map_err(serde::ser::Error::custom)?.serialize(serializer)
}

/// One decoded message with its MCAP envelope, serialised with the names `mcap cat --json`
/// gives it: `topic`, `sequence`, `log_time`, `publish_time` (decimal seconds), `data`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DecodedMessage {
    /// Channel topic.
    pub topic: String,
    /// Per-channel sequence number.
    pub sequence: u32,
    /// Log time (ns; simulated time × `viewer_time_scale`).
    #[serde(rename = "log_time", serialize_with = "decimal_seconds")]
    pub log_time_ns: u64,
    /// Publish time (ns; plunge writes the log time).
    #[serde(rename = "publish_time", serialize_with = "decimal_seconds")]
    pub publish_time_ns: u64,
    /// The payload.
    #[serde(rename = "data")]
    pub message: Decoded,
}

/// A decoded payload, one variant per schema (serialised without a tag: the topic says
/// which it is).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Decoded {
    /// `plunge.ParticleFrame`.
    ParticleFrame(ParticleFrame),
    /// `plunge.ContactEvents`.
    ContactEvents(ContactEvents),
    /// `plunge.ContactForces`.
    ContactForces(ContactForces),
    /// `plunge.ProjectileState`.
    ProjectileState(ProjectileState),
    /// `plunge.Energy`.
    Energy(Energy),
    /// `plunge.Checkpoint`.
    Checkpoint(Checkpoint),
    /// `foxglove.SceneUpdate`.
    SceneUpdate(SceneUpdate),
    /// `foxglove.FrameTransform`.
    FrameTransform(FrameTransform),
    /// `foxglove.Log`.
    Log(Log),
    /// A schema this tool does not know: only its name and size.
    Undecoded(Undecoded),
}

/// `plunge.ParticleFrame`: every disc at one step (f32 columns, parallel).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ParticleFrame {
    /// Step (steps).
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Particle identifiers.
    pub id: Vec<u32>,
    /// Centre x (m).
    #[serde(serialize_with = "widen")]
    pub x_m: Vec<f32>,
    /// Centre y, +y up (m).
    #[serde(serialize_with = "widen")]
    pub y_m: Vec<f32>,
    /// Velocity x (m/s).
    #[serde(serialize_with = "widen")]
    pub vx_m_per_s: Vec<f32>,
    /// Velocity y (m/s).
    #[serde(serialize_with = "widen")]
    pub vy_m_per_s: Vec<f32>,
    /// Angle, counter-clockwise (rad).
    #[serde(serialize_with = "widen")]
    pub angle_rad: Vec<f32>,
    /// Angular velocity, counter-clockwise (rad/s).
    #[serde(serialize_with = "widen")]
    pub omega_rad_per_s: Vec<f32>,
    /// Radius (m).
    #[serde(serialize_with = "widen")]
    pub radius_m: Vec<f32>,
}

impl ParticleFrame {
    /// Number of discs (the length of `id`).
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether the frame has no disc.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Checks that every column has one value per disc.
    pub fn check_columns(&self) -> Result<(), String> {
        let n = self.id.len();
        let columns = [
            ("x_m", self.x_m.len()),
            ("y_m", self.y_m.len()),
            ("vx_m_per_s", self.vx_m_per_s.len()),
            ("vy_m_per_s", self.vy_m_per_s.len()),
            ("angle_rad", self.angle_rad.len()),
            ("omega_rad_per_s", self.omega_rad_per_s.len()),
            ("radius_m", self.radius_m.len()),
        ];
        match columns.iter().find(|(_, len)| *len != n) {
            Some((name, len)) => Err(format!("ParticleFrame column {name} has {len} values, id has {n}")),
            None => Ok(()),
        }
    }

    /// Speed of disc `i` (m/s).
    pub fn speed(&self, i: usize) -> f64 {
        f64::from(self.vx_m_per_s[i]).hypot(f64::from(self.vy_m_per_s[i]))
    }
}

/// One contact beginning or ending (`plunge.ContactEvent`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactEvent {
    /// Time of the event (s).
    pub time_s: f64,
    /// Contact point x (m).
    pub point_x_m: f64,
    /// Contact point y (m).
    pub point_y_m: f64,
    /// Unit normal x, from `first` to `second`.
    pub normal_x: f64,
    /// Unit normal y, from `first` to `second`.
    pub normal_y: f64,
    /// Overlap at the event (m).
    pub overlap_m: f64,
    /// Largest normal force over the contact so far (N).
    pub peak_normal_force_n: f64,
    /// First particle index.
    pub first: u32,
    /// Second particle index, or `4294967295 − wall_index` for a wall.
    pub second: u32,
    /// The wall index when `second` is a wall, else `null` (added by the decoder).
    pub wall: Option<u32>,
    /// `"begin"` (code 0), `"end"` (code 1), or `"unknown"`.
    pub kind: &'static str,
    /// The raw kind code.
    pub kind_code: u8,
}

/// `plunge.ContactEvents`: events since the previous batch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactEvents {
    /// Step of the batch (steps).
    pub step: u64,
    /// Time of the batch (s).
    pub time_s: f64,
    /// The events in order.
    pub events: Vec<ContactEvent>,
}

/// The force of one touching contact (`plunge.ContactForce`): on `second`
/// `normal_force_n · n + tangential_force_n · t` with `n = (normal_x, normal_y)` and
/// `t = (−normal_y, normal_x)`; `first` gets the opposite.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactForce {
    /// First particle index.
    pub first: u32,
    /// Second particle index, or `4294967295 − wall_index` for a wall.
    pub second: u32,
    /// The wall index when `second` is a wall, else `null` (added by the decoder).
    pub wall: Option<u32>,
    /// Unit normal x, from `first` to `second`.
    pub normal_x: f64,
    /// Unit normal y, from `first` to `second`.
    pub normal_y: f64,
    /// Overlap (m).
    pub overlap_m: f64,
    /// Normal force on `second` (N, positive pushes the bodies apart).
    pub normal_force_n: f64,
    /// Tangential force on `second` along `t` (N).
    pub tangential_force_n: f64,
}

/// `plunge.ContactForces`: every touching contact at one step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactForces {
    /// Step (steps).
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// The contacts.
    pub forces: Vec<ContactForce>,
}

/// `plunge.ProjectileState` (f64).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProjectileState {
    /// Step (steps).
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
    /// Angle (rad).
    pub angle_rad: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_per_s: f64,
    /// Contact force x, gravity excluded (N).
    pub force_x_n: f64,
    /// Contact force y, gravity excluded (N).
    pub force_y_n: f64,
    /// Contact torque (N·m).
    pub torque_n_m: f64,
    /// Touching bodies (count).
    pub contact_count: u32,
    /// Depth of the lowest point below the surface (m, positive down).
    pub depth_m: f64,
}

/// `plunge.Energy`: the ledger at one step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Energy {
    /// Step (steps).
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Translational kinetic energy (J).
    pub kinetic_j: f64,
    /// Rotational kinetic energy (J).
    pub rotational_j: f64,
    /// Gravitational potential energy (J).
    pub gravitational_j: f64,
    /// Elastic energy in the contact springs (J).
    pub elastic_j: f64,
    /// Dissipated by normal dashpots so far (J).
    pub dissipated_normal_j: f64,
    /// Dissipated by sliding so far (J).
    pub dissipated_friction_j: f64,
    /// Kinetic energy taken from discs as they fell asleep so far (J; zero without sleeping).
    pub slept_j: f64,
    /// Work of pair friction torques beyond the slip's so far (J; zero unless the lever arm
    /// is "contact_point").
    pub lever_arm_work_j: f64,
    /// Energy balance error (J).
    pub balance_error_j: f64,
    /// Largest overlap / smaller radius.
    pub max_overlap_ratio: f64,
    /// Touching pairs (count).
    pub contact_count: u32,
    /// Work of the contact forces and torques so far, as the integrator applied them (J;
    /// `None` in recordings made before it).
    pub contact_work_j: Option<f64>,
    /// Work of gravity so far, as the integrator applied it (J; `None` before it).
    pub gravity_work_j: Option<f64>,
    /// What the next half kick adds to the kinetic and rotational energy (J; `None` before it).
    pub half_kick_j: Option<f64>,
}

/// A tangential spring (`plunge.Spring`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spring {
    /// First body index.
    pub first: u32,
    /// Second body index, or `4294967295 − wall_index`.
    pub second: u32,
    /// The wall index when `second` is a wall, else `null` (added by the decoder).
    pub wall: Option<u32>,
    /// Spring displacement (m).
    pub spring_m: f64,
}

/// `plunge.Checkpoint`: exact f64 state (parallel columns by body index).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Checkpoint {
    /// Step (steps).
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Index of the projectile, or −1.
    pub projectile_index: i32,
    /// Centre x (m).
    pub x_m: Vec<f64>,
    /// Centre y (m).
    pub y_m: Vec<f64>,
    /// Velocity x (m/s).
    pub vx_m_per_s: Vec<f64>,
    /// Velocity y (m/s).
    pub vy_m_per_s: Vec<f64>,
    /// Angle (rad).
    pub angle_rad: Vec<f64>,
    /// Angular velocity (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// Radius (m).
    pub radius_m: Vec<f64>,
    /// Mass (kg).
    pub mass_kg: Vec<f64>,
    /// Contact force x (N).
    pub force_x_n: Vec<f64>,
    /// Contact force y (N).
    pub force_y_n: Vec<f64>,
    /// Contact torque (N·m).
    pub torque_n_m: Vec<f64>,
    /// Non-zero tangential springs.
    pub springs: Vec<Spring>,
    /// Ledger: translational kinetic energy (J).
    pub kinetic_j: f64,
    /// Ledger: rotational kinetic energy (J).
    pub rotational_j: f64,
    /// Ledger: gravitational energy (J).
    pub gravitational_j: f64,
    /// Ledger: elastic energy (J).
    pub elastic_j: f64,
    /// Ledger: dissipated by dashpots (J).
    pub dissipated_normal_j: f64,
    /// Ledger: dissipated by sliding (J).
    pub dissipated_friction_j: f64,
}

/// `foxglove.Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds.
    pub nsec: u32,
}

/// `foxglove.Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nsec: i32,
}

/// `foxglove.Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `foxglove.Quaternion`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `foxglove.Color` (components 0–1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Pose {
    /// Position (m).
    pub position: Option<Vector3>,
    /// Orientation.
    pub orientation: Option<Quaternion>,
}

/// A sphere or a cube (`foxglove.SpherePrimitive`, `foxglove.CubePrimitive`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Primitive {
    /// Centre and orientation.
    pub pose: Option<Pose>,
    /// Size along each axis (m).
    pub size: Option<Vector3>,
    /// Colour.
    pub color: Option<Color>,
}

/// `foxglove.SceneEntity`: always its identity and primitive counts; its spheres and cubes
/// only with `--full-scene` (other primitive kinds, which plunge does not write, are counted).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SceneEntity {
    /// Time stamp.
    pub timestamp: Option<Time>,
    /// Coordinate frame.
    pub frame_id: Option<String>,
    /// Entity identifier.
    pub id: Option<String>,
    /// Lifetime (0 = until replaced).
    pub lifetime: Option<Duration>,
    /// Whether the entity moves with its frame.
    pub frame_locked: bool,
    /// Number of spheres.
    pub sphere_count: usize,
    /// Number of cubes.
    pub cube_count: usize,
    /// Number of other primitives (arrows, cylinders, lines, triangles, texts, models).
    pub other_primitive_count: usize,
    /// The spheres (full scenes only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spheres: Option<Vec<Primitive>>,
    /// The cubes (full scenes only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cubes: Option<Vec<Primitive>>,
}

/// `foxglove.SceneUpdate`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SceneUpdate {
    /// Identifiers of the entities deleted (empty id = all).
    pub deletions: Vec<String>,
    /// The entities added or replaced.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.FrameTransform`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FrameTransform {
    /// Time stamp.
    pub timestamp: Option<Time>,
    /// Parent frame.
    pub parent_frame_id: Option<String>,
    /// Child frame.
    pub child_frame_id: Option<String>,
    /// Translation of the child in the parent (m).
    pub translation: Option<Vector3>,
    /// Rotation of the child in the parent.
    pub rotation: Option<Quaternion>,
}

/// `foxglove.Log`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Log {
    /// Time stamp.
    pub timestamp: Option<Time>,
    /// Level name (`"INFO"`, `"WARNING"`, …; `"UNKNOWN(n)"` for an unknown code).
    pub level: String,
    /// The text.
    pub message: Option<String>,
    /// Source name.
    pub name: Option<String>,
    /// Source file.
    pub file: Option<String>,
    /// Source line.
    pub line: u32,
}

/// A message whose schema this tool does not decode.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Undecoded {
    /// Schema name (empty if the channel has none).
    pub schema: String,
    /// Message encoding.
    pub message_encoding: String,
    /// Payload size (bytes).
    pub size_bytes: usize,
}
