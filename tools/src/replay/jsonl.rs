//! JSON lines output: one object per message.

use std::io::Write;

use super::decoded::DecodedMessage;

/// Writes `message` as one JSON line in the envelope of `mcap cat --json`,
/// `{"topic":…,"sequence":…,"log_time":…,"publish_time":…,"data":{…}}` (times in decimal
/// seconds of log time; the payload's fields with their schema names, see [`super::decoded`]
/// for number formatting).
pub fn write_json_line(out: &mut impl Write, message: &DecodedMessage) -> std::io::Result<()> {
    // `io::Error::from` passes I/O errors (a closed pipe) through with their kind.
    serde_json::to_writer(&mut *out, message).map_err(std::io::Error::from)?;
    out.write_all(b"\n")
}
