//! Integrity of a recording before its data is used: the file is an MCAP file, its data and
//! summary sections match their CRCs (so one flipped byte anywhere is caught before a value
//! is read), and every chunk is decompressed with its declared sizes bounded, its CRC checked
//! and its records parsed within its own bytes, so no declared length can make a reader
//! allocate beyond [`MAX_CHUNK_BYTES`] or read past the end.
//!
//! The offsets of the data-end and footer records follow the MCAP specification: the file
//! ends with the footer record (1 + 8 + 20 bytes) and the magic (8 bytes); the data section
//! (from byte 0, magic included) ends where the data-end record (1 + 8 + 4 bytes) begins.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;

use mcap::records::{op, ChunkHeader, ChunkIndex, MessageIndexEntry, Record};
use mcap::{Channel, Message, McapError};

use mcap::MAGIC;

use super::file_bytes::FileBytes;

/// Largest uncompressed chunk accepted (1 GiB): plunge writes chunks of a few MiB (one viewer
/// scene of a 100,000-disc bed is about 12 MB); a larger declared size is damage.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Length of the footer record: opcode, length, summary start, summary offset start, CRC.
const FOOTER_RECORD: usize = 1 + 8 + 8 + 8 + 4;
/// Length of the data-end record: opcode, length, CRC.
const DATA_END_RECORD: usize = 1 + 8 + 4;
/// Opcode and length before every record's body.
const RECORD_PREFIX: usize = 1 + 8;

/// Why a file cannot be trusted, naming the record and byte offset.
pub type Damage = String;

/// Refuses a file that does not start with the MCAP magic.
pub fn check_magic(bytes: &FileBytes) -> Result<(), Damage> {
    match bytes.len() {
        0 => Err("empty file (0 bytes): not an MCAP recording".into()),
        n if n < MAGIC.len() as u64 || *bytes.read(0, MAGIC.len() as u64)? != *MAGIC => {
            Err("not an MCAP file (it does not start with the MCAP magic bytes)".into())
        }
        _ => Ok(()),
    }
}

/// Prefix of the `library` field of the header of every file plunge's tools write (the
/// simulator's recorder and `plunge-slice`, which keeps its input's).
pub const PLUNGE_LIBRARY_PREFIX: &str = "plunge ";

/// Whether the file's header names plunge as its writer. plunge computes every CRC (chunks,
/// data and summary sections), so in its files a CRC of 0 is damage, not "not computed".
pub fn written_by_plunge(bytes: &FileBytes) -> bool {
    let Ok(prefix) = bytes.read(MAGIC.len() as u64, RECORD_PREFIX as u64) else { return false };
    let Some(length) = u64_at(&prefix, 1).filter(|l| prefix[0] == op::HEADER && *l <= 4096) else { return false };
    let Ok(body) = bytes.read((MAGIC.len() + RECORD_PREFIX) as u64, length) else { return false };
    matches!(mcap::parse_record(op::HEADER, &body), Ok(Record::Header(h)) if h.library.starts_with(PLUNGE_LIBRARY_PREFIX))
}

/// Whether the file ends with a footer record and the magic (it was finished).
pub fn has_footer(bytes: &FileBytes) -> bool {
    let tail_len = (MAGIC.len() + FOOTER_RECORD) as u64;
    if bytes.len() < MAGIC.len() as u64 + tail_len {
        return false;
    }
    let Ok(tail) = bytes.tail(tail_len) else { return false };
    tail.ends_with(MAGIC) && tail[0] == op::FOOTER && u64_at(&tail, 1) == Some(20)
}

