//! `plunge-slice`: filter, decimate and salvage recordings.
//!
//! [`slice`] copies an MCAP recording into a new one and keeps the messages that pass a topic
//! filter ([`TopicFilter`]), a log-time range `[start, end)` ([`TimeRange`]) and, on the bulky
//! particle topics ([`DECIMATED_TOPICS`]), a decimation: every N-th message.
//!
//! It follows `mcap filter` (the Go CLI) where that has the same option:
//!
//! - topic regexes match the whole topic (`mcap filter` anchors them with `^…$`; here the
//!   pattern becomes `^(?:…)$`, so a top-level alternation `a|b` is anchored as a whole too);
//!   several regexes of one kind combine with "any"; include and exclude regexes cannot be
//!   combined;
//! - messages are kept when `start <= log_time < end`; an end before the start is an error;
//! - on kept topics that match [`SliceOptions::last_per_channel`] (`mcap filter -l`), the last
//!   message before the start is kept too, written just before the first message in the range
//!   (the `plunge-slice` command does it for `/tf` and `/checkpoint` unless told otherwise, so a
//!   time slice keeps its frame transform and the state it starts from);
//! - only the channels (and their schemas) that carry at least one kept message are written,
//!   just before their first kept message, with the input's channel and schema IDs;
//! - messages keep the input's file order (`mcap filter` re-sorts by log time when it can seek;
//!   plunge writes in log-time order anyway);
//! - the output Header keeps the input's profile and library.
//!
//! Every slice gets a `plunge_slice` metadata record ([`SLICE`](plunge_schemas::metadata::SLICE): its time range,
//! decimation, topics and whether it was recovered), so that no tool takes it for a whole run.
//! It differs from `mcap filter` here: metadata and attachments are kept unless excluded
//! ([`SliceOptions::metadata`], [`SliceOptions::attachments`]); attachments are kept whatever
//! their log time, because plunge attaches `scene.toml` at log time 0 and a time slice must not
//! lose it.
//!
//! The output has a full summary: chunk and message indexes, statistics, schemas, channels,
//! metadata and attachment indexes, and chunk, data and summary CRCs. Messages keep their
//! sequence, log time, publish time and data bytes exactly.
//!
//! # Damaged input
//!
//! The input is read front to back with the mcap crate's [`LinearReader`]; the summary is not
//! needed, only checked. Every chunk is decoded and its CRC checked before any of its records is
//! used, so a chunk is kept whole or not at all. Without [`SliceOptions::recover`], the first
//! damage is a [`SliceError::Damaged`] naming the record and its byte offset. With it, slicing
//! keeps what precedes the first damage, reads on past it (`past_damage.rs`: at the next record
//! it can trust, every further damaged record skipped), writes a valid output and describes the
//! loss in [`SliceReport::damage`]: a chunk that fails its CRC is dropped whole (the damage could
//! be in any of its messages); a chunk cut short by the end of the input keeps the messages that
//! decode from its readable start; damage after the data end record loses nothing but the old
//! summary, which the output replaces. In a file plunge wrote a zero CRC is damage.

use std::collections::hash_map::Entry;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::io::{Seek, Write};
use std::num::NonZeroU64;

use mcap::records::{self, op, MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{parse_record, McapError, WriteOptions, Writer, MAGIC};
use plunge_schemas::topics;
use plunge_format::topic_filter::{TopicFilter, TopicFilterError};

mod past_damage;
pub use past_damage::{Resumed, Skipped};

/// Default target uncompressed chunk size of the output (bytes), as `mcap filter`'s.
pub const DEFAULT_CHUNK_SIZE: u64 = 4 * 1024 * 1024;

/// The topics that [`SliceOptions::every`] decimates; other topics keep all their messages.
pub const DECIMATED_TOPICS: [&str; 3] = [topics::PARTICLES_STATE, topics::PARTICLES_SCENE, topics::CONTACT_FORCES];

/// Size of the opcode and length fields that start every MCAP record (bytes).
const RECORD_PREFIX: usize = 1 + 8;


/// What to keep and how to write it.
#[derive(Clone, Debug)]
pub struct SliceOptions {
    /// Which topics to keep.
    pub topics: TopicFilter,
    /// Which log times to keep.
    pub time_range: TimeRange,
    /// Kept topics whose last message before the time range's start is kept too (`None`: none).
    pub last_per_channel: Option<TopicFilter>,
    /// Keep every N-th message of each [`DECIMATED_TOPICS`] channel, counted among the messages
    /// that pass the topic and time filters; the first one is kept. 1 keeps them all.
    pub every: NonZeroU64,
    /// Whether to copy Metadata records.
    pub metadata: bool,
    /// Whether to copy attachments.
    pub attachments: bool,
    /// Chunk compression of the output.
    pub compression: OutputCompression,
    /// Target uncompressed chunk size of the output (bytes).
    pub chunk_size: u64,
    /// Salvage a damaged input instead of failing (see the module documentation).
    pub recover: bool,
}

impl Default for SliceOptions {
    /// Everything, zstd, 4 MiB chunks, no recovery.
    fn default() -> Self {
        Self {
            topics: TopicFilter::all(),
            time_range: TimeRange::all(),
            last_per_channel: None,
            every: NonZeroU64::MIN,
            metadata: true,
            attachments: true,
            compression: OutputCompression::Zstd,
            chunk_size: DEFAULT_CHUNK_SIZE,
            recover: false,
        }
    }
}

/// Chunk compression of the output; the mcap crate's default features provide zstd and lz4.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputCompression {
    /// zstd, the default, as plunge writes.
    #[default]
    Zstd,
    /// lz4.
    Lz4,
    /// Uncompressed chunks.
    None,
}

