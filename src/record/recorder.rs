//! The recorder: a step sink that decides what is due at each step and queues it.

use std::collections::BTreeMap;

use crate::physics::{StepSink, StepView, World};
use crate::run::{ImpactMonitors, ImpactSink};

use super::capture::{
    CheckpointData, ContactBatch, ContactForcesData, EnergyData, FrameData, LogLevel, Packet, ProjectileData, RecordHeader,
};
use super::encode::ViewerGeometry;
use super::error::RecordError;
use super::options::RecorderOptions;
use super::writer::{RecordingStart, WriteStats, WriterThread};

/// Contact events buffered before they are sent as one message, at the latest.
const MAX_BATCHED_EVENTS: usize = 4096;

/// How the recorder finds the projectile and measures its depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectileContext {
    /// Particle index of the projectile.
    pub index: usize,
    /// Surface height y_s the depth is measured from (m).
    pub surface_m: f64,
}

/// What a finished recording holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Messages written.
    pub messages: u64,
    /// Encoded message bytes before compression.
    pub message_bytes: u64,
    /// Size of the file (bytes).
    pub file_bytes: u64,
}

/// Records a run into an MCAP file (see the module docs).
pub struct Recorder {
    writer: WriterThread,
    path: std::path::PathBuf,
    frame_every: u64,
    viewer_every: u64,
    sample_every: u64,
    checkpoint_every: Option<u64>,
    contact_events: bool,
    contact_forces: bool,
    projectile: Option<ProjectileContext>,
    batch: ContactBatch,
    start_total_j: Option<f64>,
    max_overlap_since_sample: f64,
    /// The last step the recorder saw (at `start` or in `end_step`); a failed step is not seen.
    seen_step: Option<u64>,
    /// An impact's checkpoint of the step just taken, waiting for the impact's monitors after
    /// that step ([`ImpactSink::observed`]); sent without them before anything else is.
    pending_checkpoint: Option<Box<CheckpointData>>,
}