/// Checks the data-section and summary-section CRCs of a finished file. A CRC stored as 0
/// means "not computed" and is not checked, unless `crcs_required` (a file plunge wrote, which
/// always computes them): then it is damage. Returns where the data-end record starts (the
/// end of the data section).
pub fn check_section_crcs(bytes: &FileBytes, crcs_required: bool) -> Result<u64, Damage> {
    let n = bytes.len();
    let footer_at = n.checked_sub((MAGIC.len() + FOOTER_RECORD) as u64).ok_or("too short for an MCAP footer")?;
    let footer = bytes.read(footer_at, FOOTER_RECORD as u64)?;
    if footer[0] != op::FOOTER || u64_at(&footer, 1) != Some(20) {
        return Err(format!("no footer record at byte {footer_at}"));
    }
    let summary_start = u64_at(&footer, 9).ok_or("footer cut")?;
    let summary_crc = u32::from_le_bytes([footer[25], footer[26], footer[27], footer[28]]);
    // Where the data section ends: before the summary, or before the footer without one.
    let data_end_at = match summary_start {
        0 => footer_at,
        s if s <= footer_at => s,
        s => return Err(format!("footer at byte {footer_at}: summary start {s} is past the footer")),
    }
    .checked_sub(DATA_END_RECORD as u64)
    .ok_or("too short for a data-end record")?;
    let data_end = bytes.read(data_end_at, DATA_END_RECORD as u64)?;
    if data_end[0] != op::DATA_END || u64_at(&data_end, 1) != Some(4) {
        return Err(format!("no data-end record at byte {data_end_at} (the footer's summary start is damaged?)"));
    }
    let data_crc = u32::from_le_bytes([data_end[9], data_end[10], data_end[11], data_end[12]]);
    if crcs_required && data_crc == 0 {
        return Err(format!("data-end record at byte {data_end_at}: a zero data-section CRC in a file plunge wrote (it always computes one): the file is damaged"));
    }
    if crcs_required && summary_start != 0 && summary_crc == 0 {
        return Err(format!("footer at byte {footer_at}: a zero summary CRC in a file plunge wrote (it always computes one): the file is damaged"));
    }
    if data_crc != 0 {
        let computed = bytes.crc32_of_prefix(data_end_at)?;
        if computed != data_crc {
            return Err(format!(
                "data section (bytes 0–{data_end_at}) fails its CRC (stored {data_crc:08X}, computed {computed:08X}): the file is damaged"
            ));
        }
    }
    if summary_start != 0 && summary_crc != 0 {
        // The summary CRC covers the summary section and the footer up to its CRC field.
        let covered = bytes.read(summary_start, footer_at + FOOTER_RECORD as u64 - 4 - summary_start)?;
        let computed = crc32fast::hash(&covered);
        if computed != summary_crc {
            return Err(format!(
                "summary section (bytes {summary_start}–{footer_at}) fails its CRC (stored {summary_crc:08X}, computed {computed:08X}): the file is damaged"
            ));
        }
    }
    Ok(data_end_at)
}

/// The record (opcode, length and body) that an index puts at `at` with `length` bytes, if it
/// is there, is of kind `opcode` and its length field agrees with the index.
fn indexed_record<'b>(bytes: &'b FileBytes, at: u64, length: u64, opcode: u8, what: &str) -> Result<Cow<'b, [u8]>, Damage> {
    let no_record = || format!("{what} index points to no {what} record at byte {at} (length {length})");
    let record = bytes.read(at, length).map_err(|_| no_record())?;
    if record.len() < RECORD_PREFIX || record[0] != opcode || u64_at(&record, 1) != Some((record.len() - RECORD_PREFIX) as u64) {
        return Err(no_record());
    }
    Ok(record)
}

