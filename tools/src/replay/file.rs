//! An MCAP recording opened for replay: its bytes, summary (if usable) and metadata.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use mcap::records::Record;
use mcap::Summary;

use super::error::{ReplayError, Result};
use super::filter::MessageFilter;
use super::integrity;
use super::ordered::OrderedMessages;

/// Metadata records by name, each a key → value map (a later record of the same name
/// replaces an earlier one).
pub type MetadataRecords = BTreeMap<String, BTreeMap<String, String>>;

/// A recording held in memory, with what its summary says about it.
///
/// A file whose summary has chunk indexes is read chunk by chunk (only the chunks holding
/// the wanted topics and times); any other file (no summary, truncated, unchunked) is
/// read linearly.
pub struct McapFile {
    name: String,
    bytes: Vec<u8>,
    summary: Option<Summary>,
    /// Whether the file ends with its footer (its writer finished it).
    finished: bool,
    metadata: MetadataRecords,
    notes: Vec<String>,
}

impl std::fmt::Debug for McapFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapFile")
            .field("name", &self.name)
            .field("bytes", &self.bytes.len())
            .field("indexed", &self.summary.is_some())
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
        let bytes = std::fs::read(path).map_err(|source| ReplayError::Io { path: name.clone(), source })?;
        Self::from_bytes_with(name, bytes, allow_unfinished)
    }

    /// A finished recording from its bytes; `name` is used in messages.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self> {
        Self::from_bytes_with(name, bytes, false)
    }

    /// A recording from its bytes (see [`open_with`](Self::open_with)). Before anything is
    /// read, the magic is checked and, in a finished file, the data- and summary-section CRCs,
    /// so a damaged byte anywhere refuses the file, naming the section.
    pub fn from_bytes_with(name: impl Into<String>, bytes: Vec<u8>, allow_unfinished: bool) -> Result<Self> {
        let name = name.into();
        let damaged = |reason: String| ReplayError::Unavailable { path: name.clone(), reason };
        integrity::check_magic(&bytes).map_err(damaged)?;
        let mut notes = Vec::new();
        let finished = integrity::has_footer(&bytes);
        let summary = if finished {
            integrity::check_section_crcs(&bytes).map_err(damaged)?;
            match Summary::read(&bytes).map_err(|e| damaged(format!("summary unreadable: {e}")))? {
                Some(s) if !s.chunk_indexes.is_empty() => Some(s),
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
                "not finished: no footer at its end (cut short, or its writer was killed); --allow-unfinished reads \
                 the messages before the damage, `plunge-slice --recover` salvages them into a finished file"
                    .into(),
            ));
        };
        let mut file = Self { name, bytes, summary, finished, metadata: BTreeMap::new(), notes };
        file.metadata = file.read_metadata()?;
        Ok(file)
    }

    /// The file's name as given (for messages).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole file.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Whether the file was finished: it ends with its footer (and its CRCs were checked).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The summary, if it has chunk indexes (otherwise the file is read linearly).
    pub fn summary(&self) -> Option<&Summary> {
        self.summary.as_ref()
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
        if let Some(summary) = &self.summary {
            let Some(index) = summary.attachment_indexes.iter().find(|a| a.name == name) else { return Ok(None) };
            if !integrity::index_in_file(index.offset, index.length, self.bytes.len()) {
                return Err(unreadable(index.offset, format!("its index (length {}) points outside the file", index.length)));
            }
            let a = mcap::read::attachment(&self.bytes, index).map_err(|e| unreadable(index.offset, e.to_string()))?;
            return Ok(Some(a.data.into_owned()));
        }
        for record in integrity::top_level_records(&self.bytes) {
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
        let summary = self.summary.as_ref()?;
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

    /// Wraps an MCAP error with the file name.
    pub(crate) fn mcap_error(&self, source: mcap::McapError) -> ReplayError {
        ReplayError::Mcap { path: self.name.clone(), source }
    }

    fn read_metadata(&mut self) -> Result<MetadataRecords> {
        let mut out = BTreeMap::new();
        if let Some(summary) = self.summary.as_ref().filter(|s| !s.metadata_indexes.is_empty()) {
            for index in &summary.metadata_indexes {
                if !integrity::index_in_file(index.offset, index.length, self.bytes.len()) {
                    return Err(ReplayError::Unavailable {
                        path: self.name.clone(),
                        reason: format!("metadata index `{}` points outside the file (byte {}, length {})", index.name, index.offset, index.length),
                    });
                }
                let m = mcap::read::metadata(&self.bytes, index).map_err(|e| self.mcap_error(e))?;
                out.insert(m.name, m.metadata);
            }
            return Ok(out);
        }
        // Linear scan of the top level: only metadata records are parsed, chunks are skipped.
        for record in integrity::top_level_records(&self.bytes) {
            match record {
                Ok(r) if r.opcode == mcap::records::op::METADATA => match mcap::parse_record(r.opcode, r.body) {
                    Ok(Record::Metadata(m)) => {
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
