//! The error of reading a recording, and of every replay operation built on the reading
//! (`plunge-replay`'s decoding, tables and pictures: one type for a replay's whole stream).

/// What can go wrong while replaying a recording. Every variant names the file; decode
/// failures also name the topic and the message's sequence number.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file (or an output file) could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A message could not be decoded with its channel's schema.
    #[error("{path}: topic {topic}, sequence {sequence}: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// The message's topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// Why decoding failed.
        reason: String,
    },
    /// The topic regexes are invalid, or both kinds were given.
    #[error(transparent)]
    Topics(#[from] crate::topic_filter::TopicFilterError),
    /// The request cannot be satisfied by this recording (no such frame, several topics
    /// for CSV, …).
    #[error("{path}: {reason}")]
    Unavailable {
        /// The file.
        path: String,
        /// What is missing.
        reason: String,
    },
    /// An argument is invalid whatever the recording (bad time range, unknown picture
    /// format, …).
    #[error("{0}")]
    Invalid(String),
    /// Drawing the picture failed.
    #[error("{path}: drawing: {reason}")]
    Draw {
        /// The picture file.
        path: String,
        /// The backend's message.
        reason: String,
    },
}

/// Shorthand for results of this module.
pub type Result<T, E = ReplayError> = std::result::Result<T, E>;

/// A reader error on one line: a record that does not parse gets the parser's root cause (with
/// its position inside the record) instead of its multi-line, coloured backtrace.
pub fn mcap_error_text(error: &mcap::McapError) -> String {
    match error {
        mcap::McapError::Parse(parse) => {
            let cause = parse.root_cause().to_string();
            format!("record parse failed: {}", cause.split_whitespace().collect::<Vec<_>>().join(" "))
        }
        other => other.to_string(),
    }
}