/// The decompressed contents of the chunk that `index` points to: the record checked against
/// the index (its times, sizes and compression are the index's), its sizes bounded and its
/// CRC checked (a zero CRC is damage when `crcs_required`).
fn indexed_chunk_contents(bytes: &FileBytes, index: &ChunkIndex, crcs_required: bool) -> Result<Vec<u8>, Damage> {
    let at = index.chunk_start_offset;
    let record = indexed_record(bytes, at, index.chunk_length, op::CHUNK, "chunk")?;
    match mcap::parse_record(op::CHUNK, &record[RECORD_PREFIX..]).map_err(|e| format!("chunk at byte {at}: {e}"))? {
        Record::Chunk { header, data } => {
            let claims = (index.message_start_time, index.message_end_time, index.uncompressed_size, index.compressed_size, index.compression.as_str());
            let holds = (header.message_start_time, header.message_end_time, header.uncompressed_size, header.compressed_size, header.compression.as_str());
            if claims != holds {
                return Err(format!(
                    "the chunk index of the chunk at byte {at} does not describe it (index: log times {}–{} ns, {} bytes, {} compressed, `{}`; \
                     chunk: {}–{} ns, {} bytes, {} compressed, `{}`): the summary is damaged",
                    claims.0, claims.1, claims.2, claims.3, claims.4, holds.0, holds.1, holds.2, holds.3, holds.4
                ));
            }
            decompress_chunk(&header, &data, crcs_required).map_err(|e| format!("chunk at byte {at}: {e}"))
        }
        _ => Err(format!("chunk at byte {at}: not a chunk")),
    }
}

/// Checks that the messages of the chunk that `index` points to are what the index claims:
/// log times within its time range and, for all of the chunk's messages (`whole_chunk`), the
/// channels of its message indexes; for one message of it, a channel among them.
fn check_messages_against_index(index: &ChunkIndex, messages: &[Message<'static>], whole_chunk: bool) -> Result<(), Damage> {
    let at = index.chunk_start_offset;
    if let Some(m) = messages.iter().find(|m| m.log_time < index.message_start_time || m.log_time > index.message_end_time) {
        return Err(format!(
            "chunk at byte {at}: {} message {} has log time {} ns, outside the {}–{} ns its chunk claims: the file is damaged",
            m.channel.topic, m.sequence, m.log_time, index.message_start_time, index.message_end_time
        ));
    }
    if !index.message_index_offsets.is_empty() {
        let held: std::collections::BTreeSet<u16> = messages.iter().map(|m| m.channel.id).collect();
        let indexed: std::collections::BTreeSet<u16> = index.message_index_offsets.keys().copied().collect();
        if (whole_chunk && held != indexed) || !held.is_subset(&indexed) {
            return Err(format!(
                "chunk at byte {at}: holds messages of channels {held:?}, its index lists channels {indexed:?}: the summary is damaged"
            ));
        }
    }
    Ok(())
}

/// Checks what the summary's chunk indexes claim about the file's layout before any chunk is
/// read: each points into the data section (`data_end`: where the data-end record starts),
/// after the previous one, and none overlaps the next; the statistics count as many chunks.
pub fn check_chunk_layout(summary: &mcap::Summary, data_end: u64) -> Result<(), Damage> {
    let mut indexes: Vec<&ChunkIndex> = summary.chunk_indexes.iter().collect();
    indexes.sort_by_key(|c| c.chunk_start_offset);
    let mut previous_end = MAGIC.len() as u64;
    for c in indexes {
        let end = c.chunk_start_offset.checked_add(c.chunk_length).and_then(|e| e.checked_add(c.message_index_length));
        match end {
            Some(end) if c.chunk_start_offset >= previous_end && end <= data_end => previous_end = end,
            _ => {
                return Err(format!(
                    "the chunk index of the chunk at byte {} (length {}, message indexes {}) overlaps another indexed chunk \
                     or leaves the data section (bytes {}–{data_end}): the summary is damaged",
                    c.chunk_start_offset,
                    c.chunk_length,
                    c.message_index_length,
                    MAGIC.len()
                ))
            }
        }
        if c.message_start_time > c.message_end_time {
            return Err(format!("the chunk index of the chunk at byte {} starts after it ends: the summary is damaged", c.chunk_start_offset));
        }
    }
    if let Some(stats) = &summary.stats {
        if stats.chunk_count as usize != summary.chunk_indexes.len() {
            return Err(format!(
                "the statistics count {} chunks, the summary indexes {}: the summary is damaged",
                stats.chunk_count,
                summary.chunk_indexes.len()
            ));
        }
    }
    Ok(())
}

/// The messages of the chunk that `index` points to, in chunk order, with the channels of
/// `channels`; the chunk's bounds, sizes and CRC are checked before any message is returned.
pub fn indexed_chunk_messages(
    bytes: &FileBytes,
    index: &ChunkIndex,
    channels: &HashMap<u16, Arc<Channel<'static>>>,
    crcs_required: bool,
) -> Result<Vec<Message<'static>>, Damage> {
    let plain = indexed_chunk_contents(bytes, index, crcs_required)?;
    let mut channels = channels.clone();
    let messages =
        records_into_messages(&plain, &mut channels, None).map_err(|e| format!("chunk at byte {}: {e}", index.chunk_start_offset))?;
    check_messages_against_index(index, &messages, true)?;
    Ok(messages)
}