impl Recorder {
    /// Starts a recording of a run with step `dt_s`.
    pub fn create(
        path: &std::path::Path,
        options: RecorderOptions,
        dt_s: f64,
        geometry: ViewerGeometry,
        projectile: Option<ProjectileContext>,
        metadata: Vec<(String, BTreeMap<String, String>)>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<Self, RecordError> {
        let every = |s: f64| RecorderOptions::steps(s, dt_s);
        let sample_every = every(options.sample_interval_s);
        let recorder = Self {
            frame_every: every(options.frame_interval_s),
            viewer_every: every(options.viewer_interval_s),
            sample_every,
            // On a sample step, so that a run resumed there carries nothing over from the
            // steps since the previous sample (see `max_overlap_since_sample`).
            checkpoint_every: options.checkpoint_interval_s.map(|s| sample_every.saturating_mul(RecorderOptions::steps(s, dt_s * sample_every as f64))),
            contact_events: options.contact_events,
            contact_forces: options.contact_forces,
            projectile,
            batch: ContactBatch { header: RecordHeader { step: 0, time_s: 0.0 }, events: Vec::new() },
            start_total_j: None,
            max_overlap_since_sample: 0.0,
            seen_step: None,
            pending_checkpoint: None,
            path: path.to_path_buf(),
            writer: WriterThread::spawn(RecordingStart {
                path: path.to_path_buf(),
                options,
                geometry,
                metadata,
                attachments,
            })?,
        };
        Ok(recorder)
    }

    /// Records the state of `world` as the run's first frame, samples and checkpoint.
    pub fn start(&mut self, world: &World, dt_s: f64) -> Result<(), RecordError> {
        let view = world.view(dt_s, &[]);
        self.start_total_j = Some(world.ledger.total_j());
        self.seen_step = Some(world.step);
        self.samples(&view)?;
        self.writer.send(Packet::Frame { frame: Box::new(FrameData::capture(&view)), particles: true, scene: true })?;
        self.checkpoint(&view)
    }

    /// Records an exact checkpoint of the state in `view`; an impact's waits for the
    /// impact's monitors ([`ImpactSink::observed`]).
    pub fn checkpoint(&mut self, view: &StepView<'_>) -> Result<(), RecordError> {
        self.send_pending_checkpoint()?;
        let checkpoint = Box::new(CheckpointData::capture(view));
        if self.projectile.is_some() {
            self.pending_checkpoint = Some(checkpoint);
            Ok(())
        } else {
            self.writer.send(Packet::Checkpoint(checkpoint))
        }
    }

    fn send_pending_checkpoint(&mut self) -> Result<(), RecordError> {
        match self.pending_checkpoint.take() {
            Some(checkpoint) => self.writer.send(Packet::Checkpoint(checkpoint)),
            None => Ok(()),
        }
    }

    /// Continues a recording whose first part, up to the state of `world` (the checkpoint a
    /// run resumes from), was copied in with [`copy`](Self::copy): nothing is recorded for
    /// that step again, and energy balances count from the launch's total energy.
    pub fn continue_after(&mut self, world: &World, launch_total_energy_j: f64) {
        self.start_total_j = Some(launch_total_energy_j);
        self.seen_step = Some(world.step);
    }

    /// Writes a message of another recording as it is, on this recording's channel of `topic`.
    pub fn copy(&mut self, topic: &str, log_time_ns: u64, data: Vec<u8>) -> Result<(), RecordError> {
        self.writer.send(Packet::Copied { topic: topic.to_string(), log_time_ns, data })
    }

    /// Writes a `/log` message.
    pub fn log(&mut self, step: u64, time_s: f64, level: LogLevel, message: impl Into<String>) -> Result<(), RecordError> {
        self.send_pending_checkpoint()?;
        self.writer.send(Packet::Log { header: RecordHeader { step, time_s }, level, message: message.into() })
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.send_pending_checkpoint()?;
        self.writer.send(Packet::Metadata { name: name.to_string(), metadata })
    }

    /// Records the final frame, samples and checkpoint of `world`, then finishes the file.
    pub fn finish(self, world: &World, dt_s: f64) -> Result<RecordingSummary, RecordError> {
        self.finish_with(world, dt_s, None)
    }

    /// [`finish`](Self::finish), the final checkpoint carrying an impact's `monitors`.
    pub fn finish_with(mut self, world: &World, dt_s: f64, monitors: Option<ImpactMonitors>) -> Result<RecordingSummary, RecordError> {
        let view = world.view(dt_s, &[]);
        self.send_pending_checkpoint()?;
        self.flush_contacts()?;
        // What end_step already wrote for this step is not written twice; a step it never
        // saw (the one that failed) gets everything.
        let unseen = self.seen_step != Some(world.step);
        let due = |every: u64| unseen || world.step % every != 0;
        if due(self.sample_every) {
            self.samples(&view)?;
        }
        let (frame, scene) = (due(self.frame_every), due(self.viewer_every));
        if frame || scene {
            self.writer.send(Packet::Frame { frame: Box::new(FrameData::capture(&view)), particles: frame, scene })?;
        }
        if unseen || self.checkpoint_every.is_none_or(|k| world.step % k != 0) {
            let checkpoint = CheckpointData { impact: monitors, ..CheckpointData::capture(&view) };
            self.writer.send(Packet::Checkpoint(Box::new(checkpoint)))?;
        }
        self.close()
    }

    /// Leaves the file under its temporary name when it is finished: for a recording that
    /// must not replace its destination (a preparation that did not settle). Returns that name.
    pub fn unpublish(&mut self) -> Option<std::path::PathBuf> {
        self.writer.unpublish()
    }

    /// Finishes the file without a final state (the last state recorded stays the last).
    pub fn close(mut self) -> Result<RecordingSummary, RecordError> {
        self.send_pending_checkpoint()?;
        self.flush_contacts()?;
        let WriteStats { messages, message_bytes } = self.writer.finish()?;
        let file_bytes = std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0);
        Ok(RecordingSummary { messages, message_bytes, file_bytes })
    }

