//! The `/particles/state` frames of a recording: where each one is, and the frame at or just
//! before a simulated time, decompressing only the chunks of the frames asked for.

use mcap::records::MessageIndexEntry;
use plunge_schemas::{plunge as pb, topics};

use super::decode::particle_frame;
use super::decoded::ParticleFrame;
use super::{ReplayError, Result};
use super::McapFile;
use super::MessageFilter;


/// Two times closer than this are the same instant (s): a frame whose accumulated time is
/// `T + 1e-18 s` counts as "at `T`". Far below any time step, far above rounding errors.
pub const TIME_TOLERANCE_S: f64 = 1e-12;

/// One `/particles/state` frame with its MCAP envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedFrame {
    /// Log time (ns).
    pub log_time_ns: u64,
    /// Sequence number.
    pub sequence: u32,
    /// The decoded frame (its `time_s` is the exact simulated time).
    pub frame: ParticleFrame,
}

/// Where a frame's message is.
#[derive(Clone, Debug)]
enum Locator {
    /// In the chunk with this index in the summary, at this message-index entry.
    Indexed { chunk: usize, entry: MessageIndexEntry },
    /// The `ordinal`-th `/particles/state` message of a linear read.
    Linear { ordinal: usize },
}

/// The frames of a recording, by log time, without their payloads: from the message
/// indexes (no decompression) when the file has them, else from one linear read.
#[derive(Debug)]
pub struct FrameCatalogue<'a> {
    file: &'a McapFile,
    entries: Vec<(u64, Locator)>,
}

impl<'a> FrameCatalogue<'a> {
    /// Lists the frames of `file`.
    pub fn new(file: &'a McapFile) -> Result<Self> {
        let entries = match Self::from_indexes(file)? {
            Some(entries) => entries,
            None => Self::from_linear_read(file),
        };
        Ok(Self { file, entries })
    }

