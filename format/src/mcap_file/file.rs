//! An MCAP recording opened for replay: its bytes, summary (if usable) and metadata.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use mcap::records::{ChunkIndex, MessageIndexEntry, Record};
use mcap::{Message, Summary};

use super::error::{ReplayError, Result};
use super::file_bytes::FileBytes;
use super::filter::MessageFilter;
use super::consistency;
use super::integrity::{self, Damage};
use super::ordered::OrderedMessages;

/// Metadata records by name, each a key → value map (a later record of the same name
/// replaces an earlier one).
pub type MetadataRecords = BTreeMap<String, BTreeMap<String, String>>;

/// A recording opened for reading, with what its summary says about it.
///
/// A finished file whose summary has chunk indexes is read chunk by chunk from disk (only the
/// chunks holding the wanted topics and times, see [`FileBytes`]); any other file (no
/// summary, truncated, unchunked) is read into memory and linearly.
pub struct McapFile {
    name: String,
    layout: Layout,
    /// Whether the file ends with its footer (its writer finished it).
    finished: bool,
    /// Whether its CRCs must all be there (a file plunge wrote: see
    /// [`integrity::written_by_plunge`]).
    crcs_required: bool,
    metadata: MetadataRecords,
    notes: Vec<String>,
}

/// How a recording is read.
enum Layout {
    /// A finished file with chunk indexes, read where they point.
    Indexed { bytes: FileBytes, summary: Box<Summary> },
    /// Any other file, held whole and read from its start.
    Linear(Vec<u8>),
}

impl std::fmt::Debug for McapFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapFile")
            .field("name", &self.name)
            .field("indexed", &self.summary().is_some())
            .field("metadata", &self.metadata)
            .finish()
    }
}