    fn samples(&mut self, view: &StepView<'_>) -> Result<(), RecordError> {
        let header = RecordHeader { step: view.step, time_s: view.time_s };
        if let Some(ctx) = self.projectile {
            let p = view.particles;
            let i = ctx.index;
            self.writer.send(Packet::Projectile(ProjectileData {
                header,
                position_m: p.position_m[i],
                velocity_m_per_s: p.velocity_m_per_s[i],
                angle_rad: p.angle_rad[i],
                omega_rad_per_s: p.omega_rad_per_s[i],
                force_n: p.contact_force_n[i],
                torque_n_m: p.contact_torque_n_m[i],
                contact_count: view.tally.projectile_contact_count,
                depth_m: ctx.surface_m - (p.position_m[i].y - p.radius_m[i]),
            }))?;
        }
        let start = *self.start_total_j.get_or_insert(view.ledger.total_j());
        self.writer.send(Packet::Energy(EnergyData {
            header,
            ledger: *view.ledger,
            balance_error_j: view.ledger.total_j() - start,
            max_overlap_ratio: std::mem::take(&mut self.max_overlap_since_sample).max(view.tally.max_overlap_ratio),
            contact_count: view.tally.contact_count,
        }))
    }

    fn flush_contacts(&mut self) -> Result<(), RecordError> {
        if self.batch.events.is_empty() {
            return Ok(());
        }
        let batch = ContactBatch { header: self.batch.header, events: std::mem::take(&mut self.batch.events) };
        self.writer.send(Packet::Contacts(batch))
    }
}

impl StepSink for Recorder {
    type Error = RecordError;

    fn wants_contact_events(&self) -> bool {
        self.contact_events
    }

    fn wants_contact_forces(&self, step: u64) -> bool {
        self.contact_forces && step % self.frame_every == 0
    }

    fn end_step(&mut self, view: &StepView<'_>) -> Result<(), RecordError> {
        self.send_pending_checkpoint()?;
        let step = view.step;
        self.seen_step = Some(step);
        if self.contact_events && !view.contact_events.is_empty() {
            self.batch.events.extend(view.contact_events.iter().map(|e| (view.time_s, *e)));
        }
        self.batch.header = RecordHeader { step, time_s: view.time_s };
        self.max_overlap_since_sample = self.max_overlap_since_sample.max(view.tally.max_overlap_ratio);
        let frame = step % self.frame_every == 0;
        let scene = step % self.viewer_every == 0;
        let checkpoint = self.checkpoint_every.is_some_and(|k| step % k == 0);
        // Flushed at a checkpoint too: a run resumed there has no events of its first part to
        // carry over.
        if frame || checkpoint || self.batch.events.len() >= MAX_BATCHED_EVENTS {
            self.flush_contacts()?;
        }
        if step % self.sample_every == 0 {
            self.samples(view)?;
        }
        if frame || scene {
            self.writer.send(Packet::Frame { frame: Box::new(FrameData::capture(view)), particles: frame, scene })?;
        }
        if frame && self.contact_forces {
            let header = RecordHeader { step, time_s: view.time_s };
            self.writer.send(Packet::ContactForces(ContactForcesData { header, forces: view.contact_forces.to_vec() }))?;
        }
        if checkpoint {
            self.checkpoint(view)?;
        }
        Ok(())
    }
}

impl ImpactSink for Recorder {
    /// Sends the checkpoint of step `step`, if one waits, with the impact's monitors.
    fn observed(&mut self, step: u64, monitors: impl FnOnce() -> ImpactMonitors) -> Result<(), RecordError> {
        match self.pending_checkpoint.take() {
            Some(mut checkpoint) => {
                if checkpoint.header.step == step {
                    checkpoint.impact = Some(monitors());
                }
                self.writer.send(Packet::Checkpoint(checkpoint))
            }
            None => Ok(()),
        }
    }
}

