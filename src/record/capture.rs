//! What the stepper thread copies out of a step for the writer thread.

use glam::DVec2;

use crate::physics::{ContactEvent, ContactForceRecord, EnergyLedger, Particles, PeakRecord, SpringRecord, StepView, World};
use crate::run::ImpactMonitors;


/// Step index and exact simulated time of a message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordHeader {
    /// Step index.
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
}

/// Every disc's state at one step, as recorded (f32) plus what the viewer needs.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameData {
    /// When.
    pub header: RecordHeader,
    /// Positions (m).
    pub position_m: Vec<DVec2>,
    /// Velocities (m/s).
    pub velocity_m_per_s: Vec<DVec2>,
    /// Angles (rad).
    pub angle_rad: Vec<f64>,
    /// Angular velocities (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// Radii (m).
    pub radius_m: Vec<f64>,
}

impl FrameData {
    /// Copies the particles of `view`.
    pub fn capture(view: &StepView<'_>) -> Self {
        let p = view.particles;
        Self {
            header: RecordHeader { step: view.step, time_s: view.time_s },
            position_m: p.position_m.clone(),
            velocity_m_per_s: p.velocity_m_per_s.clone(),
            angle_rad: p.angle_rad.clone(),
            omega_rad_per_s: p.omega_rad_per_s.clone(),
            radius_m: p.radius_m.clone(),
        }
    }
}

/// One projectile sample (f64).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectileData {
    /// When.
    pub header: RecordHeader,
    /// Centre (m).
    pub position_m: DVec2,
    /// Velocity (m/s).
    pub velocity_m_per_s: DVec2,
    /// Angle (rad).
    pub angle_rad: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_per_s: f64,
    /// Net contact force (N).
    pub force_n: DVec2,
    /// Net contact torque (N·m).
    pub torque_n_m: f64,
    /// Touching bed discs.
    pub contact_count: u32,
    /// Depth of the lowest point below the surface (m).
    pub depth_m: f64,
}

/// The ledger and monitors at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyData {
    /// When.
    pub header: RecordHeader,
    /// The ledger.
    pub ledger: EnergyLedger,
    /// Total energy now minus at the start of the recording (J).
    pub balance_error_j: f64,
    /// Largest overlap / smaller radius over the steps since the previous sample.
    pub max_overlap_ratio: f64,
    /// Touching pairs.
    pub contact_count: u32,
}

/// Exact state for a bit-for-bit restart.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointData {
    /// When.
    pub header: RecordHeader,
    /// Time step (s).
    pub dt_s: f64,
    /// The discs, with their masses and last contact forces.
    pub particles: Particles,
    /// Non-zero tangential springs.
    pub springs: Vec<SpringRecord>,
    /// Peak normal force of each open contact (empty unless contact events are detected).
    pub open_contacts: Vec<PeakRecord>,
    /// Energy ledger.
    pub ledger: EnergyLedger,
    /// Calm steps of each disc towards sleeping (empty without sleeping).
    pub calm_steps: Vec<u32>,
    /// An impact's running monitors after this step (`None` outside impacts, and in
    /// checkpoints recorded before plunge carried them).
    pub impact: Option<ImpactMonitors>,
}

impl CheckpointData {
    /// Copies the state shown in `view`.
    pub fn capture(view: &StepView<'_>) -> Self {
        Self {
            header: RecordHeader { step: view.step, time_s: view.time_s },
            dt_s: view.dt_s,
            particles: view.particles.clone(),
            springs: view.contacts.springs(view.particles.projectile()),
            open_contacts: view.contacts.open_contacts(view.particles.projectile()),
            ledger: *view.ledger,
            calm_steps: view.calm_steps.to_vec(),
            impact: None,
        }
    }

    /// The world this checkpoint describes, for a stepper with `wall_count` walls (tally
    /// empty until the next step).
    pub fn into_world(self, wall_count: usize) -> World {
        let projectile = self.particles.projectile();
        let bed_len = self.particles.bed_len();
        World {
            contacts: crate::physics::ContactSet::from_memory(&self.springs, &self.open_contacts, bed_len, projectile, wall_count),
            particles: self.particles,
            step: self.header.step,
            ledger: self.ledger,
            tally: Default::default(),
            sleep: crate::physics::sleep::Sleep::with_calm_steps(self.calm_steps),
        }
    }
}

/// Contact events gathered over one or more steps.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactBatch {
    /// Step and time of the last step of the batch.
    pub header: RecordHeader,
    /// Each event with the time of its step (s).
    pub events: Vec<(f64, ContactEvent)>,
}

/// The force of every touching contact at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactForcesData {
    /// The step.
    pub header: RecordHeader,
    /// The contacts, in pair-list order (bed pairs row by row, the projectile's, each wall's).
    pub forces: Vec<ContactForceRecord>,
}

/// Severity of a `/log` message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    /// Information.
    Info,
    /// A warning (e.g. overlaps beyond the model's validity).
    Warning,
    /// An error that stopped the run.
    Error,
}

/// Whether messages of `topic` are written in chunks of their own: the bulky ones (frames,
/// viewer scenes, contact events and forces, checkpoints), so that a reader of the projectile
/// track and the ledger (`plunge-stats`) never decompresses them.
pub(crate) fn own_chunk(topic: &str) -> bool {
    use plunge_schemas::topics;
    [topics::PARTICLES_STATE, topics::PARTICLES_SCENE, topics::CONTACTS, topics::CONTACT_FORCES, topics::CHECKPOINT].contains(&topic)
}

/// A message for the writer thread.
#[derive(Debug)]
pub(crate) enum Packet {
    Frame { frame: Box<FrameData>, particles: bool, scene: bool },
    Projectile(ProjectileData),
    Energy(EnergyData),
    Contacts(ContactBatch),
    ContactForces(ContactForcesData),
    Checkpoint(Box<CheckpointData>),
    Log { header: RecordHeader, level: LogLevel, message: String },
    /// A message of another recording, written as it is (a resumed run's first part).
    Copied { topic: String, log_time_ns: u64, data: Vec<u8> },
    Metadata { name: String, metadata: std::collections::BTreeMap<String, String> },
    Finish,
}

impl Packet {
    /// Whether the packet is large (a frame, contact events or forces, a checkpoint): sent
    /// to the writer at once rather than batched with small ones.
    pub(crate) fn is_bulk(&self) -> bool {
        match self {
            Self::Frame { .. } | Self::Contacts(_) | Self::ContactForces(_) | Self::Checkpoint(_) => true,
            Self::Copied { topic, .. } => own_chunk(topic),
            _ => false,
        }
    }
}