/// The message at `offset` of the decompressed chunk that `index` points to (an entry of its
/// message index); the chunk is checked as in [`indexed_chunk_messages`].
pub fn indexed_chunk_message_at(
    bytes: &FileBytes,
    index: &ChunkIndex,
    offset: u64,
    channels: &HashMap<u16, Arc<Channel<'static>>>,
    crcs_required: bool,
) -> Result<Message<'static>, Damage> {
    let at = index.chunk_start_offset;
    let plain = indexed_chunk_contents(bytes, index, crcs_required)?;
    let not_a_message = || format!("chunk at byte {at}: its message index points to no message at byte {offset}");
    let (opcode, body) = usize::try_from(offset).ok().and_then(|o| record_at(&plain, o)).ok_or_else(not_a_message)?;
    if opcode != op::MESSAGE {
        return Err(not_a_message());
    }
    let mut messages = Vec::new();
    let mut channels = channels.clone();
    add_record(opcode, body, &mut channels, None, &mut messages).map_err(|e| format!("chunk at byte {at}: {e}"))?;
    check_messages_against_index(index, &messages, false)?;
    messages.pop().ok_or_else(not_a_message)
}

/// The message index entries of channel `channel_id` in the chunk that `index` points to
/// (offsets into the decompressed chunk); empty if the chunk holds none of that channel.
pub fn message_index_entries(bytes: &FileBytes, index: &ChunkIndex, channel_id: u16) -> Result<Vec<MessageIndexEntry>, Damage> {
    let Some(&at) = index.message_index_offsets.get(&channel_id) else { return Ok(Vec::new()) };
    // A message index record runs at most to the end of the chunk's message indexes.
    let region_end = index.chunk_start_offset.saturating_add(index.chunk_length).saturating_add(index.message_index_length);
    let prefix = bytes.read(at, RECORD_PREFIX as u64).map_err(|e| format!("message index at byte {at}: {e}"))?;
    let length = u64_at(&prefix, 1).and_then(|l| l.checked_add(RECORD_PREFIX as u64)).filter(|l| at.saturating_add(*l) <= region_end);
    let record = indexed_record(bytes, at, length.unwrap_or(0), op::MESSAGE_INDEX, "message index")?;
    match mcap::parse_record(op::MESSAGE_INDEX, &record[RECORD_PREFIX..]).map_err(|e| format!("message index at byte {at}: {e}"))? {
        Record::MessageIndex(m) if m.channel_id == channel_id => Ok(m.records),
        _ => Err(format!("message index at byte {at}: not the index of channel {channel_id}")),
    }
}

/// The opcode and body of the record starting at `at` in `plain`, if it lies within it.
fn record_at(plain: &[u8], at: usize) -> Option<(u8, &[u8])> {
    let opcode = *plain.get(at)?;
    let len = usize::try_from(u64_at(plain, at + 1)?).ok()?;
    Some((opcode, plain.get(at + RECORD_PREFIX..(at + RECORD_PREFIX).checked_add(len)?)?))
}

