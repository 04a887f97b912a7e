//! Why recording failed.

/// A recording that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP library failed.
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A file could not be opened or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A recording could not be read back.
    #[error(transparent)]
    Read(#[from] plunge_tools::recording::RecordingError),
    /// The writer thread stopped (its own error is reported by `finish`).
    #[error("the recording writer thread stopped early")]
    WriterGone,
    /// The writer thread panicked.
    #[error("the recording writer thread panicked")]
    WriterPanicked,
    /// A recording lacks what was asked for.
    #[error("{path}: {reason}")]
    Missing {
        /// The file.
        path: String,
        /// What is missing.
        reason: String,
    },
    /// A message could not be decoded.
    #[error("{path}: message {sequence} on {topic}: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// Channel topic.
        topic: String,
        /// Sequence number.
        sequence: u32,
        /// The decoder's message.
        reason: String,
    },
}
