//! Why recording failed.

/// A recording that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP library failed.
    #[error("mcap: {}", with_causes(.0))]
    Mcap(#[from] mcap::McapError),
    /// A file could not be opened or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The destination cannot take the file (its folder is missing, it is no regular file).
    #[error("{0}")]
    Destination(std::io::Error),
    /// A recording could not be read back.
    #[error(transparent)]
    Read(#[from] plunge_format::recording::RecordingError),
    /// The writer thread stopped without an error of its own (it was finished already).
    #[error("the recording writer thread stopped early")]
    WriterGone,
    /// Writing the recording failed (a full disk, say): the file keeps its temporary name.
    #[error("writing {partial} failed: {source} (the file keeps this temporary name; `plunge-slice --recover` reads what it holds)")]
    Writing {
        /// The temporary file.
        partial: String,
        /// The writer's error.
        source: Box<RecordError>,
    },
    /// A copied message is on a topic this recording has no channel for.
    #[error("no channel for the topic {0} of a copied message (the recordings were made with different options)")]
    UnknownTopic(String),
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

/// An error's message followed by those of its causes ("I/O error …: No space left on device
/// (os error 28)"): the MCAP library's I/O errors keep the operating system's reason as their
/// source, which their own message leaves out.
fn with_causes(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let more = c.to_string();
        if !text.contains(&more) {
            text = format!("{text}: {more}");
        }
        cause = c.source();
    }
    text
}