/// The CRC of a chunk's decompressed records (what its header's `uncompressed_crc` should
/// hold), or why it cannot be computed.
pub fn uncompressed_crc(header: &ChunkHeader, data: &[u8]) -> Result<u32, Damage> {
    decompress_chunk(&ChunkHeader { uncompressed_crc: 0, ..header.clone() }, data, false).map(|plain| crc32fast::hash(&plain))
}

/// Decompresses a chunk's `data`, its declared size bounded by [`MAX_CHUNK_BYTES`] and its
/// CRC checked (a zero CRC is damage when `crcs_required`).
fn decompress_chunk(header: &ChunkHeader, data: &[u8], crcs_required: bool) -> Result<Vec<u8>, Damage> {
    if crcs_required && header.uncompressed_crc == 0 {
        return Err("a zero CRC in a file plunge wrote (it always computes one): the chunk is damaged".into());
    }
    let size = header.uncompressed_size;
    if size > MAX_CHUNK_BYTES {
        return Err(format!("declares {size} uncompressed bytes (more than the {MAX_CHUNK_BYTES} accepted)"));
    }
    let plain: Vec<u8> = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => decompress_zstd(data, size as usize)?,
        "lz4" => {
            let mut out = Vec::new();
            let mut decoder = lz4::Decoder::new(data).map_err(|e| format!("lz4: {e}"))?;
            std::io::copy(&mut std::io::Read::take(&mut decoder, size + 1), &mut out).map_err(|e| format!("lz4: {e}"))?;
            out
        }
        other => return Err(format!("unsupported compression `{other}`")),
    };
    if plain.len() as u64 != size {
        return Err(format!("decompresses to {} bytes, declares {size}", plain.len()));
    }
    if header.uncompressed_crc != 0 {
        let computed = crc32fast::hash(&plain);
        if computed != header.uncompressed_crc {
            return Err(format!("fails its CRC (stored {:08X}, computed {computed:08X})", header.uncompressed_crc));
        }
    }
    Ok(plain)
}

/// Decompresses a chunk's `data` (its declared sizes bounded, its CRC checked) and returns its
/// messages; schema and channel records inside it are added to `channels` (with `schemas`,
/// when given, for a file read without a summary).
pub fn chunk_messages(
    header: &ChunkHeader,
    data: &[u8],
    channels: &mut HashMap<u16, Arc<Channel<'static>>>,
    schemas: Option<&mut HashMap<u16, Arc<mcap::Schema<'static>>>>,
    crcs_required: bool,
) -> Result<Vec<Message<'static>>, Damage> {
    records_into_messages(&decompress_chunk(header, data, crcs_required)?, channels, schemas)
}

/// The messages of a decompressed chunk, every record parsed within its bytes (see
/// [`add_record`]).
fn records_into_messages(
    plain: &[u8],
    channels: &mut HashMap<u16, Arc<Channel<'static>>>,
    mut schemas: Option<&mut HashMap<u16, Arc<mcap::Schema<'static>>>>,
) -> Result<Vec<Message<'static>>, Damage> {
    let mut messages = Vec::new();
    let mut at = 0usize;
    while at < plain.len() {
        let (opcode, body) = record_at(plain, at).ok_or_else(|| format!("record at byte {at} of the chunk runs past its end"))?;
        add_record(opcode, body, channels, schemas.as_deref_mut(), &mut messages)
            .map_err(|e| format!("record at byte {at} of the chunk: {e}"))?;
        at += RECORD_PREFIX + body.len();
    }
    Ok(messages)
}

