//! Reading on past damage (`--recover`): after the first damaged record, the slice goes on at
//! the next record it can trust, skips every further record that fails its own CRC or does
//! not parse, and reports each stretch it skipped.
//!
//! The next record is where the damaged one claims to end, if a record starts there before the
//! next anchor; otherwise (its length field is damaged, or the bytes are garbage) the next
//! anchor, found by searching the input forward: a chunk record that decodes and passes its own (non-zero) CRC, or the data-end
//! record. A chunk's CRC makes a false anchor as unlikely as an undetected damaged chunk.
//! Channels and schemas whose records were damaged are taken from the summary when its own CRC
//! holds, so the chunks after them still decode.

use std::borrow::Cow;
use std::io::{Seek, Write};

use mcap::records::{self, op, Record};
use mcap::{parse_record, McapError, MAGIC};

use super::{decode_chunk, ChunkLoss, RecordAt, RecordKind, Slicer, Stop, RECORD_PREFIX};

/// Length of the footer record: opcode, length, summary start, summary offset start, CRC.
const FOOTER_RECORD: usize = RECORD_PREFIX + 8 + 8 + 4;

/// A stretch of the input that a recovering slice skipped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// Its first byte.
    pub from: u64,
    /// The byte after it (where reading went on).
    pub to: u64,
    /// Why it was skipped.
    pub reason: String,
    /// Messages that decoded from it but were dropped (a damaged chunk's).
    pub messages_dropped: u64,
}

/// Where reading went on after the first damage, and what it skipped after that.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resumed {
    /// Where reading went on (the input's length if nothing after the damage could be trusted).
    pub at: u64,
    /// Every further stretch skipped, in file order.
    pub skipped: Vec<Skipped>,
}

impl<W: Write + Seek> Slicer<'_, W> {
    /// Reads on after the damaged record `damaged` to the data end (or the end of the input);
    /// fails only when the output cannot be written.
    pub(super) fn read_past(&mut self, input: &[u8], damaged: RecordAt) -> Result<Resumed, McapError> {
        self.channels_from_summary(input);
        let start = next_after_damage(input, damaged.offset as usize, damaged.claimed_end(input));
        let mut skipped = Vec::new();
        let mut at = start;
        while at < end_of_records(input) {
            let Some((opcode, end)) = framing(input, at) else {
                let next = anchor_after(input, at + 1);
                skipped.push(Skipped { from: at as u64, to: next as u64, reason: "no record starts here".into(), messages_dropped: 0 });
                at = next;
                continue;
            };
            if matches!(opcode, op::DATA_END | op::FOOTER) {
                // The summary is not needed: the output gets its own.
                self.data_end_seen = true;
                break;
            }
            let record_at = RecordAt { offset: at as u64, kind: RecordKind::Record(opcode) };
            let used = if opcode == op::CHUNK {
                self.chunk(&input[at..end], record_at)
            } else {
                parse_record(opcode, &input[at + RECORD_PREFIX..end]).map_err(|e| Stop::input(record_at, e)).and_then(|r| self.record(r, record_at))
            };
            match used {
                Ok(()) => {}
                Err(Stop::Output(error)) => return Err(error),
                Err(Stop::Input { error, chunk, .. }) => {
                    let next = next_after_damage(input, at, Some(end as u64));
                    skipped.push(Skipped {
                        from: at as u64,
                        to: next as u64,
                        reason: crate::replay::mcap_error_text(&error),
                        messages_dropped: if let ChunkLoss::Dropped(n) = chunk { n } else { 0 },
                    });
                    at = next;
                    continue;
                }
            }
            at = end;
        }
        Ok(Resumed { at: start as u64, skipped })
    }

    /// Defines the summary's schemas and channels, when its own CRC holds (ones already
    /// defined are left as they are; a conflicting one is not taken).
    fn channels_from_summary(&mut self, input: &[u8]) {
        let Some(summary) = intact_summary(input) else { return };
        let at = RecordAt { offset: 0, kind: RecordKind::Record(op::CHANNEL) };
        let mut channels: Vec<_> = summary.channels.values().collect();
        channels.sort_by_key(|c| c.id);
        for c in channels {
            let schema_id = c.schema.as_ref().map_or(0, |s| s.id);
            if let Some(s) = &c.schema {
                let header = records::SchemaHeader { id: s.id, name: s.name.clone(), encoding: s.encoding.clone() };
                let _ = self.record(Record::Schema { header, data: Cow::Borrowed(&s.data) }, at);
            }
            let channel = records::Channel {
                id: c.id,
                schema_id,
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
            };
            let _ = self.record(Record::Channel(channel), at);
        }
    }
}