impl OutputCompression {
    /// The mcap crate's setting.
    fn mcap(self) -> Option<mcap::Compression> {
        match self {
            Self::Zstd => Some(mcap::Compression::Zstd),
            Self::Lz4 => Some(mcap::Compression::Lz4),
            Self::None => None,
        }
    }
}

/// A log-time range `[start, end)` (ns); no end means up to the last message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeRange {
    start_ns: u64,
    end_ns: Option<u64>,
}

impl TimeRange {
    /// Every log time.
    pub fn all() -> Self {
        Self { start_ns: 0, end_ns: None }
    }

    /// From `start_ns` (inclusive, default 0) to `end_ns` (exclusive, default none). An end
    /// before the start is an error; an end equal to the start keeps nothing.
    pub fn new(start_ns: Option<u64>, end_ns: Option<u64>) -> Result<Self, SliceError> {
        let start_ns = start_ns.unwrap_or(0);
        match end_ns {
            Some(end_ns) if end_ns < start_ns => Err(SliceError::EndBeforeStart { start_ns, end_ns }),
            _ => Ok(Self { start_ns, end_ns }),
        }
    }

    /// The first log time kept (ns).
    pub fn start_ns(&self) -> u64 {
        self.start_ns
    }

    /// Whether a message logged at `log_time_ns` is kept.
    pub fn contains(&self, log_time_ns: u64) -> bool {
        log_time_ns >= self.start_ns && self.end_ns.is_none_or(|end| log_time_ns < end)
    }
}

/// Converts a time in seconds to the nearest nanosecond; it must be finite, non-negative and
/// below 2^64 ns (about 584 years).
pub fn seconds_to_ns(seconds: f64) -> Result<u64, SliceError> {
    let ns = (seconds * 1e9).round();
    // 2^64 is exactly representable; `as` would saturate silently above it.
    if ns.is_finite() && ns >= 0.0 && ns < 18_446_744_073_709_551_616.0 {
        // In range, so the cast is exact.
        Ok(ns as u64)
    } else {
        Err(SliceError::BadSeconds { seconds })
    }
}

/// Where in the input something is: a record, or one of the magics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordAt {
    /// Byte offset in the input of its first byte (a record's opcode).
    pub offset: u64,
    /// What starts there.
    pub kind: RecordKind,
}

/// What a [`RecordAt`] points at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordKind {
    /// The magic bytes that open the file.
    StartMagic,
    /// A record with this opcode (see [`mcap::records::op`]).
    Record(u8),
    /// The magic bytes after the footer.
    EndMagic,
    /// The end of the input, where another record (or the end magic) should start.
    EndOfInput,
}

impl RecordAt {
    /// The offset just after it according to its own length field, if the input holds that.
    fn claimed_end(&self, input: &[u8]) -> Option<u64> {
        match self.kind {
            RecordKind::StartMagic | RecordKind::EndMagic => Some(self.offset + MAGIC.len() as u64),
            RecordKind::EndOfInput => None,
            RecordKind::Record(_) => {
                let start = usize::try_from(self.offset).ok()?;
                let length = input.get(start + 1..start + RECORD_PREFIX)?;
                let length = u64::from_le_bytes(length.try_into().ok()?);
                Some(self.offset.saturating_add(RECORD_PREFIX as u64).saturating_add(length))
            }
        }
    }

