//! An MCAP recording opened for reading: its summary and indexes when it has them (only the
//! chunks that hold a wanted channel in the time range are decompressed), a linear read up to
//! the first damage when it has not, and every CRC, offset and record checked on the way
//! ([`integrity`]), so a damaged file is reported where it is damaged and never read as
//! changed data.

mod consistency;
mod error;
mod file;
mod file_bytes;
mod filter;
pub mod integrity;
mod ordered;

pub use error::{mcap_error_text, ReplayError, Result};
pub use file::{McapFile, MetadataRecords};
pub use filter::{seconds_to_ns, MessageFilter};
pub use ordered::OrderedMessages;