/// Where to go on after the damaged record at `at`: where it claims to end, if a record starts
/// there before the next anchor (so the records after it are read); else the next anchor (its
/// length field may be what is damaged, and a claimed end past the next intact chunk would
/// skip that chunk).
fn next_after_damage(input: &[u8], at: usize, claimed_end: Option<u64>) -> usize {
    let anchor = anchor_after(input, at + 1);
    claimed_end
        .and_then(|e| usize::try_from(e).ok())
        .filter(|&e| e > at && e <= anchor && (e == anchor || framing(input, e).is_some()))
        .unwrap_or(anchor)
}

/// Where the top-level records of `input` end: before its end magic, if it has one.
fn end_of_records(input: &[u8]) -> usize {
    if input.len() >= 2 * MAGIC.len() && input.ends_with(MAGIC) {
        input.len() - MAGIC.len()
    } else {
        input.len()
    }
}

/// The opcode and end of the record at `at`, if a record of a known kind starts there and
/// ends within the input.
fn framing(input: &[u8], at: usize) -> Option<(u8, usize)> {
    let opcode = *input.get(at)?;
    if !(op::HEADER..=op::DATA_END).contains(&opcode) {
        return None;
    }
    let length = usize::try_from(u64::from_le_bytes(input.get(at + 1..at + RECORD_PREFIX)?.try_into().ok()?)).ok()?;
    let end = (at + RECORD_PREFIX).checked_add(length)?;
    (end <= end_of_records(input)).then_some((opcode, end))
}

/// The first anchor at or after `from`: a chunk that decodes and passes its own non-zero CRC,
/// or a data-end record; the end of the records if there is none.
fn anchor_after(input: &[u8], from: usize) -> usize {
    let end = end_of_records(input);
    (from..end).find(|&p| is_anchor(input, p)).unwrap_or(end)
}

fn is_anchor(input: &[u8], at: usize) -> bool {
    match framing(input, at) {
        Some((op::DATA_END, end)) => end - at == RECORD_PREFIX + 4,
        Some((op::CHUNK, end)) => {
            // Chunk body: start time u64, end time u64, uncompressed size u64, CRC u32, …
            let crc = input.get(at + RECORD_PREFIX + 24..at + RECORD_PREFIX + 28).is_some_and(|c| c != [0; 4]);
            crc && decode_chunk(&input[at..end]).error.is_none()
        }
        _ => false,
    }
}

/// The summary of `input`, if its footer is there and the summary section passes its CRC.
fn intact_summary(input: &[u8]) -> Option<mcap::Summary> {
    let footer_at = input.len().checked_sub(MAGIC.len() + FOOTER_RECORD)?;
    let footer = input.get(footer_at..footer_at + FOOTER_RECORD)?;
    if footer[0] != op::FOOTER {
        return None;
    }
    let summary_start = usize::try_from(u64::from_le_bytes(footer[9..17].try_into().ok()?)).ok()?;
    let crc = u32::from_le_bytes(footer[25..29].try_into().ok()?);
    let covered = input.get(summary_start..footer_at + FOOTER_RECORD - 4)?;
    if summary_start == 0 || crc == 0 || crc32fast::hash(covered) != crc {
        return None;
    }
    mcap::Summary::read(input).ok().flatten()
}