    /// Whether the input ends before it does.
    fn is_truncated(&self, input: &[u8]) -> bool {
        self.claimed_end(input).is_none_or(|end| end > input.len() as u64)
    }
}

impl fmt::Display for RecordAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} at byte {}", self.kind, self.offset)
    }
}

impl fmt::Display for RecordKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match *self {
            Self::StartMagic => "start magic",
            Self::EndMagic => "end magic",
            Self::EndOfInput => "end of input",
            Self::Record(op::HEADER) => "header record",
            Self::Record(op::FOOTER) => "footer record",
            Self::Record(op::SCHEMA) => "schema record",
            Self::Record(op::CHANNEL) => "channel record",
            Self::Record(op::MESSAGE) => "message record",
            Self::Record(op::CHUNK) => "chunk record",
            Self::Record(op::MESSAGE_INDEX) => "message index record",
            Self::Record(op::CHUNK_INDEX) => "chunk index record",
            Self::Record(op::ATTACHMENT) => "attachment record",
            Self::Record(op::ATTACHMENT_INDEX) => "attachment index record",
            Self::Record(op::STATISTICS) => "statistics record",
            Self::Record(op::METADATA) => "metadata record",
            Self::Record(op::METADATA_INDEX) => "metadata index record",
            Self::Record(op::SUMMARY_OFFSET) => "summary offset record",
            Self::Record(op::DATA_END) => "data end record",
            Self::Record(opcode) => return write!(f, "record with opcode {opcode:#04x}"),
        };
        f.write_str(name)
    }
}

/// What a recovering slice found wrong with the input, and what it lost.
#[derive(Debug)]
pub struct Damage {
    /// The first damaged record (or magic).
    pub at: RecordAt,
    /// What the reader reported there.
    pub error: McapError,
    /// Input length (bytes).
    pub input_len: u64,
    /// Where the damaged record claims to end, if the input holds its length field.
    pub claimed_end: Option<u64>,
    /// Whether the input simply ends before the record does (a cut file) rather than holding a
    /// malformed record.
    pub truncated: bool,
    /// Whether the whole data section had been read, so only the summary is lost.
    pub after_data: bool,
    /// Where reading went on after the damage and what it skipped after that (damage before
    /// the data end).
    pub resumed: Option<Resumed>,
    /// What became of the damaged chunk's messages, if the damage is in a chunk.
    pub chunk: ChunkLoss,
    /// Messages decoded from the input before the damage (including those salvaged from a cut
    /// chunk), whether or not the filters kept them.
    pub messages_recovered: u64,
    /// The latest log time among them (ns).
    pub last_log_time_ns: Option<u64>,
}

/// What became of the messages of a damaged chunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkLoss {
    /// The damage is not in a chunk.
    NotInChunk,
    /// The input ends inside the chunk: this many messages decoded from its readable start and
    /// were recovered.
    Salvaged(u64),
    /// The chunk is malformed or fails its CRC: this many messages decoded from it but were
    /// dropped, as the damage could be in any of them.
    Dropped(u64),
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Self { at, error, input_len, .. } = self;
        if !self.truncated {
            write!(f, "{at} is damaged ({})", crate::replay::mcap_error_text(error))?;
        } else if at.kind == RecordKind::EndOfInput {
            write!(f, "input ends at byte {input_len}, between records")?;
        } else {
            write!(f, "input ends at byte {input_len}, inside the {at}")?;
            if let (RecordKind::Record(_), Some(end)) = (at.kind, self.claimed_end) {
                write!(f, " (which claims to end at byte {end})")?;
            }
        }
        match self.last_log_time_ns {
            None => write!(f, ": recovered no messages")?,
            Some(t) => {
                write!(f, ": recovered {} up to log time {t} ns", plural(self.messages_recovered, "message", "messages"))?
            }
        }
        match self.chunk {
            ChunkLoss::NotInChunk => {}
            ChunkLoss::Salvaged(0) => write!(f, ", none from that chunk")?,
            ChunkLoss::Salvaged(n) => write!(f, ", {n} of them from the readable start of that chunk")?,
            ChunkLoss::Dropped(n) => write!(
                f,
                "; the chunk's {} dropped (the damage could be in any of them)",
                plural(n, "decoded message is", "decoded messages are")
            )?,
        }
        if matches!(error, McapError::BadDataCrc { .. }) {
            write!(
                f,
                "; nothing was dropped, but every chunk passed its own CRC, so the damage is in a \
                 record without one (chunk header, schema, channel, metadata or index)"
            )
        } else if self.after_data {
            write!(f, "; only the summary section is lost, and the output has a new one")
        } else {
            match &self.resumed {
                Some(r) if r.at < *input_len && r.at >= self.at.offset => {
                    write!(f, "; bytes {}–{} skipped, reading went on at byte {}", at.offset, r.at, r.at)?;
                    for s in &r.skipped {
                        write!(f, "; bytes {}–{} skipped ({}", s.from, s.to, s.reason)?;
                        if s.messages_dropped > 0 {
                            write!(f, ", {} dropped", plural(s.messages_dropped, "message", "messages"))?;
                        }
                        write!(f, ")")?;
                    }
                    Ok(())
                }
                _ if self.truncated => write!(f, "; the rest of the file is lost"),
                _ => write!(f, "; nothing after byte {} could be read, so everything from it on is lost", at.offset),
            }
        }
    }
}