/// Decompresses one zstd chunk of at most `capacity` bytes with this thread's decompression
/// context: creating a context per chunk was 17 % of a `plunge-stats` read (a file has one
/// chunk per particle frame).
fn decompress_zstd(data: &[u8], capacity: usize) -> Result<Vec<u8>, Damage> {
    thread_local! {
        static CONTEXT: std::cell::RefCell<Option<zstd::bulk::Decompressor<'static>>> = const { std::cell::RefCell::new(None) };
    }
    CONTEXT.with_borrow_mut(|context| {
        let decompressor = match context {
            Some(d) => d,
            None => context.insert(zstd::bulk::Decompressor::new().map_err(|e| format!("zstd: {e}"))?),
        };
        decompressor.decompress(data, capacity).map_err(|e| format!("zstd: {e}"))
    })
}

/// Takes in one record (opcode and body) of a chunk or of the top level of a file: a message
/// goes to `messages` with its channel from `channels`; schema and channel records are added to
/// `schemas` and `channels` when `schemas` is given (a file read without its summary); other
/// records are skipped unparsed.
pub fn add_record(
    opcode: u8,
    body: &[u8],
    channels: &mut HashMap<u16, Arc<Channel<'static>>>,
    schemas: Option<&mut HashMap<u16, Arc<mcap::Schema<'static>>>>,
    messages: &mut Vec<Message<'static>>,
) -> Result<(), Damage> {
    if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
        return Ok(());
    }
    match (mcap::parse_record(opcode, body).map_err(|e| e.to_string())?, schemas) {
        (Record::Schema { header, data }, Some(schemas)) => {
            let schema = mcap::Schema { id: header.id, name: header.name, encoding: header.encoding, data: data.into_owned().into() };
            schemas.insert(header.id, Arc::new(schema));
        }
        (Record::Channel(c), Some(schemas)) => {
            let schema = schemas.get(&c.schema_id).cloned();
            let channel = Channel { id: c.id, topic: c.topic, schema, message_encoding: c.message_encoding, metadata: c.metadata };
            channels.insert(c.id, Arc::new(channel));
        }
        (Record::Message { header, data }, _) => {
            let channel = channels
                .get(&header.channel_id)
                .cloned()
                .ok_or_else(|| McapError::UnknownChannel(header.sequence, header.channel_id).to_string())?;
            messages.push(Message {
                channel,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: data.into_owned().into(),
            });
        }
        _ => {}
    }
    Ok(())
}

/// The little-endian u64 at `at`, if the bytes are there.
fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    let b = bytes.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(b.try_into().ok()?))
}

/// One record of the top level of a file: its byte offset, opcode and body.
pub struct TopRecord<'a> {
    /// Byte offset of the record in the file.
    pub at: usize,
    /// Its opcode (see [`mcap::records::op`]).
    pub opcode: u8,
    /// Its body (after opcode and length).
    pub body: &'a [u8],
}

/// The records of the top level of `bytes` (after the magic), each within the file; ends at the
/// footer, or with the damage where a record runs past the end of the file. Nothing is parsed,
/// so a damaged record of a kind the caller does not parse cannot hurt it.
pub fn top_level_records(bytes: &[u8]) -> impl Iterator<Item = Result<TopRecord<'_>, Damage>> {
    let mut at = MAGIC.len();
    let mut done = false;
    std::iter::from_fn(move || {
        if done || at >= bytes.len() || bytes[at..].starts_with(MAGIC) {
            return None;
        }
        let opcode = bytes[at];
        let body = u64_at(bytes, at + 1)
            .and_then(|l| usize::try_from(l).ok())
            .and_then(|l| bytes.get(at + RECORD_PREFIX..(at + RECORD_PREFIX).checked_add(l)?));
        let Some(body) = body else {
            done = true;
            return Some(Err(format!("the file ends in the middle of the record at byte {at} (an unfinished recording?)")));
        };
        let record = TopRecord { at, opcode, body };
        at += RECORD_PREFIX + body.len();
        done = opcode == op::FOOTER;
        Some(Ok(record))
    })
}
