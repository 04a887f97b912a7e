//! The writer thread: encodes packets and writes them to an MCAP file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use flatbuffers::FlatBufferBuilder;
use mcap::records::MessageHeader;
use plunge_schemas::{topics, MESSAGE_ENCODING, SCHEMA_ENCODING};

use super::capture::{own_chunk, Packet};
use plunge_format::output::PartialFile;
use super::encode::{self, ViewerGeometry};
use super::error::RecordError;
use super::options::RecorderOptions;

/// Batches that may wait for the writer before the stepper blocks.
const QUEUE_DEPTH: usize = 64;

/// Small packets (samples, logs, metadata) held on the stepper's side and sent together:
/// each send may wake the writer thread, and sent one by one (a projectile and an energy
/// sample every second step at N = 200) the wake-ups and context switches took about an
/// eighth of a sweep's CPU time (BENCHMARKS.md, Recording cost). A bulk packet (a frame,
/// contact events or forces, a checkpoint) goes at once, with the small ones before it.
const SMALL_PACKETS_PER_BATCH: usize = 64;

/// What a recording starts with.
#[derive(Clone, Debug)]
pub struct RecordingStart {
    /// Output file.
    pub path: PathBuf,
    /// Writer settings.
    pub options: RecorderOptions,
    /// What the viewer draws.
    pub geometry: ViewerGeometry,
    /// Metadata records (name → key/values).
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachments (name, media type, bytes).
    pub attachments: Vec<(String, String, Vec<u8>)>,
}

/// Counts of a finished recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteStats {
    /// Messages written.
    pub messages: u64,
    /// Bytes of encoded messages before compression.
    pub message_bytes: u64,
}