/// What a slice kept.
#[derive(Debug)]
pub struct SliceReport {
    /// Messages decoded from the input.
    pub messages_read: u64,
    /// Messages written to the output.
    pub messages_kept: u64,
    /// Of those, the last messages before the start ([`SliceOptions::last_per_channel`]).
    pub kept_before_start: u64,
    /// Channels written (those with kept messages).
    pub channels_kept: u64,
    /// Metadata records written.
    pub metadata_kept: u64,
    /// Attachments written.
    pub attachments_kept: u64,
    /// Chunks in the output.
    pub chunks_written: usize,
    /// With [`SliceOptions::recover`]: what was wrong with the input and what was lost.
    pub damage: Option<Damage>,
}

impl fmt::Display for SliceReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "kept {} of {} on {}, {}, {}, in {}",
            self.messages_kept,
            plural(self.messages_read, "message", "messages"),
            plural(self.channels_kept, "channel", "channels"),
            plural(self.metadata_kept, "metadata record", "metadata records"),
            plural(self.attachments_kept, "attachment", "attachments"),
            plural(self.chunks_written as u64, "chunk", "chunks"),
        )?;
        if self.kept_before_start > 0 {
            write!(f, " ({} from before the start)", self.kept_before_start)?;
        }
        match &self.damage {
            Some(damage) => write!(f, "; recovered a damaged input: {damage}"),
            None => Ok(()),
        }
    }
}