    fn from_indexes(file: &McapFile) -> Result<Option<Vec<(u64, Locator)>>> {
        let Some(summary) = file.summary() else {
            return Ok(None);
        };
        let ids: Vec<u16> =
            summary.channels.values().filter(|c| c.topic == topics::PARTICLES_STATE).map(|c| c.id).collect();
        if summary.chunk_indexes.iter().all(|c| c.message_index_offsets.is_empty()) {
            // No message indexes at all: only a linear read can find the frames.
            return Ok(None);
        }
        let mut entries = Vec::new();
        for (k, chunk) in summary.chunk_indexes.iter().enumerate() {
            if !chunk.message_index_offsets.keys().any(|id| ids.contains(id)) {
                continue;
            }
            for id in &ids {
                let list = file.message_index_entries(chunk, *id)?;
                entries.extend(list.into_iter().map(|entry| (entry.log_time, Locator::Indexed { chunk: k, entry })));
            }
        }
        entries.sort_by_key(|(t, l)| match l {
            Locator::Indexed { chunk, entry } => (*t, *chunk, entry.offset),
            Locator::Linear { ordinal } => (*t, 0, *ordinal as u64),
        });
        // plunge records at most one frame a step: two at one log time are a duplicated or
        // overlapping run of messages (as the stream's sequence check finds them).
        if let Some(pair) = entries.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(ReplayError::Unavailable {
                path: file.name().to_string(),
                reason: format!(
                    "two {} messages at log time {} ns: a duplicated or overlapping run of messages, the file contradicts itself",
                    topics::PARTICLES_STATE,
                    pair[0].0
                ),
            });
        }
        Ok(Some(entries))
    }

    fn from_linear_read(file: &McapFile) -> Vec<(u64, Locator)> {
        // A damaged tail ends the list; the frames before it stay usable.
        file.messages(&MessageFilter::exact_topics(&[topics::PARTICLES_STATE]))
            .map_while(|m| m.ok())
            .enumerate()
            .map(|(ordinal, m)| (m.log_time, Locator::Linear { ordinal }))
            .collect()
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the recording has no frame.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Log time of each frame (ns), ascending.
    pub fn log_times(&self) -> impl Iterator<Item = u64> + '_ {
        self.entries.iter().map(|(t, _)| *t)
    }

    fn decode(&self, message: &mcap::Message<'_>) -> Result<RecordedFrame> {
        let error = |reason: String| ReplayError::Decode {
            path: self.file.name().to_string(),
            topic: message.channel.topic.clone(),
            sequence: message.sequence,
            reason,
        };
        let frame = pb::root_as_particle_frame(&message.data).map_err(|e| error(format!("invalid ParticleFrame: {e}")))?;
        let frame = particle_frame(&frame);
        frame.check_columns().map_err(error)?;
        Ok(RecordedFrame { log_time_ns: message.log_time, sequence: message.sequence, frame })
    }

    /// The frame at position `k` in log-time order.
    pub fn get(&self, k: usize) -> Result<RecordedFrame> {
        let missing = || ReplayError::Unavailable {
            path: self.file.name().to_string(),
            reason: format!("frame {k} of {} is not in the file", self.entries.len()),
        };
        let (_, locator) = self.entries.get(k).ok_or_else(missing)?;
        match locator {
            Locator::Indexed { chunk, entry } => {
                let summary = self.file.summary().ok_or_else(missing)?;
                let index = summary.chunk_indexes.get(*chunk).ok_or_else(missing)?;
                let message = self.file.chunk_message_at(index, entry.offset)?;
                self.decode(&message)
            }
            Locator::Linear { ordinal } => {
                let message = self.file.messages(&MessageFilter::exact_topics(&[topics::PARTICLES_STATE])).map_while(|m| m.ok()).nth(*ordinal).ok_or_else(missing)?;
                self.decode(&message)
            }
        }
    }

    /// The first and last frames (the same frame if there is one), or `None` if there is none.
    pub fn first_and_last(&self) -> Result<Option<(RecordedFrame, RecordedFrame)>> {
        if self.entries.is_empty() {
            return Ok(None);
        }
        let first = self.get(0)?;
        let last = if self.entries.len() == 1 { first.clone() } else { self.get(self.entries.len() - 1)? };
        Ok(Some((first, last)))
    }

    /// The last frame whose simulated time is at or before `time_s` (within
    /// [`TIME_TOLERANCE_S`]).
    pub fn at_or_before(&self, time_s: f64) -> Result<RecordedFrame> {
        let unavailable = |reason: String| ReplayError::Unavailable { path: self.file.name().to_string(), reason };
        if !time_s.is_finite() {
            return Err(ReplayError::Invalid(format!("time {time_s} s is not finite")));
        }
        if self.entries.is_empty() {
            return Err(unavailable(format!("no {} frame in the recording", topics::PARTICLES_STATE)));
        }
        // Log time is simulated time × viewer_time_scale, rounded to 1 ns: look a little past
        // the target, then check the payload's exact time.
        let scale = self.file.viewer_time_scale();
        let target = ((time_s + TIME_TOLERANCE_S) * 1e9 * scale).ceil();
        let limit = if target < 0.0 { 0 } else { (target as u64).saturating_add(1) };
        let mut k = self.entries.partition_point(|(t, _)| *t <= limit);
        while k > 0 {
            k -= 1;
            let frame = self.get(k)?;
            if frame.frame.time_s <= time_s + TIME_TOLERANCE_S {
                return Ok(frame);
            }
        }
        let first = self.get(0)?;
        Err(unavailable(format!(
            "no {} frame at or before t = {} s (the first is at {} s)",
            topics::PARTICLES_STATE,
            plunge_format::number::number(time_s),
            plunge_format::number::number(first.frame.time_s)
        )))
    }

    /// The frame that answers "the bed at `time_s`": the one at or just before it, provided the
    /// time lies inside the recording and within the recording's frame interval of that frame
    /// ([`Self::largest_gap_s`]); otherwise an error naming the frames on either side. With
    /// `nearest`, the nearest frame answers any time.
    pub fn at(&self, time_s: f64, nearest: bool) -> Result<RecordedFrame> {
        let before = self.at_or_before(time_s);
        let k = match &before {
            Ok(frame) => self.entries.partition_point(|(t, _)| *t <= frame.log_time_ns),
            Err(_) => 0,
        };
        let after = if k < self.entries.len() { Some(self.get(k)?) } else { None };
        let before = match (before, &after) {
            (Ok(b), _) => Some(b),
            (Err(_), Some(_)) => None,
            (Err(e), None) => return Err(e),
        };
        let show = |f: &RecordedFrame| format!("{} s (step {})", plunge_format::number::number(f.frame.time_s), f.frame.step);
        if nearest {
            return Ok(match (before, after) {
                (Some(b), Some(a)) if a.frame.time_s - time_s < time_s - b.frame.time_s => a,
                (Some(b), _) => b,
                (None, Some(a)) => a,
                (None, None) => unreachable!("handled above"),
            });
        }
        let unavailable = |reason: String| ReplayError::Unavailable { path: self.file.name().to_string(), reason };
        let Some(before) = before else {
            let first = after.as_ref().map(show).unwrap_or_default();
            return Err(unavailable(format!("t = {} s is before the first {} frame, at {first} (--nearest takes it)", plunge_format::number::number(time_s), topics::PARTICLES_STATE)));
        };
        let Some(after) = after else {
            if time_s > before.frame.time_s + TIME_TOLERANCE_S {
                return Err(unavailable(format!(
                    "t = {} s is beyond the recording: its last {} frame is at {} (--nearest takes it)",
                    plunge_format::number::number(time_s),
                    topics::PARTICLES_STATE,
                    show(&before)
                )));
            }
            return Ok(before);
        };
        let gap = self.largest_gap_s(&before, &after);
        if time_s - before.frame.time_s > gap + TIME_TOLERANCE_S {
            return Err(unavailable(format!(
                "no {} frame within {} s (the recording's frame interval) of t = {} s: the frames on either side are at {} and {} (--nearest takes the nearer)",
                topics::PARTICLES_STATE,
                plunge_format::number::number(gap),
                plunge_format::number::number(time_s),
                show(&before),
                show(&after)
            )));
        }
        Ok(before)
    }

    /// How far after a frame a time may be and still be answered by it (s): the recording's
    /// periodic frame interval (`run.frame_interval_s`; 0, a frame every step: its step
    /// `run.dt_s`); none (0) when it records no periodic frames (∞: a sweep's start and end);
    /// for an older file without the key, the interval between the two frames around the time.
    fn largest_gap_s(&self, before: &RecordedFrame, after: &RecordedFrame) -> f64 {
        match self.file.metadata_f64("run", "frame_interval_s") {
            Some(interval) if interval.is_infinite() => 0.0,
            Some(interval) if interval > 0.0 => interval,
            Some(_) => self.file.metadata_f64("run", "dt_s").unwrap_or(after.frame.time_s - before.frame.time_s),
            None => after.frame.time_s - before.frame.time_s,
        }
    }
}