/// The channels, in the order of `topics::ALL` (then the optional ones written), with their
/// next sequence numbers.
struct Channels {
    ids: Vec<(&'static str, u16)>,
    sequences: Vec<u32>,
}

impl Channels {
    /// The header of the next message on `topic`'s channel.
    fn header(&mut self, topic: &str, log_time: u64) -> Result<MessageHeader, RecordError> {
        let k = self.ids.iter().position(|(t, _)| *t == topic).ok_or_else(|| RecordError::UnknownTopic(topic.to_string()))?;
        let sequence = self.sequences[k];
        self.sequences[k] += 1;
        Ok(MessageHeader { channel_id: self.ids[k].1, sequence, log_time, publish_time: log_time })
    }
}

/// Handle of a running writer thread.
pub(crate) struct WriterThread {
    sender: Option<SyncSender<Vec<Packet>>>,
    /// Packets not yet sent, in order (see [`SMALL_PACKETS_PER_BATCH`]).
    pending: Vec<Packet>,
    handle: Option<JoinHandle<Result<WriteStats, RecordError>>>,
    /// The file being written, renamed onto its destination once finished.
    file: Option<PartialFile>,
}

impl WriterThread {
    /// Opens the file (under a temporary name beside `start.path`), writes schemas, channels,
    /// metadata, attachments and the static `/tf`, then hands the file to a new thread.
    pub fn spawn(start: RecordingStart) -> Result<Self, RecordError> {
        let partial = PartialFile::new(&start.path);
        // Checked first on its own: a missing folder is named as given, not by the temporary name.
        PartialFile::check_destination(&start.path).map_err(RecordError::Destination)?;
        let io = |source| RecordError::Io { path: partial.partial().display().to_string(), source };
        let file = partial.create().map_err(io)?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(start.options.zstd_level)
            .compression_threads(0)
            .chunk_size(Some(start.options.chunk_size_bytes))
            .library(format!("plunge {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        let mut ids = Vec::new();
        for (topic, info) in topics::ALL {
            let schema_id = writer.add_schema(info.name, SCHEMA_ENCODING, info.bfbs)?;
            ids.push((topic, writer.add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())?));
        }
        if start.options.contact_forces {
            let (topic, info) = (topics::CONTACT_FORCES, &plunge_schemas::schema::CONTACT_FORCES);
            let schema_id = writer.add_schema(info.name, SCHEMA_ENCODING, info.bfbs)?;
            ids.push((topic, writer.add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())?));
        }
        let mut channels = Channels { sequences: vec![0; ids.len()], ids };
        for (name, metadata) in &start.metadata {
            writer.write_metadata(&mcap::records::Metadata { name: name.clone(), metadata: metadata.clone() })?;
        }
        for (name, media_type, data) in &start.attachments {
            writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.clone(),
                media_type: media_type.clone(),
                data: std::borrow::Cow::Borrowed(data),
            })?;
        }
        let mut fbb = FlatBufferBuilder::new();
        let tf = encode::static_transform(&mut fbb);
        writer.write_to_known_channel(&channels.header(topics::TF, 0)?, &tf)?;
        let (sender, receiver) = sync_channel(QUEUE_DEPTH);
        let handle = std::thread::Builder::new()
            .name("plunge-recorder".into())
            .spawn(move || write_loop(writer, channels, receiver, start.options, start.geometry, fbb))
            .map_err(io)?;
        Ok(Self { sender: Some(sender), pending: Vec::with_capacity(SMALL_PACKETS_PER_BATCH), handle: Some(handle), file: Some(partial) })
    }

    /// Queues a packet (a small one waits for its batch); blocks only when the queue is full.
    pub fn send(&mut self, packet: Packet) -> Result<(), RecordError> {
        let bulk = packet.is_bulk();
        self.pending.push(packet);
        if bulk || self.pending.len() >= SMALL_PACKETS_PER_BATCH {
            self.send_pending()
        } else {
            Ok(())
        }
    }

    fn send_pending(&mut self) -> Result<(), RecordError> {
        // The next batch gets a buffer of its full size at once, not one regrown from empty.
        let batch = std::mem::replace(&mut self.pending, Vec::with_capacity(SMALL_PACKETS_PER_BATCH));
        match self.sender.as_ref().map(|s| s.send(batch)) {
            Some(Ok(())) => Ok(()),
            // The writer stopped on an error of its own: that error is the answer.
            _ => Err(self.join_stopped_writer()),
        }
    }

    /// The error of a writer thread that stopped early (its channel is closed): its own
    /// error, naming the temporary file, which keeps its name.
    fn join_stopped_writer(&mut self) -> RecordError {
        self.sender = None;
        let error = match self.handle.take().map(JoinHandle::join) {
            Some(Err(_)) => RecordError::WriterPanicked,
            Some(Ok(Err(e))) => e,
            Some(Ok(Ok(_))) | None => RecordError::WriterGone,
        };
        match self.file.take() {
            Some(file) => Self::failed_file(file, error),
            None => error,
        }
    }

    /// `error` of the writer of `file`: the file keeps its temporary name; one that holds
    /// nothing (the disk was full from the start) is removed.
    fn failed_file(file: PartialFile, error: RecordError) -> RecordError {
        if std::fs::metadata(file.partial()).is_ok_and(|m| m.len() == 0) {
            let _ = std::fs::remove_file(file.partial());
        }
        RecordError::Writing { partial: file.partial().display().to_string(), source: Box::new(error) }
    }

    /// Leaves the file under its temporary name when finished (for a file that must not
    /// replace its destination, such as a preparation that did not settle); returns that name.
    pub fn unpublish(&mut self) -> Option<PathBuf> {
        self.file.as_mut().map(|f| {
            f.unpublish();
            f.partial().to_path_buf()
        })
    }

    /// Finishes the file (summary, indexes), renames it onto its destination (unless
    /// [`unpublish`](Self::unpublish)ed) and reports what was written. A file whose writing
    /// failed keeps its temporary name (the error names it).
    pub fn finish(&mut self) -> Result<WriteStats, RecordError> {
        if self.sender.is_some() {
            // A writer that already stopped has its error waiting in the join below.
            self.pending.push(Packet::Finish);
            let _ = self.send_pending();
            self.sender = None;
        }
        // Taken first: whatever happens below, the file is renamed at most once, and only
        // after a writer that finished it without error.
        let file = self.file.take();
        let stats = match self.handle.take().map(JoinHandle::join) {
            Some(Ok(Ok(stats))) => stats,
            Some(joined) => {
                let error = match joined {
                    Ok(Err(error)) => error,
                    _ => RecordError::WriterPanicked,
                };
                return Err(match file {
                    Some(file) => Self::failed_file(file, error),
                    None => error,
                });
            }
            None => WriteStats::default(),
        };
        if let Some(file) = file {
            let destination = file.destination().display().to_string();
            file.commit().map_err(|source| RecordError::Io { path: destination, source })?;
        }
        Ok(stats)
    }
}

