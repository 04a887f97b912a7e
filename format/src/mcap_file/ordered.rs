//! Messages of a recording in log-time order, reading only the chunks that can hold them.

use std::collections::{BTreeSet, BinaryHeap};

use std::collections::HashMap;

use mcap::records::{op, ChunkIndex, Record};
use mcap::Message;

use super::error::{ReplayError, Result};
use super::file::McapFile;
use super::consistency;
use super::filter::MessageFilter;
use super::integrity;

/// A message waiting in the merge heap, ordered by (log time, chunk in file order, position
/// in the chunk) so that ties come out in file order.
struct Pending<'a> {
    key: (u64, u64, usize),
    message: Message<'a>,
}

impl PartialEq for Pending<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Pending<'_> {}
impl PartialOrd for Pending<'_> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending<'_> {
    /// Reversed, so that `BinaryHeap` (a max-heap) pops the earliest message first.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.key.cmp(&self.key)
    }
}

enum Source<'a> {
    /// Chunks sorted by first log time; messages merged through a heap.
    Indexed { chunks: Vec<&'a ChunkIndex>, next: usize, heap: BinaryHeap<Pending<'a>>, channels: BTreeSet<u16> },
    /// The whole file, read at the first `next()`, sorted (stably) by log time.
    Linear { loaded: Option<std::vec::IntoIter<Message<'static>>>, error: Option<ReplayError> },
}

/// Iterator over the messages a [`MessageFilter`] selects, in log-time order (ties in
/// file order), from an indexed file chunk by chunk (at most the chunks overlapping the
/// current time are decompressed at once) or from any other file linearly.
///
/// A file that ends mid-record (an unfinished recording read linearly) yields every
/// message before the damage, then the error.
pub struct OrderedMessages<'a> {
    file: &'a McapFile,
    filter: MessageFilter,
    source: Source<'a>,
    chunks_read: usize,
    done: bool,
    /// Each channel's last sequence number, in a file plunge wrote.
    sequences: consistency::SequenceOrder,
}

impl<'a> OrderedMessages<'a> {
    pub(crate) fn new(file: &'a McapFile, filter: MessageFilter) -> Self {
        let source = match file.summary() {
            Some(summary) => {
                let channels: BTreeSet<u16> =
                    summary.channels.values().filter(|c| filter.keeps_topic(&c.topic)).map(|c| c.id).collect();
                // A writer that emits message indexes gives every chunk with messages some
                // (the keys are the channels present): a chunk without any then holds none
                // (schemas and channels only). In a file without message indexes, every chunk
                // may hold anything and is read.
                let indexed = summary.chunk_indexes.iter().any(|c| !c.message_index_offsets.is_empty());
                let mut chunks: Vec<&ChunkIndex> = summary
                    .chunk_indexes
                    .iter()
                    .filter(|c| filter.overlaps(c.message_start_time, c.message_end_time))
                    .filter(|c| {
                        if indexed {
                            c.message_index_offsets.keys().any(|id| channels.contains(id))
                        } else {
                            true
                        }
                    })
                    .collect();
                chunks.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
                Source::Indexed { chunks, next: 0, heap: BinaryHeap::new(), channels }
            }
            None => Source::Linear { loaded: None, error: None },
        };
        Self { file, filter, source, chunks_read: 0, done: false, sequences: consistency::SequenceOrder::default() }
    }

    /// Chunks decompressed so far (indexed files only; 0 for a file read linearly).
    pub fn chunks_read(&self) -> usize {
        self.chunks_read
    }

    fn load_chunk(&mut self, index: &'a ChunkIndex) -> Result<()> {
        let Source::Indexed { heap, channels, .. } = &mut self.source else {
            return Ok(());
        };
        self.chunks_read += 1;
        let messages = self.file.chunk_messages(index)?;
        for (position, message) in messages.into_iter().enumerate() {
            if channels.contains(&message.channel.id) && self.filter.keeps_time(message.log_time) {
                heap.push(Pending { key: (message.log_time, index.chunk_start_offset, position), message });
            }
        }
        Ok(())
    }

