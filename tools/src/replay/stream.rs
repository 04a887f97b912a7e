//! The decoded message stream: selected messages in log-time order, as JSON lines or CSV,
//! optionally paced.

use std::io::Write;

use super::csv::CsvWriter;
use super::decode::{decode_message, DecodeOptions};
use super::{ReplayError, Result};
use super::McapFile;
use super::MessageFilter;
use super::jsonl::write_json_line;
use super::geometry::box_geometry;
use super::pace::Pacer;
use super::decoded::Decoded;
use super::xyz::{write_xyz_frame, XyzCell};
use plunge_schemas::topics;

/// How the stream is written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputFormat {
    /// One JSON object per message (see [`super::jsonl`]).
    #[default]
    JsonLines,
    /// One CSV table of a single topic (see [`super::csv`]).
    Csv,
    /// Extended XYZ, one frame per `/particles/state` message (see [`super::xyz`]).
    Xyz,
}

/// Options of [`stream`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StreamOptions {
    /// Output format.
    pub format: OutputFormat,
    /// Wall-clock seconds per simulated second (0 = as fast as possible).
    pub pace: f64,
    /// What to decode.
    pub decode: DecodeOptions,
}

/// What [`stream`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamReport {
    /// Messages written.
    pub messages: u64,
    /// Chunks decompressed (0 for a file read linearly).
    pub chunks_read: usize,
    /// Chunks in the file's summary (0 without one).
    pub chunks_in_file: usize,
}

/// Writes the messages `filter` selects from `file` to `out` in log-time order.
///
/// CSV takes exactly one topic: with a summary the selection is checked before anything is
/// written; without one, a second topic stops the stream with an error.
pub fn stream(file: &McapFile, filter: &MessageFilter, options: StreamOptions, out: &mut impl Write) -> Result<StreamReport> {
    if options.format == OutputFormat::Csv {
        if let Some(topics) = file.selected_topics(filter) {
            if topics.len() != 1 {
                let list: Vec<&str> = topics.iter().map(String::as_str).collect();
                return Err(ReplayError::Unavailable {
                    path: file.name().to_string(),
                    reason: format!(
                        "--csv takes a single topic, the selection holds {} ({}): narrow it with -y '^/topic$'",
                        topics.len(),
                        if list.is_empty() { "none".to_string() } else { list.join(", ") }
                    ),
                });
            }
        }
    }
    if options.format == OutputFormat::Xyz {
        if let Some(other) = file.selected_topics(filter).and_then(|t| t.into_iter().find(|t| t != topics::PARTICLES_STATE)) {
            return Err(ReplayError::Unavailable {
                path: file.name().to_string(),
                reason: format!("XYZ holds {} frames only, the selection also holds {other}", topics::PARTICLES_STATE),
            });
        }
    }
    let cell = box_geometry(file).map(|b| XyzCell {
        width_m: b.width_m,
        height_m: b.height_m.unwrap_or(0.0),
        thickness_m: file.metadata_f64("scene", "thickness_m").unwrap_or(0.0),
    });
    // An impact recording's projectile is its last disc, numbered after the bed's.
    let projectile_id = (file.metadata_value("run", "kind") == Some("impact"))
        .then(|| file.metadata_f64("scene", "bed.count"))
        .flatten()
        .map(|count| count as u32);
    let io = |source| ReplayError::Io { path: "output".into(), source };
    let mut pacer = Pacer::new(options.pace, file.viewer_time_scale());
    let mut csv = CsvWriter::new();
    let mut report =
        StreamReport { chunks_in_file: file.summary().map_or(0, |s| s.chunk_indexes.len()), ..StreamReport::default() };
    let mut messages = file.messages(filter);
    for message in messages.by_ref() {
        let message = message?;
        let decoded = decode_message(file.name(), &message, options.decode)?;
        pacer.wait_for(decoded.log_time_ns);
        match options.format {
            OutputFormat::JsonLines => write_json_line(out, &decoded).map_err(io)?,
            OutputFormat::Csv => csv.write(out, &decoded)?,
            OutputFormat::Xyz => match &decoded.message {
                Decoded::ParticleFrame(frame) => write_xyz_frame(out, frame, cell, projectile_id).map_err(io)?,
                _ => {
                    return Err(ReplayError::Unavailable {
                        path: file.name().to_string(),
                        reason: format!("XYZ holds {} frames only, not {}", topics::PARTICLES_STATE, decoded.topic),
                    })
                }
            },
        }
        if pacer.is_active() {
            out.flush().map_err(io)?;
        }
        report.messages += 1;
    }
    report.chunks_read = messages.chunks_read();
    out.flush().map_err(io)?;
    Ok(report)
}
