//! An MCAP recording opened for replay: its bytes, summary (if usable) and metadata.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use mcap::read::{LinearReader, Options};
use mcap::records::Record;
use mcap::Summary;

use super::error::{ReplayError, Result};
use super::filter::MessageFilter;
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
    /// Reads the file at `path`.
    pub fn open(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ReplayError::Io { path: name.clone(), source })?;
        Self::from_bytes(name, bytes)
    }

    /// A recording from its bytes; `name` is used in messages.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self> {
        let name = name.into();
        let mut notes = Vec::new();
        let summary = match Summary::read(&bytes) {
            Ok(Some(s)) if !s.chunk_indexes.is_empty() => Some(s),
            Ok(Some(_)) => {
                notes.push("summary has no chunk indexes: reading the whole file".into());
                None
            }
            Ok(None) => {
                notes.push("no summary: reading the whole file".into());
                None
            }
            Err(e) => {
                notes.push(format!("summary unreadable ({e}): reading the whole file"));
                None
            }
        };
        let mut file = Self { name, bytes, summary, metadata: BTreeMap::new(), notes };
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
                let m = mcap::read::metadata(&self.bytes, index).map_err(|e| self.mcap_error(e))?;
                out.insert(m.name, m.metadata);
            }
            return Ok(out);
        }
        // Linear scan: chunks are skipped without decompressing them.
        let reader = LinearReader::new_with_options(&self.bytes, Options::IgnoreEndMagic.into())
            .map_err(|e| self.mcap_error(e))?;
        for record in reader {
            match record {
                Ok(Record::Metadata(m)) => {
                    out.insert(m.name, m.metadata);
                }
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