impl Drop for WriterThread {
    fn drop(&mut self) {
        // A recording dropped while a panic unwinds is cut where the panic struck: it is
        // finished (summary, indexes) for `plunge-slice --recover` but keeps its temporary
        // name, so that it never replaces a whole file under the destination's name.
        if std::thread::panicking() {
            self.unpublish();
        }
        let _ = self.finish();
    }
}

fn write_loop(
    mut writer: mcap::Writer<BufWriter<File>>,
    mut channels: Channels,
    receiver: Receiver<Vec<Packet>>,
    options: RecorderOptions,
    geometry: ViewerGeometry,
    mut fbb: FlatBufferBuilder<'static>,
) -> Result<WriteStats, RecordError> {
    let mut stats = WriteStats::default();
    let scale = options.viewer_time_scale;
    let log_time = |time_s: f64| (time_s * 1e9 * scale).round() as u64;
    let mut put = |writer: &mut mcap::Writer<BufWriter<File>>, topic: &str, t: u64, bytes: &[u8]| {
        stats.messages += 1;
        stats.message_bytes += bytes.len() as u64;
        let own = own_chunk(topic);
        if own {
            writer.flush()?;
        }
        writer.write_to_known_channel(&channels.header(topic, t)?, bytes)?;
        if own {
            writer.flush()?;
        }
        Ok::<(), RecordError>(())
    };
    // A disconnected sender (the stepper thread died) finishes the file like `Finish`.
    for packet in receiver.iter().flatten() {
        match packet {
            Packet::Frame { frame, particles, scene } => {
                let t = log_time(frame.header.time_s);
                if particles {
                    put(&mut writer, topics::PARTICLES_STATE, t, &encode::particle_frame(&mut fbb, &frame))?;
                }
                if scene {
                    put(&mut writer, topics::PARTICLES_SCENE, t, &encode::scene_update(&mut fbb, &frame, t, &geometry))?;
                }
            }
            Packet::Projectile(s) => {
                put(&mut writer, topics::PROJECTILE_STATE, log_time(s.header.time_s), &encode::projectile(&mut fbb, &s))?
            }
            Packet::Energy(e) => put(&mut writer, topics::ENERGY, log_time(e.header.time_s), &encode::energy(&mut fbb, &e))?,
            Packet::Contacts(c) => put(&mut writer, topics::CONTACTS, log_time(c.header.time_s), &encode::contacts(&mut fbb, &c))?,
            Packet::ContactForces(c) => {
                put(&mut writer, topics::CONTACT_FORCES, log_time(c.header.time_s), &encode::contact_forces(&mut fbb, &c))?
            }
            Packet::Checkpoint(c) => put(&mut writer, topics::CHECKPOINT, log_time(c.header.time_s), &encode::checkpoint(&mut fbb, &c))?,
            Packet::Log { header, level, message } => {
                let t = log_time(header.time_s);
                put(&mut writer, topics::LOG, t, &encode::log(&mut fbb, t, level, &message))?
            }
            Packet::Copied { topic, log_time_ns, data } => put(&mut writer, &topic, log_time_ns, &data)?,
            Packet::Metadata { name, metadata } => writer.write_metadata(&mcap::records::Metadata { name, metadata })?,
            Packet::Finish => break,
        }
    }
    writer.finish()?;
    Ok(stats)
}