/// `n` and the noun, singular for 1.
fn plural(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Why a slice failed.
#[derive(Debug, thiserror::Error)]
pub enum SliceError {
    /// The topic regexes are invalid or both kinds were given.
    #[error(transparent)]
    Topics(#[from] TopicFilterError),
    /// The time range ends before it starts.
    #[error("invalid time range: end {end_ns} ns is before start {start_ns} ns")]
    EndBeforeStart {
        /// Start (ns).
        start_ns: u64,
        /// End (ns).
        end_ns: u64,
    },
    /// A time in seconds is negative, not finite or too large.
    #[error("invalid time {seconds} s: must be finite, non-negative and below 2^64 ns")]
    BadSeconds {
        /// The time as given (s).
        seconds: f64,
    },
    /// The input is damaged (and recovery was not asked for).
    #[error("damaged input: {at}: {}", crate::replay::mcap_error_text(.error))]
    Damaged {
        /// The first damaged record.
        at: RecordAt,
        /// What the reader reported there.
        error: McapError,
    },
    /// Writing the output failed.
    #[error("writing the output")]
    Write(#[source] McapError),
}

/// Copies the messages, metadata and attachments of the MCAP `input` that `options` keep into a
/// new MCAP written to `out`, and says what it kept.
///
/// On a damaged input this fails with [`SliceError::Damaged`], unless [`SliceOptions::recover`]
/// is set: then it keeps what precedes the damage and describes it in [`SliceReport::damage`].
/// `out` always holds a complete, valid MCAP when this returns `Ok`.
pub fn slice<W: Write + Seek>(input: &[u8], options: &SliceOptions, out: W) -> Result<SliceReport, SliceError> {
    let mut write_options = WriteOptions::new()
        .compression(options.compression.mcap())
        .chunk_size(Some(options.chunk_size))
        .compression_threads(0);
    if let Some(header) = input_header(input) {
        write_options = write_options.profile(header.profile).library(header.library);
    }
    // plunge computes every CRC: in its files a zero CRC hides damage instead of meaning
    // "not computed".
    let crcs_required = input_header(input).is_some_and(|h| h.library.starts_with(crate::replay::integrity::PLUNGE_LIBRARY_PREFIX));
    let writer = write_options.create(out).map_err(SliceError::Write)?;
    let mut slicer = Slicer::new(options, writer, crcs_required);
    let damage = match slicer.read(input) {
        Ok(()) => None,
        Err(Stop::Output(error)) => return Err(SliceError::Write(error)),
        Err(Stop::Input { at, error, .. }) if !options.recover => return Err(SliceError::Damaged { at, error }),
        Err(Stop::Input { at, error, chunk }) => {
            let after_data = slicer.data_end_seen || at.kind == RecordKind::Record(op::DATA_END);
            // Damage before the data end: read on past it (past_damage.rs).
            let resumed = if after_data { None } else { Some(slicer.read_past(input, at).map_err(SliceError::Write)?) };
            Some(Damage {
            after_data,
            resumed,
            claimed_end: at.claimed_end(input),
            truncated: at.is_truncated(input),
            input_len: input.len() as u64,
            chunk,
            messages_recovered: slicer.messages_read,
            last_log_time_ns: slicer.last_log_time_ns,
            at,
            error,
        })
        }
    };
    // Say what the file is, so that plunge-stats never takes a part for a whole run.
    let provenance = mcap::records::Metadata {
        name: plunge_schemas::metadata::SLICE.to_string(),
        metadata: [
            (plunge_schemas::metadata::SLICE_RECOVERED.to_string(), damage.is_some().to_string()),
            ("start_log_time_ns".to_string(), options.time_range.start_ns.to_string()),
            ("end_log_time_ns".to_string(), options.time_range.end_ns.map_or("none".to_string(), |t| t.to_string())),
            ("every".to_string(), options.every.to_string()),
            ("kept_before_start".to_string(), slicer.kept_before_start.to_string()),
            ("all_topics".to_string(), options.topics.keeps_all().to_string()),
        ]
        .into(),
    };
    slicer.writer.write_metadata(&provenance).map_err(SliceError::Write)?;
    let summary = slicer.writer.finish().map_err(SliceError::Write)?;
    Ok(SliceReport {
        messages_read: slicer.messages_read,
        messages_kept: slicer.messages_kept,
        kept_before_start: slicer.kept_before_start,
        channels_kept: slicer.channels_kept,
        metadata_kept: slicer.metadata_kept,
        attachments_kept: slicer.attachments_kept,
        chunks_written: summary.chunk_indexes.len(),
        damage,
    })
}

/// The input's Header record, if the file starts with one.
fn input_header(input: &[u8]) -> Option<records::Header> {
    let rest = input.strip_prefix(MAGIC)?;
    match mcap::read::LinearReader::sans_magic(rest).next()? {
        Ok(Record::Header(header)) => Some(header),
        _ => None,
    }
}

/// Why reading stopped early.
enum Stop {
    /// The input is damaged here.
    Input {
        /// The damaged record.
        at: RecordAt,
        /// What is wrong with it.
        error: McapError,
        /// What became of the messages of the chunk, if the damage is in one.
        chunk: ChunkLoss,
    },
    /// The output could not be written.
    Output(McapError),
}

impl Stop {
    /// Damage outside any chunk.
    fn input(at: RecordAt, error: McapError) -> Self {
        Self::Input { at, error, chunk: ChunkLoss::NotInChunk }
    }
}

/// A schema as the input defines it.
#[derive(PartialEq, Eq)]
struct InputSchema {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// A channel as the input defines it, with what the slice does with it.
struct InputChannel {
    record: records::Channel,
    /// Whether its topic passes the topic filter.
    selected: bool,
    /// Whether `every` applies to it.
    decimated: bool,
    /// How many of its messages passed the topic and time filters so far.
    passed: u64,
    /// Whether it has been written to the output.
    written: bool,
    /// Whether its last message before the start is kept ([`SliceOptions::last_per_channel`]).
    keeps_last: bool,
    /// That message, until the first message in the time range is written.
    last_before_start: Option<(MessageHeader, Vec<u8>)>,
}

/// The state of one slice: what the input defined, what was written.
struct Slicer<'o, W: Write + Seek> {
    options: &'o SliceOptions,
    /// Whether a zero CRC is damage (the input is a file plunge wrote).
    crcs_required: bool,
    writer: Writer<W>,
    schemas: HashMap<u16, InputSchema>,
    channels: HashMap<u16, InputChannel>,
    written_schemas: HashSet<u16>,
    data_end_seen: bool,
    messages_read: u64,
    last_log_time_ns: Option<u64>,
    messages_kept: u64,
    channels_kept: u64,
    metadata_kept: u64,
    attachments_kept: u64,
    /// Whether a message in the time range has been written (the last ones before its start
    /// go first).
    range_started: bool,
    /// Messages kept from before the start ([`SliceOptions::last_per_channel`]).
    kept_before_start: u64,
}

impl<'o, W: Write + Seek> Slicer<'o, W> {
    fn new(options: &'o SliceOptions, writer: Writer<W>, crcs_required: bool) -> Self {
        Self {
            options,
            crcs_required,
            writer,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            written_schemas: HashSet::new(),
            data_end_seen: false,
            messages_read: 0,
            last_log_time_ns: None,
            messages_kept: 0,
            channels_kept: 0,
            metadata_kept: 0,
            attachments_kept: 0,
            range_started: false,
            kept_before_start: 0,
        }
    }

    /// Reads `input` front to back, file-level records one at a time (chunks whole), up to the
    /// end magic or the first damage.
    fn read(&mut self, input: &[u8]) -> Result<(), Stop> {
        let mut reader = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_emit_chunks(true)
                .with_validate_data_section_crc(true)
                .with_validate_summary_section_crc(true)
                // No record is longer than the input; this also keeps lengths from overflowing.
                .with_record_length_limit(input.len()),
        );
        let mut fed = 0;
        // Offset of the next file-level record: each Record event is one, and consumes its
        // opcode, length and body.
        let mut next = MAGIC.len() as u64;
        let mut footer_seen = false;
        while let Some(event) = reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => feed(&mut reader, input, &mut fed, need),
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    let at = RecordAt { offset: next, kind: RecordKind::Record(opcode) };
                    // The reader has consumed the record from `input`, so both ends are in it.
                    let (start, end) = (next as usize, next as usize + RECORD_PREFIX + data.len());
                    next = end as u64;
                    footer_seen |= opcode == op::FOOTER;
                    if self.data_end_seen {
                        // The summary: only checked, the output gets its own.
                        let record = parse_record(opcode, data).map_err(|error| Stop::input(at, error))?;
                        if let Record::Footer(footer) = record {
                            self.check_summary_crc(input, &footer, start, at)?;
                        }
                    } else if opcode == op::CHUNK {
                        self.chunk(&input[start..end], at)?;
                    } else {
                        let record = parse_record(opcode, data).map_err(|error| Stop::input(at, error))?;
                        if let Record::DataEnd(data_end) = &record {
                            if self.crcs_required && data_end.data_section_crc == 0 {
                                let calculated = crc32fast::hash(&input[..start]);
                                return Err(Stop::input(at, McapError::BadDataCrc { saved: 0, calculated }));
                            }
                        }
                        self.record(record, at)?;
                    }
                }
                Err(error) => {
                    let at = locate(input, next, footer_seen, &error);
                    let cut_chunk = at.kind == RecordKind::Record(op::CHUNK) && at.is_truncated(input);
                    return Err(if self.options.recover && cut_chunk {
                        // `at` is a file-level record, so its offset is within the input.
                        self.salvage(&input[at.offset as usize..], at, error)
                    } else {
                        Stop::input(at, error)
                    });
                }
            }
        }
        Ok(())
    }

    /// A zero summary CRC in a file plunge wrote is damage (`footer` starts at `footer_at`).
    fn check_summary_crc(&self, input: &[u8], footer: &records::Footer, footer_at: usize, at: RecordAt) -> Result<(), Stop> {
        if !self.crcs_required || footer.summary_start == 0 || footer.summary_crc != 0 {
            return Ok(());
        }
        // The summary CRC covers the summary section and the footer up to its CRC field.
        let covered = usize::try_from(footer.summary_start).ok().and_then(|s| input.get(s..footer_at + RECORD_PREFIX + 16)).unwrap_or_default();
        Err(Stop::input(at, McapError::BadSummaryCrc { saved: 0, calculated: crc32fast::hash(covered) }))
    }

    /// Uses the records of the complete chunk record `bytes`, all or (if it is damaged) none.
    fn chunk(&mut self, bytes: &[u8], at: RecordAt) -> Result<(), Stop> {
        let decoded = decode_chunk(bytes);
        let messages = || decoded.records.iter().filter(|r| matches!(r, Record::Message { .. })).count() as u64;
        if let Some(error) = decoded.error {
            return Err(Stop::Input { at, chunk: ChunkLoss::Dropped(messages()), error });
        }
        // The chunk decoded, so its record parses; its header is checked twice more.
        if let Ok(Record::Chunk { header, data }) = parse_record(op::CHUNK, &bytes[RECORD_PREFIX..]) {
            // A chunk's body is its header and its records, nothing more: a length field that
            // claims more bytes (damaged) would make the next record be looked for in the wrong place.
            let holds = (8 + 8 + 8 + 4 + 4 + 8) as u64 + header.compression.len() as u64 + header.compressed_size;
            let claims = (bytes.len() - RECORD_PREFIX) as u64;
            if claims != holds {
                return Err(Stop::Input { at, chunk: ChunkLoss::Dropped(messages()), error: McapError::BadChunkLength { header: holds, available: claims } });
            }
            if self.crcs_required && header.uncompressed_crc == 0 {
                let calculated = crate::replay::integrity::uncompressed_crc(&header, &data).unwrap_or(0);
                return Err(Stop::Input { at, chunk: ChunkLoss::Dropped(messages()), error: McapError::BadChunkCrc { saved: 0, calculated } });
            }
        }
        decoded.records.into_iter().try_for_each(|record| self.record(record, at))
    }

    /// Uses what decodes from the start of a chunk that the input cuts short, then reports the
    /// cut (`error`, at `at`).
    fn salvage(&mut self, bytes: &[u8], at: RecordAt, error: McapError) -> Stop {
        let decoded = decode_chunk(bytes);
        let before = self.messages_read;
        // A CRC failure means the chunk did end inside the input after all, damaged.
        if !matches!(decoded.error, Some(McapError::BadChunkCrc { .. })) {
            for record in decoded.records {
                match self.record(record, at) {
                    Ok(()) => {}
                    Err(Stop::Output(error)) => return Stop::Output(error),
                    // Inconsistent records this early in a cut chunk: stop at the cut anyway.
                    Err(Stop::Input { .. }) => break,
                }
            }
        }
        Stop::Input { at, error, chunk: ChunkLoss::Salvaged(self.messages_read - before) }
    }

    /// Uses one data-section record.
    fn record(&mut self, record: Record<'_>, at: RecordAt) -> Result<(), Stop> {
        match record {
            Record::Schema { header, data } => {
                if header.id == 0 {
                    return Err(Stop::input(at, McapError::InvalidSchemaId));
                }
                let schema = InputSchema { name: header.name, encoding: header.encoding, data: data.into_owned() };
                match self.schemas.entry(header.id) {
                    Entry::Occupied(known) if *known.get() != schema => {
                        return Err(Stop::input(at, McapError::ConflictingSchemas(schema.name)))
                    }
                    Entry::Occupied(_) => {}
                    Entry::Vacant(entry) => {
                        entry.insert(schema);
                    }
                }
            }
            Record::Channel(channel) => match self.channels.entry(channel.id) {
                Entry::Occupied(known) if known.get().record != channel => {
                    return Err(Stop::input(at, McapError::ConflictingChannels(channel.topic)))
                }
                Entry::Occupied(_) => {}
                Entry::Vacant(entry) => {
                    entry.insert(InputChannel {
                        selected: self.options.topics.matches(&channel.topic),
                        decimated: DECIMATED_TOPICS.contains(&channel.topic.as_str()),
                        passed: 0,
                        written: false,
                        keeps_last: self.options.last_per_channel.as_ref().is_some_and(|f| f.matches(&channel.topic)),
                        last_before_start: None,
                        record: channel,
                    });
                }
            },
            Record::Message { header, data } => self.message(&header, &data, at)?,
            Record::Metadata(metadata) if self.options.metadata => {
                self.writer.write_metadata(&metadata).map_err(Stop::Output)?;
                self.metadata_kept += 1;
            }
            Record::Attachment { header, data, .. } if self.options.attachments => {
                let attachment = mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                };
                self.writer.attach(&attachment).map_err(Stop::Output)?;
                self.attachments_kept += 1;
            }
            Record::DataEnd(_) => self.data_end_seen = true,
            // The header went to the output's; indexes are rebuilt; private records are dropped.
            _ => {}
        }
        Ok(())
    }

    /// Filters one message and writes it if kept, after its schema and channel if they are not
    /// written yet (and, before the first message in the time range, the last messages before
    /// the start that are kept).
    fn message(&mut self, header: &MessageHeader, data: &[u8], at: RecordAt) -> Result<(), Stop> {
        let Some(channel) = self.channels.get_mut(&header.channel_id) else {
            return Err(Stop::input(at, McapError::UnknownChannel(header.sequence, header.channel_id)));
        };
        self.messages_read += 1;
        self.last_log_time_ns = Some(self.last_log_time_ns.map_or(header.log_time, |t| t.max(header.log_time)));
        if !channel.selected {
            return Ok(());
        }
        if header.log_time < self.options.time_range.start_ns() {
            if channel.keeps_last {
                channel.last_before_start = Some((*header, data.to_vec()));
            }
            return Ok(());
        }
        if !self.options.time_range.contains(header.log_time) {
            return Ok(());
        }
        if channel.decimated {
            let position = channel.passed;
            channel.passed += 1;
            if position % self.options.every.get() != 0 {
                return Ok(());
            }
        }
        if !self.range_started {
            self.range_started = true;
            let mut last: Vec<(MessageHeader, Vec<u8>)> = self.channels.values_mut().filter_map(|c| c.last_before_start.take()).collect();
            last.sort_by_key(|(h, _)| (h.log_time, h.channel_id));
            for (h, d) in &last {
                self.write(h, d, at)?;
                self.kept_before_start += 1;
            }
        }
        self.write(header, data, at)
    }

    /// Writes a kept message, after its schema and channel if they are not written yet.
    fn write(&mut self, header: &MessageHeader, data: &[u8], at: RecordAt) -> Result<(), Stop> {
        let Some(channel) = self.channels.get_mut(&header.channel_id) else {
            return Err(Stop::input(at, McapError::UnknownChannel(header.sequence, header.channel_id)));
        };
        if !channel.written {
            let c = &channel.record;
            if c.schema_id != 0 && !self.written_schemas.contains(&c.schema_id) {
                let Some(schema) = self.schemas.get(&c.schema_id) else {
                    return Err(Stop::input(at, McapError::UnknownSchema(c.topic.clone(), c.schema_id)));
                };
                self.writer
                    .add_schema_with_id(c.schema_id, &schema.name, &schema.encoding, &schema.data)
                    .map_err(Stop::Output)?;
                self.written_schemas.insert(c.schema_id);
            }
            self.writer
                .add_channel_with_id(c.id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata)
                .map_err(Stop::Output)?;
            channel.written = true;
            self.channels_kept += 1;
        }
        self.writer.write_to_known_channel(header, data).map_err(Stop::Output)?;
        self.messages_kept += 1;
        Ok(())
    }
}

