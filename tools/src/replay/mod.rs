//! `plunge-replay`: a recording's messages decoded, the bed at a time, and pictures.
//!
//! Everything is computed from the MCAP file alone:
//!
//! - [`stream()`]: the messages selected by a [`MessageFilter`] (topic regexes, log-time range
//!   `[start, end)`), decoded ([`decoded`]) in log-time order, as JSON lines ([`jsonl`]) or as
//!   the CSV table of one topic ([`csv`]), optionally paced in simulated time ([`pace`]);
//! - [`bed_state_at`]: the `/particles/state` frame at or just before a simulated time, written
//!   by [`write_bed_state_csv`];
//! - [`draw_picture`]: a row of panels (the paper's Figure 1), one frame per time, discs at
//!   world size coloured by speed, the projectile in the viewer's orange, the box walls, a scale bar.
//!
//! A file with a summary is read through its chunk indexes: only chunks that hold a selected
//! channel (the keys of `ChunkIndex::message_index_offsets`) in the time range are
//! decompressed, and frames are located through the message indexes. A file without a usable
//! summary (unfinished, truncated after the data section, written without summary records) is
//! read linearly instead, with the same results.
//!
//! ```no_run
//! use plunge_tools::replay::{stream, McapFile, MessageFilter, StreamOptions};
//!
//! let file = McapFile::open("run-seed1-v35mps.mcap".as_ref())?;
//! let filter = MessageFilter::new(&["/energy".into()], &[], 0, None)?;
//! stream(&file, &filter, StreamOptions::default(), &mut std::io::stdout().lock())?;
//! # Ok::<(), plunge_tools::replay::ReplayError>(())
//! ```

mod bed_state;
pub mod colour;
pub mod csv;
pub(crate) mod decode;
mod draw;
pub mod decoded;
mod frames;
mod geometry;
pub mod jsonl;
mod layout;
pub mod pace;
mod picture;
mod stream;
pub mod xyz;

pub use bed_state::{bed_state_at, write_bed_state_csv, BED_STATE_HEADER};
pub use decode::{decode_message, decode_payload, DecodeOptions};
pub use decoded::{Decoded, DecodedMessage, ParticleFrame};
// The reading layer the replay is built on (plunge-format), named here as the replay's own API.
pub use plunge_format::mcap_file::{integrity, mcap_error_text, seconds_to_ns, McapFile, MessageFilter, MetadataRecords, ReplayError, Result};
pub use frames::{FrameCatalogue, RecordedFrame, TIME_TOLERANCE_S};
pub use geometry::{box_geometry, projectile_index, BoxGeometry, ProjectileChoice};
pub use plunge_format::mcap_file::OrderedMessages;
pub use pace::Pacer;
pub use picture::{
    draw_picture, PanelReport, PictureOptions, PictureReport, DEFAULT_PANELS, MIN_DISC_RADIUS_PX,
    SPEED_SCALE_QUANTILE,
};
pub use stream::{stream, OutputFormat, StreamOptions, StreamReport};