impl McapFile {
    /// Reads the finished recording at `path`; an unfinished one (no footer) is refused.
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, false)
    }

    /// Reads the file at `path`; with `allow_unfinished`, a file without its footer (cut short,
    /// or its writer killed) is read linearly up to its damage instead of being refused.
    pub fn open_with(path: &Path, allow_unfinished: bool) -> Result<Self> {
        let name = path.display().to_string();
        let io = |source| ReplayError::Io { path: name.clone(), source };
        let file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        Self::from_file_bytes(name, FileBytes::OnDisk { file, len }, allow_unfinished)
    }

    /// A finished recording from its bytes; `name` is used in messages.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self> {
        Self::from_bytes_with(name, bytes, false)
    }

    /// A recording from its bytes (see [`open_with`](Self::open_with)).
    pub fn from_bytes_with(name: impl Into<String>, bytes: Vec<u8>, allow_unfinished: bool) -> Result<Self> {
        Self::from_file_bytes(name.into(), FileBytes::Whole(bytes), allow_unfinished)
    }

    /// Before anything is read, the magic is checked and, in a finished file, the data- and
    /// summary-section CRCs, so a damaged byte anywhere refuses the file, naming the section.
    fn from_file_bytes(name: String, bytes: FileBytes, allow_unfinished: bool) -> Result<Self> {
        let damaged = |reason: String| ReplayError::Unavailable { path: name.clone(), reason };
        integrity::check_magic(&bytes).map_err(damaged)?;
        let mut notes = Vec::new();
        let finished = integrity::has_footer(&bytes);
        let crcs_required = integrity::written_by_plunge(&bytes);
        let summary = if finished {
            let data_end = integrity::check_section_crcs(&bytes, crcs_required).map_err(damaged)?;
            match bytes.summary().map_err(|e| damaged(format!("summary unreadable: {e}")))? {
                Some(s) if !s.chunk_indexes.is_empty() => {
                    integrity::check_chunk_layout(&s, data_end).map_err(damaged)?;
                    if crcs_required {
                        s.channels.values().try_for_each(|c| consistency::check_channel(c)).map_err(damaged)?;
                    }
                    Some(s)
                }
                Some(_) => {
                    notes.push("summary has no chunk indexes: reading the whole file".into());
                    None
                }
                None => {
                    notes.push("no summary: reading the whole file".into());
                    None
                }
            }
        } else if allow_unfinished {
            notes.push("not finished (no footer): reading what is there, up to its damage".into());
            None
        } else {
            return Err(damaged(
                "not finished: no footer at its end (cut short, or its writer was killed); `plunge-replay \
                 --allow-unfinished` reads the messages before the damage, `plunge-slice --recover` salvages them into a \
                 finished file (and `plunge resume --allow-unfinished` continues an impact from its last checkpoint)"
                    .into(),
            ));
        };
        let layout = match summary {
            Some(summary) => Layout::Indexed { bytes, summary: Box::new(summary) },
            None => Layout::Linear(bytes.into_whole().map_err(|source| ReplayError::Io { path: name.clone(), source })?),
        };
        let mut file = Self { name, layout, finished, crcs_required, metadata: BTreeMap::new(), notes };
        file.metadata = file.read_metadata()?;
        if file.crcs_required {
            consistency::check_agreement(&file)?;
        }
        Ok(file)
    }

    /// The file's name as given (for messages).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole file, for a file read linearly (`None` for an indexed one).
    pub(crate) fn linear_bytes(&self) -> Option<&[u8]> {
        match &self.layout {
            Layout::Linear(bytes) => Some(bytes),
            Layout::Indexed { .. } => None,
        }
    }

    /// The bytes and summary of an indexed file, or the error of a caller that needs them.
    fn indexed(&self) -> Result<(&FileBytes, &Summary)> {
        match &self.layout {
            Layout::Indexed { bytes, summary } => Ok((bytes, summary)),
            Layout::Linear(_) => Err(ReplayError::Invalid(format!("{}: an indexed read of a file without a usable summary", self.name))),
        }
    }

    /// The error of damage `reason` in this file, naming it.
    pub(crate) fn damaged(&self, reason: Damage) -> ReplayError {
        ReplayError::Unavailable { path: self.name.clone(), reason }
    }

    /// The messages of the chunk that `index` (of this file's summary) points to, in chunk
    /// order, the chunk checked first ([`integrity::indexed_chunk_messages`]).
    pub(crate) fn chunk_messages(&self, index: &ChunkIndex) -> Result<Vec<Message<'static>>> {
        let (bytes, summary) = self.indexed()?;
        let messages = integrity::indexed_chunk_messages(bytes, index, &summary.channels, self.crcs_required).map_err(|e| self.damaged(e))?;
        messages.iter().try_for_each(|m| self.check_message(m))?;
        Ok(messages)
    }

    /// The message at `offset` of the decompressed chunk that `index` points to.
    pub fn chunk_message_at(&self, index: &ChunkIndex, offset: u64) -> Result<Message<'static>> {
        let (bytes, summary) = self.indexed()?;
        let message = integrity::indexed_chunk_message_at(bytes, index, offset, &summary.channels, self.crcs_required).map_err(|e| self.damaged(e))?;
        self.check_message(&message)?;
        Ok(message)
    }

    /// Refuses, in a file plunge wrote, a message that contradicts its channel or its own
    /// payload ([`consistency::check_message`]).
    pub(crate) fn check_message(&self, message: &Message<'_>) -> Result<()> {
        if !self.crcs_required {
            return Ok(());
        }
        consistency::check_message(message, self.viewer_time_scale()).map_err(|e| self.damaged(e))
    }

    /// The message index entries of channel `channel_id` in the chunk that `index` points to.
    pub fn message_index_entries(&self, index: &ChunkIndex, channel_id: u16) -> Result<Vec<MessageIndexEntry>> {
        let (bytes, _) = self.indexed()?;
        integrity::message_index_entries(bytes, index, channel_id).map_err(|e| self.damaged(e))
    }

    /// Whether every CRC of the file must be there (plunge wrote it), and its other rules hold
    /// (`consistency`).
    pub(crate) fn crcs_required(&self) -> bool {
        self.crcs_required
    }

    /// Whether the file was finished: it ends with its footer (and its CRCs were checked).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The summary, if it has chunk indexes (otherwise the file is read linearly).
    pub fn summary(&self) -> Option<&Summary> {
        match &self.layout {
            Layout::Indexed { summary, .. } => Some(summary),
            Layout::Linear(_) => None,
        }
    }

    /// Remarks on how the file is read (no summary, …), for diagnostics.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Every metadata record.
    pub fn metadata(&self) -> &MetadataRecords {
        &self.metadata
    }

    /// The attachment called `name` (the first of that name), if any; from the summary's
    /// attachment index, or for a file without one from its top-level records.
    pub fn attachment(&self, name: &str) -> Result<Option<Vec<u8>>> {
        let unreadable = |at: u64, e: String| ReplayError::Unavailable { path: self.name.clone(), reason: format!("attachment at byte {at}: {e}") };
        let bytes = match &self.layout {
            Layout::Indexed { bytes, summary } => {
                let Some(index) = summary.attachment_indexes.iter().find(|a| a.name == name) else { return Ok(None) };
                let record = bytes.read(index.offset, index.length).map_err(|e| unreadable(index.offset, format!("its index points outside the file: {e}")))?;
                let at_start = mcap::records::AttachmentIndex { offset: 0, ..index.clone() };
                let a = mcap::read::attachment(&record, &at_start).map_err(|e| unreadable(index.offset, e.to_string()))?;
                return Ok(Some(a.data.into_owned()));
            }
            Layout::Linear(bytes) => bytes,
        };
        for record in integrity::top_level_records(bytes) {
            let Ok(r) = record else { break };
            if r.opcode == mcap::records::op::ATTACHMENT {
                if let Record::Attachment { header, data, .. } =
                    mcap::parse_record(r.opcode, r.body).map_err(|e| unreadable(r.at as u64, e.to_string()))?
                {
                    if header.name == name {
                        return Ok(Some(data.into_owned()));
                    }
                }
            }
        }
        Ok(None)
    }

    /// One metadata value, e.g. `("scene", "box.width_m")`.
    pub fn metadata_value(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    /// One metadata value parsed as a number, if present and numeric.
    pub fn metadata_f64(&self, record: &str, key: &str) -> Option<f64> {
        self.metadata_value(record, key)?.trim().parse().ok()
    }

    /// Log time per simulated time: the `run` record's `viewer_time_scale` (1 if absent).
    pub fn viewer_time_scale(&self) -> f64 {
        self.metadata_f64("run", "viewer_time_scale").filter(|s| s.is_finite() && *s > 0.0).unwrap_or(1.0)
    }

    /// The topics `filter` selects that have messages (per the summary's statistics, when
    /// present), known without reading any message; `None` for a file read linearly.
    pub fn selected_topics(&self, filter: &MessageFilter) -> Option<BTreeSet<String>> {
        let summary = self.summary()?;
        let counts = summary.stats.as_ref().map(|s| &s.channel_message_counts);
        Some(
            summary
                .channels
                .values()
                .filter(|c| filter.keeps_topic(&c.topic))
                .filter(|c| counts.is_none_or(|counts| counts.get(&c.id).is_some_and(|n| *n > 0)))
                .map(|c| c.topic.clone())
                .collect(),
        )
    }

    /// The messages `filter` selects, in log-time order (ties in file order).
    pub fn messages(&self, filter: &MessageFilter) -> OrderedMessages<'_> {
        OrderedMessages::new(self, filter.clone())
    }

    /// Refuses, in a file plunge wrote (which writes each record once), a metadata record whose
    /// name an earlier one already has: which of the two to believe is not the reader's guess.
    fn refuse_second_record(&self, seen: &MetadataRecords, name: &str, at: u64) -> Result<()> {
        if self.crcs_required && seen.contains_key(name) {
            return Err(self.damaged(format!("metadata record `{name}` at byte {at} is the second of that name: the file contradicts itself")));
        }
        Ok(())
    }

    fn read_metadata(&mut self) -> Result<MetadataRecords> {
        let mut out = BTreeMap::new();
        let bytes = match &self.layout {
            Layout::Indexed { bytes, summary } if !summary.metadata_indexes.is_empty() => {
                for index in &summary.metadata_indexes {
                    let record = bytes.read(index.offset, index.length).map_err(|e| ReplayError::Unavailable {
                        path: self.name.clone(),
                        reason: format!("metadata index `{}` points outside the file (byte {}, length {}): {e}", index.name, index.offset, index.length),
                    })?;
                    let at_start = mcap::records::MetadataIndex { offset: 0, ..index.clone() };
                    let m = mcap::read::metadata(&record, &at_start).map_err(|e| {
                        self.damaged(format!("metadata record `{}` at byte {}: {}", index.name, index.offset, super::mcap_error_text(&e)))
                    })?;
                    self.refuse_second_record(&out, &m.name, index.offset)?;
                    out.insert(m.name, m.metadata);
                }
                return Ok(out);
            }
            // A summary without metadata indexes (another writer's choice): scan the whole file.
            Layout::Indexed { bytes, .. } => bytes.read(0, bytes.len()).map_err(|reason| self.damaged(reason))?,
            Layout::Linear(bytes) => std::borrow::Cow::Borrowed(&bytes[..]),
        };
        // Linear scan of the top level: only metadata records are parsed, chunks are skipped.
        for record in integrity::top_level_records(&bytes) {
            match record {
                Ok(r) if r.opcode == mcap::records::op::METADATA => match mcap::parse_record(r.opcode, r.body) {
                    Ok(Record::Metadata(m)) => {
                        self.refuse_second_record(&out, &m.name, r.at as u64)?;
                        out.insert(m.name, m.metadata);
                    }
                    Ok(_) | Err(_) => {
                        self.notes.push(format!("metadata record at byte {} unreadable: scan stopped", r.at));
                        break;
                    }
                },
                Ok(_) => {}
                Err(e) => {
                    self.notes.push(format!("metadata scan stopped: {e}"));
                    break;
                }
            }
        }
        Ok(out)
    }
}