/// Answers a reader's request for `need` more bytes with the next bytes of `input` (after the
/// `fed` already given); an empty answer tells it the input has ended.
fn feed(reader: &mut LinearReader, input: &[u8], fed: &mut usize, need: usize) {
    let n = need.min(input.len() - *fed);
    reader.insert(n)[..n].copy_from_slice(&input[*fed..*fed + n]);
    reader.notify_read(n);
    *fed += n;
}

/// Where the reader stopped with `error`, `next` being the offset of the record it was reading.
fn locate(input: &[u8], next: u64, footer_seen: bool, error: &McapError) -> RecordAt {
    let kind = if footer_seen {
        RecordKind::EndMagic
    } else if next == MAGIC.len() as u64 && (input.len() < MAGIC.len() || matches!(error, McapError::BadMagic)) {
        return RecordAt { offset: 0, kind: RecordKind::StartMagic };
    } else {
        usize::try_from(next)
            .ok()
            .and_then(|i| input.get(i))
            .map_or(RecordKind::EndOfInput, |&opcode| RecordKind::Record(opcode))
    };
    RecordAt { offset: next, kind }
}

/// The records of one chunk, in order, and the error that ended decoding, if any.
struct DecodedChunk {
    records: Vec<Record<'static>>,
    error: Option<McapError>,
}

/// Decodes the chunk record `bytes` (opcode first; possibly cut short) with the mcap crate's
/// linear reader, checking its CRC at its end.
fn decode_chunk(bytes: &[u8]) -> DecodedChunk {
    // Records inside the chunk are at most its uncompressed size (bytes 16..24 of its body).
    let uncompressed =
        bytes.get(RECORD_PREFIX + 16..RECORD_PREFIX + 24).and_then(|b| b.try_into().ok()).map_or(0, u64::from_le_bytes);
    let limit = usize::try_from(uncompressed).unwrap_or(usize::MAX).max(bytes.len());
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut fed = 0;
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => feed(&mut reader, bytes, &mut fed, need),
            Ok(LinearReadEvent::Record { opcode, data }) => match parse_record(opcode, data) {
                Ok(record) => records.push(record.into_owned()),
                Err(error) => return DecodedChunk { records, error: Some(error) },
            },
            Err(error) => return DecodedChunk { records, error: Some(error) },
        }
    }
    DecodedChunk { records, error: None }
}