    fn next_indexed(&mut self) -> Option<Result<Message<'a>>> {
        loop {
            let Source::Indexed { chunks, next, heap, .. } = &mut self.source else {
                return None;
            };
            let upcoming = chunks.get(*next).copied();
            match (heap.peek(), upcoming) {
                // Nothing still unread can come before the earliest message held.
                (Some(top), Some(chunk)) if top.key.0 < chunk.message_start_time => {
                    return heap.pop().map(|p| Ok(p.message));
                }
                (_, Some(chunk)) => {
                    *next += 1;
                    if let Err(e) = self.load_chunk(chunk) {
                        return Some(Err(e));
                    }
                }
                (_, None) => return heap.pop().map(|p| Ok(p.message)),
            }
        }
    }

    fn next_linear(&mut self) -> Option<Result<Message<'a>>> {
        let file = self.file;
        let Source::Linear { loaded, error } = &mut self.source else {
            return None;
        };
        if loaded.is_none() {
            let bytes = file.linear_bytes().unwrap_or_default();
            let (messages, damage) = linear_messages(bytes, &self.filter, file.crcs_required());
            *error = damage.map(|reason| ReplayError::Unavailable {
                path: file.name().to_string(),
                reason: format!("{reason}; the {} selected messages before it were read", messages.len()),
            });
            *loaded = Some(messages.into_iter());
        }
        match loaded.as_mut().and_then(Iterator::next) {
            Some(m) if file.crcs_required() => Some(
                consistency::check_channel(&m.channel)
                    .map_err(|reason| ReplayError::Unavailable { path: file.name().to_string(), reason })
                    .and_then(|()| file.check_message(&m))
                    .map(|()| m),
            ),
            Some(m) => Some(Ok(m)),
            None => error.take().map(Err),
        }
    }
}

/// The messages `filter` selects from a file read from its start (no usable summary), sorted
/// (stably) by log time, and the damage that ended the read early, if any.
fn linear_messages(bytes: &[u8], filter: &MessageFilter, crcs_required: bool) -> (Vec<Message<'static>>, Option<String>) {
    let mut schemas = HashMap::new();
    let mut channels = HashMap::new();
    let mut messages = Vec::new();
    let mut damage = None;
    let keeps = |m: &Message<'_>| filter.keeps_topic(&m.channel.topic) && filter.keeps_time(m.log_time);
    for record in integrity::top_level_records(bytes) {
        let result = record.and_then(|r| {
            let read = if r.opcode == op::CHUNK {
                match mcap::parse_record(r.opcode, r.body) {
                    Ok(Record::Chunk { header, data }) => integrity::chunk_messages(&header, &data, &mut channels, Some(&mut schemas), crcs_required)
                        .map(|ms| messages.extend(ms.into_iter().filter(|m| keeps(m)))),
                    Ok(_) => Ok(()),
                    Err(e) => Err(e.to_string()),
                }
            } else {
                let before = messages.len();
                let read = integrity::add_record(r.opcode, r.body, &mut channels, Some(&mut schemas), &mut messages);
                if messages.len() > before && !keeps(&messages[before]) {
                    messages.truncate(before);
                }
                read
            };
            read.map_err(|e| format!("record at byte {}: {e}", r.at))
        });
        if let Err(e) = result {
            damage = Some(e);
            break;
        }
    }
    messages.sort_by_key(|m| m.log_time);
    (messages, damage)
}

impl<'a> Iterator for OrderedMessages<'a> {
    type Item = Result<Message<'a>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let mut item = match self.source {
            Source::Indexed { .. } => self.next_indexed(),
            Source::Linear { .. } => self.next_linear(),
        };
        if let (Some(Ok(m)), true) = (&item, self.file.crcs_required()) {
            if let Err(reason) = self.sequences.check(m) {
                item = Some(Err(ReplayError::Unavailable { path: self.file.name().to_string(), reason }));
            }
        }
        if matches!(item, None | Some(Err(_))) {
            self.done = true;
        }
        item
    }
}
