//! Recording runs to MCAP: the [`Recorder`] is a [`StepSink`](crate::physics::StepSink) that
//! copies what is due at each step and hands it to a writer thread, which encodes FlatBuffers
//! messages and writes zstd chunks with a full summary. Knows MCAP, never a contact law.
//!
//! Channels, schemas and encodings are those of `plunge-schemas`; big particle frames and
//! viewer scenes go into chunks of their own, so a reader of the small channels never
//! decompresses them, and every such chunk boundary is flushed to disk, so a killed process
//! loses at most the messages since the last frame.

mod capture;
mod encode;
pub mod error;
pub mod metadata;
pub mod options;
pub mod read;
mod recorder;
mod writer;

pub use capture::{CheckpointData, LogLevel, RecordHeader};
pub use encode::ViewerGeometry;
pub use error::RecordError;
pub use options::RecorderOptions;
pub use recorder::{ProjectileContext, Recorder, RecordingSummary};
