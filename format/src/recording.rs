//! Opening a recording and reading only what is asked for.
//!
//! Messages of the wanted topics come from the chunks whose index says they hold those
//! channels (through [`crate::mcap_file::McapFile`]), so a reader of `/projectile/state` never
//! decompresses particle frames. An unfinished file is read linearly up to its damage.

use std::collections::BTreeMap;
use std::path::Path;

/// A recording that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The reader failed, or a message does not decode with its schema.
    #[error(transparent)]
    Read(#[from] crate::mcap_file::ReplayError),
    /// Something the analysis needs is missing.
    #[error("{path}: {what}")]
    Missing {
        /// The file.
        path: String,
        /// What is missing.
        what: String,
    },
}

/// One message as read: topic, header fields and payload.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedMessage {
    /// Channel topic.
    pub topic: String,
    /// Per-channel sequence number.
    pub sequence: u32,
    /// Log time (ns).
    pub log_time_ns: u64,
    /// Encoded payload.
    pub data: Vec<u8>,
}

impl RecordedMessage {
    /// The message as the MCAP reader gave it.
    fn of(m: mcap::Message<'_>) -> Self {
        Self { topic: m.channel.topic.clone(), sequence: m.sequence, log_time_ns: m.log_time, data: m.data.into_owned() }
    }
}

/// A recording opened for analysis: a [`McapFile`](crate::mcap_file::McapFile) (the one
/// reader of this crate) with the answers the analysis needs.
pub struct Recording {
    file: crate::mcap_file::McapFile,
}

impl Recording {
    /// Reads the finished recording at `path` (see [`McapFile::open`](crate::mcap_file::McapFile::open)).
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        Self::open_with(path, false)
    }

    /// Reads the recording at `path`; with `allow_unfinished`, also one without its footer.
    pub fn open_with(path: &Path, allow_unfinished: bool) -> Result<Self, RecordingError> {
        Ok(Self { file: crate::mcap_file::McapFile::open_with(path, allow_unfinished)? })
    }

    /// The attachment called `name`, if the recording has one.
    pub fn attachment(&self, name: &str) -> Result<Option<Vec<u8>>, RecordingError> {
        Ok(self.file.attachment(name)?)
    }

    /// The file's path, for messages.
    pub fn path(&self) -> &str {
        self.file.name()
    }

    /// Whether the file was finished (it ends with its footer).
    pub fn is_finished(&self) -> bool {
        self.file.is_finished()
    }

    /// Every message of `topics`, in log-time order (ties in file order), reading only the
    /// chunks that hold them.
    pub fn messages(&self, topics: &[&str]) -> Result<Vec<RecordedMessage>, RecordingError> {
        match self.messages_before_damage(topics)? {
            (messages, None) => Ok(messages),
            (_, Some(damage)) => Err(damage),
        }
    }

    /// As [`messages`](Self::messages), but a read that ends at damage (an unfinished file read
    /// with `allow_unfinished`) returns the messages before it, with the damage.
    pub fn messages_before_damage(&self, topics: &[&str]) -> Result<(Vec<RecordedMessage>, Option<RecordingError>), RecordingError> {
        let mut out = Vec::new();
        for m in self.stream(crate::mcap_file::MessageFilter::exact_topics(topics)) {
            match m {
                Ok(m) => out.push(m),
                Err(e) => return Ok((out, Some(e))),
            }
        }
        Ok((out, None))
    }

    /// Every message, in log-time order (ties in file order), one at a time: a read that ends
    /// at damage (an unfinished file read with `allow_unfinished`) ends with its error.
    pub fn every_message(&self) -> impl Iterator<Item = Result<RecordedMessage, RecordingError>> + '_ {
        self.stream(crate::mcap_file::MessageFilter::all())
    }

    /// The messages `filter` keeps, in log-time order, one at a time.
    fn stream(&self, filter: crate::mcap_file::MessageFilter) -> impl Iterator<Item = Result<RecordedMessage, RecordingError>> + '_ {
        self.file.messages(&filter).map(|m| m.map(RecordedMessage::of).map_err(RecordingError::from))
    }

    /// The first and the last message of `topic`. With a summary only the chunks that can
    /// hold them are read (the ones with the earliest start and the latest end time).
    pub fn first_and_last(&self, topic: &str) -> Result<(RecordedMessage, RecordedMessage), RecordingError> {
        let missing = || RecordingError::Missing { path: self.path().to_string(), what: format!("no {topic} message") };
        // Without message indexes (another writer's choice, or indexes lost) the chunks say
        // nothing of their channels: every message is read.
        let message_indexes = self.file.summary().is_some_and(|s| s.chunk_indexes.iter().any(|c| !c.message_index_offsets.is_empty()));
        let messages = match self.file.summary().filter(|_| message_indexes) {
            Some(summary) => {
                let id = summary.channels.iter().find(|(_, c)| c.topic == topic).map(|(id, _)| *id).ok_or_else(missing)?;
                let holding: Vec<&mcap::records::ChunkIndex> =
                    summary.chunk_indexes.iter().filter(|c| c.message_index_offsets.contains_key(&id)).collect();
                let first = holding.iter().min_by_key(|c| (c.message_start_time, c.chunk_start_offset));
                let last = holding.iter().max_by_key(|c| (c.message_end_time, c.chunk_start_offset));
                let mut out = Vec::new();
                for chunk in first.into_iter().chain(last) {
                    let messages = self.file.chunk_messages(chunk)?;
                    out.extend(messages.into_iter().filter(|m| m.channel.id == id).map(RecordedMessage::of));
                }
                out.sort_by_key(|m| m.log_time_ns);
                out
            }
            None => self.messages(&[topic])?,
        };
        match (messages.first(), messages.last()) {
            (Some(a), Some(b)) => Ok((a.clone(), b.clone())),
            _ => Err(missing()),
        }
    }

    /// Metadata records by name (a finished file only).
    pub fn metadata(&self) -> Result<BTreeMap<String, BTreeMap<String, String>>, RecordingError> {
        if !self.is_finished() {
            return Err(RecordingError::Missing {
                path: self.path().to_string(),
                what: "not finished (no footer): cut short or its writer killed; plunge-slice --recover salvages it".into(),
            });
        }
        Ok(self.file.metadata().clone())
    }

    /// The metadata records there are, also in an unfinished file (whose closing records, such
    /// as a run's outcome, are missing).
    pub fn metadata_so_far(&self) -> &BTreeMap<String, BTreeMap<String, String>> {
        self.file.metadata()
    }

    /// A number from metadata record `record`, key `key`.
    pub fn metadata_number(
        metadata: &BTreeMap<String, BTreeMap<String, String>>,
        path: &str,
        record: &str,
        key: &str,
    ) -> Result<f64, RecordingError> {
        metadata
            .get(record)
            .and_then(|m| m.get(key))
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| RecordingError::Missing { path: path.into(), what: format!("metadata {record}.{key}") })
    }
}
