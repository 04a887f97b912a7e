//! `plunge-slice`: filters, decimation, metadata and attachments, the output's summary, and
//! salvaging truncated or damaged inputs, on small recordings built in memory.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Cursor, Read};
use std::num::NonZeroU64;

use mcap::records::{op, MessageHeader, Metadata};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{Compression, Summary, WriteOptions};
use plunge_format::topic_filter::{TopicFilter, TopicFilterError};
use plunge_tools::slice::{
    seconds_to_ns, slice, ChunkLoss, RecordKind, SliceError, SliceOptions, SliceReport, TimeRange,
};

const STEPS: u64 = 40;
/// Log time between steps (ns): 1 ms.
const STEP_NS: u64 = 1_000_000;

/// A message as a test compares it: everything an MCAP message record holds but the channel ID.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Msg {
    topic: String,
    sequence: u32,
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
}

/// A small plunge-like recording: metadata `scene` and `run`, attachment `scene.toml`, and per
/// 1 ms step a `/projectile/state` and `/energy` message, a `/particles/state` every step, a
/// `/particles/scene` every 2 steps, a `/checkpoint` at the first and last step.
fn recording(compression: Option<Compression>) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    let mut w = WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(2048))
        .compression_threads(0)
        .profile("plunge")
        .create(&mut out)
        .expect("writer");
    let topics = ["/particles/state", "/particles/scene", "/projectile/state", "/energy", "/checkpoint"];
    let mut channels = Vec::new();
    for topic in topics {
        let schema = w.add_schema(&format!("plunge.{}", &topic[1..]), "flatbuffer", topic.as_bytes()).expect("schema");
        channels.push(w.add_channel(schema, topic, "flatbuffer", &BTreeMap::new()).expect("channel"));
    }
    for name in ["scene", "run"] {
        let metadata = BTreeMap::from([("name".to_owned(), name.to_owned()), ("seed".to_owned(), "7".to_owned())]);
        w.write_metadata(&Metadata { name: name.to_owned(), metadata }).expect("metadata");
    }
    w.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: "scene.toml".into(),
        media_type: "application/toml".into(),
        data: Cow::Borrowed(b"[bed]\nseed = 7\n"),
    })
    .expect("attachment");
    let mut sequences = [0u32; 5];
    for step in 0..STEPS {
        let t = step * STEP_NS;
        let mut write = |i: usize| {
            let data: Vec<u8> = format!("{} step {step} ", topics[i]).bytes().cycle().take(60 + 3 * i).collect();
            let header = MessageHeader { channel_id: channels[i], sequence: sequences[i], log_time: t, publish_time: t + 7 };
            w.write_to_known_channel(&header, &data).expect("message");
            sequences[i] += 1;
        };
        write(0);
        if step % 2 == 0 {
            write(1);
        }
        write(2);
        write(3);
        if step == 0 || step == STEPS - 1 {
            write(4);
        }
    }
    w.finish().expect("finish");
    drop(w);
    out.into_inner()
}

/// Slices `input` into memory.
fn run(input: &[u8], options: &SliceOptions) -> Result<(Vec<u8>, SliceReport), SliceError> {
    let mut out = Cursor::new(Vec::new());
    let report = slice(input, options, &mut out)?;
    Ok((out.into_inner(), report))
}

/// Slices `input`, which must succeed.
fn sliced(input: &[u8], options: &SliceOptions) -> (Vec<u8>, SliceReport) {
    run(input, options).expect("slice")
}

/// The messages of a complete MCAP, in file order.
fn messages(mcap: &[u8]) -> Vec<Msg> {
    mcap::MessageStream::new(mcap)
        .expect("stream")
        .map(|m| {
            let m = m.expect("message");
            Msg {
                topic: m.channel.topic.clone(),
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

/// Checks that `mcap` is a complete, valid MCAP (magics, every CRC, every record parses, nothing
/// after the end magic) with a summary whose indexes find every message, and returns the summary.
fn assert_valid(mcap: &[u8]) -> Summary {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true),
    );
    let mut cursor = Cursor::new(mcap);
    let mut opcodes = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.expect("valid MCAP") {
            LinearReadEvent::ReadRequest(n) => {
                let read = cursor.read(reader.insert(n)).expect("read");
                reader.notify_read(read);
            }
            LinearReadEvent::Record { opcode, data } => {
                mcap::parse_record(opcode, data).expect("record parses");
                opcodes.push(opcode);
            }
        }
    }
    assert!(opcodes.contains(&op::DATA_END) && opcodes.contains(&op::FOOTER));
    let summary = Summary::read(mcap).expect("summary reads").expect("has a summary");
    let stats = summary.stats.as_ref().expect("statistics");
    let all = messages(mcap);
    assert_eq!(stats.message_count, all.len() as u64);
    assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
    assert_eq!(stats.channel_count as usize, summary.channels.len());
    if !all.is_empty() {
        assert!(!summary.chunk_indexes.is_empty());
    }
    // The chunk and message indexes reach every message.
    let mut indexed = 0;
    for index in &summary.chunk_indexes {
        assert!(!index.message_index_offsets.is_empty() || index.message_start_time == 0);
        indexed += summary.stream_chunk(mcap, index).expect("chunk").map(|m| m.expect("message")).count();
        let by_channel = summary.read_message_indexes(mcap, index).expect("message indexes");
        assert_eq!(by_channel.values().map(Vec::len).sum::<usize>() as u64, {
            summary.stream_chunk(mcap, index).expect("chunk").count() as u64
        });
    }
    assert_eq!(indexed, all.len());
    summary
}

fn topics_of(msgs: &[Msg]) -> Vec<&str> {
    let mut topics: Vec<&str> = msgs.iter().map(|m| m.topic.as_str()).collect();
    topics.sort_unstable();
    topics.dedup();
    topics
}

fn only(include: &[&str], exclude: &[&str]) -> SliceOptions {
    let strings = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    SliceOptions {
        topics: TopicFilter::new(&strings(include), &strings(exclude)).expect("filter"),
        ..SliceOptions::default()
    }
}

#[test]
fn by_default_everything_is_copied_byte_for_byte_with_a_full_summary() {
    let input = recording(Some(Compression::Zstd));
    let (out, report) = sliced(&input, &SliceOptions::default());
    let summary = assert_valid(&out);
    assert_eq!(messages(&out), messages(&input));
    assert_eq!(report.messages_kept, messages(&input).len() as u64);
    assert_eq!(report.messages_read, report.messages_kept);
    assert_eq!((report.metadata_kept, report.attachments_kept, report.channels_kept), (2, 1, 5));
    assert!(report.damage.is_none());
    assert_eq!(summary.stats.as_ref().map(|s| s.message_count), Some(report.messages_kept));
    assert_eq!(report.chunks_written, summary.chunk_indexes.len());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    // Channel and schema IDs are the input's.
    let input_summary = Summary::read(&input).expect("summary").expect("summary");
    for (id, channel) in &input_summary.channels {
        let kept = &summary.channels[id];
        assert_eq!(
            (&kept.topic, kept.schema.as_ref().map(|s| s.id)),
            (&channel.topic, channel.schema.as_ref().map(|s| s.id))
        );
        assert_eq!(kept.schema.as_ref().map(|s| s.data.clone()), channel.schema.as_ref().map(|s| s.data.clone()));
    }
    // The header's profile is kept.
    let header = mcap::read::LinearReader::new(&out).expect("reader").next().expect("record").expect("header");
    assert!(matches!(header, mcap::records::Record::Header(h) if h.profile == "plunge"));
}

#[test]
fn include_regexes_match_whole_topics_and_combine_with_any() {
    let input = recording(Some(Compression::Zstd));
    let all = messages(&input);

    let (out, report) = sliced(&input, &only(&["/particles/.*"], &[]));
    let kept = messages(&out);
    assert_eq!(topics_of(&kept), ["/particles/scene", "/particles/state"]);
    assert_eq!(kept, all.iter().filter(|m| m.topic.starts_with("/particles/")).cloned().collect::<Vec<_>>());
    // Only the channels with kept messages are written.
    let summary = assert_valid(&out);
    assert_eq!(summary.channels.len(), 2);
    assert_eq!(summary.schemas.len(), 2);
    assert_eq!(report.channels_kept, 2);

    // Anchored: a prefix does not match, and neither does a substring.
    assert!(messages(&sliced(&input, &only(&["/particles"], &[])).0).is_empty());
    assert!(messages(&sliced(&input, &only(&["state"], &[])).0).is_empty());
    // A top-level alternation is anchored as a whole.
    let (out, _) = sliced(&input, &only(&["/energy|/checkpoint"], &[]));
    assert_eq!(topics_of(&messages(&out)), ["/checkpoint", "/energy"]);

    let (out, _) = sliced(&input, &only(&["/energy", "/checkpoint"], &[]));
    assert_eq!(topics_of(&messages(&out)), ["/checkpoint", "/energy"]);
    assert_valid(&out);
}

#[test]
fn exclude_regexes_match_whole_topics() {
    let input = recording(Some(Compression::Zstd));
    let (out, _) = sliced(&input, &only(&[], &["/particles/.*"]));
    assert_eq!(topics_of(&messages(&out)), ["/checkpoint", "/energy", "/projectile/state"]);
    assert_valid(&out);
    let (out, _) = sliced(&input, &only(&[], &["/energ", "/particles/stat"]));
    assert_eq!(messages(&out), messages(&input));
    let (out, _) = sliced(&input, &only(&[], &["/energy", "/projectile/state"]));
    assert_eq!(topics_of(&messages(&out)), ["/checkpoint", "/particles/scene", "/particles/state"]);
}

#[test]
fn include_and_exclude_together_and_bad_regexes_are_errors() {
    let one = vec!["/energy".to_owned()];
    assert!(matches!(TopicFilter::new(&one, &one), Err(TopicFilterError::Both)));
    assert!(matches!(TopicFilter::new(&["(".to_owned()], &[]), Err(TopicFilterError::Regex { .. })));
}

#[test]
fn time_range_keeps_start_inclusive_end_exclusive_in_ns_and_seconds() {
    let input = recording(Some(Compression::Zstd));
    let all = messages(&input);
    let (start, end) = (5 * STEP_NS, 10 * STEP_NS);
    let in_range: Vec<Msg> = all.iter().filter(|m| (start..end).contains(&m.log_time)).cloned().collect();
    assert!(in_range.iter().any(|m| m.log_time == start));
    assert!(all.iter().any(|m| m.log_time == end));

    let ns = SliceOptions { time_range: TimeRange::new(Some(start), Some(end)).expect("range"), ..SliceOptions::default() };
    let (out, report) = sliced(&input, &ns);
    assert_eq!(messages(&out), in_range);
    assert_eq!(report.messages_kept, in_range.len() as u64);
    assert_valid(&out);

    // 0.005 s and 0.010 s are not exact in binary; they still mean 5 ms and 10 ms.
    let range = TimeRange::new(Some(seconds_to_ns(0.005).expect("s")), Some(seconds_to_ns(0.010).expect("s")));
    assert_eq!(range.expect("range"), ns.time_range);

    // Only a start, only an end.
    let from = SliceOptions { time_range: TimeRange::new(Some(start), None).expect("range"), ..SliceOptions::default() };
    assert!(messages(&sliced(&input, &from).0).iter().all(|m| m.log_time >= start));
    let to = SliceOptions { time_range: TimeRange::new(None, Some(end)).expect("range"), ..SliceOptions::default() };
    assert!(messages(&sliced(&input, &to).0).iter().all(|m| m.log_time < end));
    // An empty range keeps nothing but is valid; an end before the start is an error.
    let empty =
        SliceOptions { time_range: TimeRange::new(Some(start), Some(start)).expect("range"), ..SliceOptions::default() };
    assert!(messages(&assert_valid_and_return(&sliced(&input, &empty).0)).is_empty());
    assert!(matches!(TimeRange::new(Some(end), Some(start)), Err(SliceError::EndBeforeStart { .. })));
    for bad in [-1.0, f64::NAN, f64::INFINITY, 1e12] {
        assert!(matches!(seconds_to_ns(bad), Err(SliceError::BadSeconds { .. })), "{bad}");
    }
}

fn assert_valid_and_return(mcap: &[u8]) -> Vec<u8> {
    assert_valid(mcap);
    mcap.to_vec()
}

#[test]
fn the_last_message_before_the_start_is_kept_on_the_chosen_topics() {
    let input = recording(Some(Compression::Zstd));
    let start = 5 * STEP_NS + 1;
    let range = TimeRange::new(Some(start), None).expect("range");
    let chosen = TopicFilter::new(&["/checkpoint".to_string(), "/energy".to_string()], &[]).expect("regexes");
    let (out, report) = sliced(&input, &SliceOptions { time_range: range, last_per_channel: Some(chosen), ..SliceOptions::default() });
    assert_valid(&out);
    let kept = messages(&out);
    // First the last /checkpoint (step 0) and /energy (step 5) before the start, in log-time
    // order, exactly as in the input; then what the time range alone keeps.
    let before: Vec<(&str, u64)> = kept.iter().take_while(|m| m.log_time < start).map(|m| (m.topic.as_str(), m.log_time)).collect();
    assert_eq!(before, [("/checkpoint", 0), ("/energy", 5 * STEP_NS)]);
    assert_eq!(report.kept_before_start, 2);
    let all = messages(&input);
    assert!(kept[..2].iter().all(|m| all.contains(m)));
    let (plain, _) = sliced(&input, &SliceOptions { time_range: range, ..SliceOptions::default() });
    assert_eq!(kept[2..], messages(&plain)[..]);
    // Only on kept topics: excluded ones stay out.
    let only_state = TopicFilter::new(&["/particles/state".to_string()], &[]).expect("regexes");
    let chosen = TopicFilter::new(&["/checkpoint".to_string()], &[]).expect("regexes");
    let (out, report) = sliced(&input, &SliceOptions { topics: only_state, time_range: range, last_per_channel: Some(chosen), ..SliceOptions::default() });
    assert_eq!(report.kept_before_start, 0);
    assert!(messages(&out).iter().all(|m| m.topic == "/particles/state" && m.log_time >= start));
}

#[test]
fn every_n_decimates_particle_topics_within_the_selection_only() {
    let input = recording(Some(Compression::Zstd));
    let all = messages(&input);
    let every3 = SliceOptions { every: NonZeroU64::new(3).expect("3"), ..SliceOptions::default() };
    let (out, _) = sliced(&input, &every3);
    let kept = messages(&out);
    assert_valid(&out);
    for topic in ["/particles/state", "/particles/scene"] {
        let original: Vec<&Msg> = all.iter().filter(|m| m.topic == topic).collect();
        let expected: Vec<Msg> = original.iter().step_by(3).map(|m| (*m).clone()).collect();
        assert_eq!(kept.iter().filter(|m| m.topic == topic).cloned().collect::<Vec<_>>(), expected);
        assert_eq!(expected[0].sequence, 0);
    }
    for topic in ["/projectile/state", "/energy", "/checkpoint"] {
        assert_eq!(kept.iter().filter(|m| m.topic == topic).count(), all.iter().filter(|m| m.topic == topic).count());
    }

    // Counted within the selection: the first state message at or after the start is kept.
    let start = 7 * STEP_NS;
    let options = SliceOptions {
        topics: TopicFilter::new(&["/particles/state".to_owned()], &[]).expect("filter"),
        time_range: TimeRange::new(Some(start), None).expect("range"),
        ..every3
    };
    let kept = messages(&sliced(&input, &options).0);
    let times: Vec<u64> = kept.iter().map(|m| m.log_time / STEP_NS).collect();
    assert_eq!(times, (7..STEPS).step_by(3).collect::<Vec<_>>());
    // Sequence numbers stay the input's, gaps and all.
    assert_eq!(kept.iter().map(|m| u64::from(m.sequence)).collect::<Vec<_>>(), times);
}

#[test]
fn metadata_and_attachments_are_kept_by_default_and_dropped_on_request() {
    let input = recording(Some(Compression::Zstd));
    let (out, _) = sliced(&input, &SliceOptions::default());
    let summary = assert_valid(&out);
    let names: Vec<&str> = summary.metadata_indexes.iter().map(|m| m.name.as_str()).collect();
    // The input's records, then the slice's own (it always says what it is).
    assert_eq!(names, ["scene", "run", "plunge_slice"]);
    let provenance = mcap::read::metadata(&out, &summary.metadata_indexes[2]).expect("metadata");
    assert_eq!(provenance.metadata["recovered_from_damage"], "false");
    let scene = mcap::read::metadata(&out, &summary.metadata_indexes[0]).expect("metadata");
    assert_eq!(scene.metadata["seed"], "7");
    assert_eq!(summary.attachment_indexes.len(), 1);
    let attachment = mcap::read::attachment(&out, &summary.attachment_indexes[0]).expect("attachment");
    assert_eq!((attachment.name.as_str(), attachment.media_type.as_str()), ("scene.toml", "application/toml"));
    assert_eq!(&attachment.data[..], b"[bed]\nseed = 7\n");

    // Attachments are kept whatever their log time (scene.toml is at 0).
    let late = SliceOptions { time_range: TimeRange::new(Some(STEP_NS), None).expect("range"), ..SliceOptions::default() };
    assert_eq!(assert_valid(&sliced(&input, &late).0).attachment_indexes.len(), 1);

    let none = SliceOptions { metadata: false, attachments: false, ..SliceOptions::default() };
    let (out, report) = sliced(&input, &none);
    let summary = assert_valid(&out);
    // Only the slice's own record is left of the metadata.
    let names: Vec<&str> = summary.metadata_indexes.iter().map(|m| m.name.as_str()).collect();
    assert!(names == ["plunge_slice"] && summary.attachment_indexes.is_empty(), "{names:?}");
    assert_eq!((report.metadata_kept, report.attachments_kept), (0, 0));
    assert_eq!(messages(&out), messages(&input));
    let only_attachments = SliceOptions { metadata: false, ..SliceOptions::default() };
    let summary = assert_valid(&sliced(&input, &only_attachments).0);
    assert_eq!((summary.metadata_indexes.len(), summary.attachment_indexes.len()), (1, 1));
}

#[test]
fn output_compression_and_chunk_size_are_applied() {
    let input = recording(Some(Compression::Zstd));
    for (compression, name) in
        [(plunge_tools::slice::OutputCompression::Lz4, "lz4"), (plunge_tools::slice::OutputCompression::None, "")]
    {
        let options = SliceOptions { compression, chunk_size: 512, ..SliceOptions::default() };
        let (out, report) = sliced(&input, &options);
        let summary = assert_valid(&out);
        assert!(summary.chunk_indexes.iter().all(|c| c.compression == name));
        assert!(report.chunks_written > 10, "{}", report.chunks_written);
        assert_eq!(messages(&out), messages(&input));
    }
    let big = SliceOptions { chunk_size: 1 << 30, ..SliceOptions::default() };
    // One chunk before the attachment (metadata and attachments close a chunk) and one after.
    assert!(sliced(&input, &big).1.chunks_written <= 2);
}

/// Where a cut is, relative to the data.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Cut {
    /// Before the last message: some are lost.
    InData,
    /// After the last message but before the data end record.
    AfterMessages,
    /// In or after the data end record: only the summary is lost.
    AfterData,
}

/// Offsets in `input` worth cutting at: inside chunks (their record header, middle, last
/// byte), inside the attachment, before and after the data end record, inside the summary,
/// footer and end magic.
fn cut_points(input: &[u8]) -> Vec<(String, usize, Cut)> {
    let summary = Summary::read(input).expect("summary").expect("summary");
    let footer = mcap::read::footer(input).expect("footer");
    let summary_start = footer.summary_start as usize;
    let mut cuts = Vec::new();
    for chunk in [&summary.chunk_indexes[1], &summary.chunk_indexes[summary.chunk_indexes.len() / 2]] {
        let start = chunk.chunk_start_offset as usize;
        let len = chunk.chunk_length as usize;
        cuts.push((format!("chunk at {start}, in its record header"), start + 4, Cut::InData));
        cuts.push((format!("chunk at {start}, in the middle"), start + len / 2, Cut::InData));
        cuts.push((format!("chunk at {start}, at its last byte"), start + len - 1, Cut::InData));
    }
    let attachment = &summary.attachment_indexes[0];
    cuts.push(("inside the attachment".into(), (attachment.offset + attachment.length / 2) as usize, Cut::InData));
    // The data end record is 13 bytes: opcode, length, CRC.
    cuts.push(("just before the data end record".into(), summary_start - 13, Cut::AfterMessages));
    // Every data record was read: the reader was at the data end record.
    cuts.push(("inside the data end record".into(), summary_start - 2, Cut::AfterData));
    cuts.push(("at the summary start, after the data end record".into(), summary_start, Cut::AfterData));
    cuts.push(("inside the summary".into(), summary_start + 40, Cut::AfterData));
    cuts.push(("inside the footer".into(), input.len() - 12, Cut::AfterData));
    cuts.push(("inside the end magic".into(), input.len() - 3, Cut::AfterData));
    cuts
}

/// Checks a recovered slice of `input` cut at `cut`: valid output, a prefix of the input's
/// messages, the loss reported; and the same cut input without recovery is an error.
fn check_recovered(input: &[u8], cut: usize, what: &str, kind: Cut) -> SliceReport {
    let damaged = &input[..cut];
    let recover = SliceOptions { recover: true, ..SliceOptions::default() };
    let (out, report) = sliced(damaged, &recover);
    assert_valid(&out);
    let all = messages(input);
    let kept = messages(&out);
    assert_eq!(kept[..], all[..kept.len()], "{what}: a prefix, byte for byte");
    let damage = report.damage.as_ref().unwrap_or_else(|| panic!("{what}: damage reported"));
    assert!(damage.truncated, "{what}: {damage}");
    assert_eq!(damage.input_len, cut as u64);
    assert_eq!(damage.after_data, kind == Cut::AfterData, "{what}: {damage}");
    assert_eq!(damage.messages_recovered, kept.len() as u64, "{what}");
    let text = report.to_string();
    assert!(text.contains(&format!("input ends at byte {cut}")), "{what}: {text}");
    assert!(!text.contains('\n'));
    if kind == Cut::AfterData {
        assert_eq!(kept.len(), all.len(), "{what}: nothing lost");
        assert!(text.contains("only the summary section is lost"), "{text}");
    } else {
        assert_eq!(kept.len() == all.len(), kind == Cut::AfterMessages, "{what}");
        assert!(text.contains("the rest of the file is lost"), "{text}");
        match kept.iter().map(|m| m.log_time).max() {
            Some(last) => assert!(text.contains(&format!("up to log time {last} ns")), "{text}"),
            None => assert!(text.contains("recovered no messages"), "{text}"),
        }
    }
    match run(damaged, &SliceOptions::default()) {
        Err(SliceError::Damaged { at, .. }) => assert_eq!(at, damage.at, "{what}"),
        other => panic!("{what}: without --recover: {other:?}"),
    }
    report
}

#[test]
fn recover_keeps_the_messages_before_a_cut_and_says_what_was_lost() {
    let input = recording(Some(Compression::Zstd));
    for (what, cut, kind) in cut_points(&input) {
        let report = check_recovered(&input, cut, &what, kind);
        let damage = report.damage.as_ref().expect("damage");
        if what.starts_with("chunk") {
            assert_eq!(damage.at.kind, RecordKind::Record(op::CHUNK), "{what}");
            assert!(matches!(damage.chunk, ChunkLoss::Salvaged(_)), "{what}");
            assert!(report.to_string().contains("inside the chunk record at byte"), "{what}");
        }
    }
}

#[test]
fn recover_salvages_the_readable_start_of_a_cut_uncompressed_chunk() {
    let input = recording(None);
    let summary = Summary::read(&input).expect("summary").expect("summary");
    let chunk = &summary.chunk_indexes[2];
    let cut = (chunk.chunk_start_offset + chunk.chunk_length * 3 / 4) as usize;
    let report = check_recovered(&input, cut, "uncompressed chunk", Cut::InData);
    let Some(damage) = report.damage else { panic!("damage") };
    let ChunkLoss::Salvaged(n) = damage.chunk else { panic!("{:?}", damage.chunk) };
    assert!(n > 0, "some messages come from the cut chunk");
    let before: usize =
        summary.chunk_indexes[..2].iter().map(|c| summary.stream_chunk(&input, c).expect("chunk").count()).sum();
    assert_eq!(damage.messages_recovered, before as u64 + n);
}

#[test]
fn recover_gives_a_valid_prefix_at_every_cut() {
    for compression in [Some(Compression::Zstd), Some(Compression::Lz4), None] {
        let input = recording(compression);
        let all = messages(&input);
        let recover = SliceOptions { recover: true, ..SliceOptions::default() };
        let mut previous = 0;
        for cut in (0..input.len()).step_by(7) {
            let (out, report) = sliced(&input[..cut], &recover);
            assert_valid(&out);
            let kept = messages(&out);
            assert_eq!(kept[..], all[..kept.len()], "cut at {cut}");
            assert!(kept.len() >= previous, "cut at {cut}: more input never recovers less");
            previous = kept.len();
            assert!(report.damage.is_some(), "cut at {cut}");
            assert!(run(&input[..cut], &SliceOptions::default()).is_err(), "cut at {cut}");
        }
        assert_eq!(previous, all.len());
    }
}

#[test]
fn a_damaged_chunk_is_an_error_naming_it_and_recover_drops_it_whole() {
    let input = recording(Some(Compression::Zstd));
    let summary = Summary::read(&input).expect("summary").expect("summary");
    let chunk = &summary.chunk_indexes[2];
    let mut damaged = input.clone();
    let middle = (chunk.compressed_data_offset().expect("offset") + chunk.compressed_size / 2) as usize;
    damaged[middle] ^= 0x20;

    let err = run(&damaged, &SliceOptions::default()).expect_err("damaged input");
    let SliceError::Damaged { at, .. } = &err else { panic!("{err:?}") };
    assert_eq!((at.offset, at.kind), (chunk.chunk_start_offset, RecordKind::Record(op::CHUNK)));
    assert!(err.to_string().contains(&format!("chunk record at byte {}", chunk.chunk_start_offset)), "{err}");

    // Recovery drops that chunk whole and reads on: every other chunk's messages are kept.
    let recover = SliceOptions { recover: true, ..SliceOptions::default() };
    let (out, report) = sliced(&damaged, &recover);
    assert_valid(&out);
    let count = |c: &mcap::records::ChunkIndex| summary.stream_chunk(&input, c).expect("chunk").count();
    let (before, lost) = (summary.chunk_indexes[..2].iter().map(count).sum::<usize>(), count(chunk));
    let all = messages(&input);
    let kept = messages(&out);
    assert_eq!(kept.len(), all.len() - lost, "all but the damaged chunk's {lost} messages");
    assert!(kept[..before] == all[..before] && kept[before..] == all[before + lost..], "the others, unchanged and in order");
    let damage = report.damage.as_ref().expect("damage");
    assert!(!damage.truncated);
    let resumed = damage.resumed.as_ref().expect("read on past the damage");
    assert_eq!(resumed.at, chunk.chunk_start_offset + chunk.chunk_length, "at the next record");
    assert!(resumed.skipped.is_empty(), "{resumed:?}");
    let text = report.to_string();
    assert!(text.contains(&format!("chunk record at byte {} is damaged", chunk.chunk_start_offset)), "{text}");
    assert!(text.contains(&format!("reading went on at byte {}", resumed.at)), "{text}");
}

/// Damage past the first: a flipped byte in the attachment (before every chunk, as plunge
/// writes its `scene.toml`), a damaged chunk and a chunk whose length field is damaged (so no
/// record starts where it claims to end, and reading resyncs at the next intact chunk). Every
/// message of every intact chunk is recovered, and each skipped stretch is reported.
#[test]
fn recover_reads_on_past_every_damage_and_reports_each_stretch_skipped() {
    let input = recording(Some(Compression::Zstd));
    let summary = Summary::read(&input).expect("summary").expect("summary");
    let attachment = &summary.attachment_indexes[0];
    let chunks = &summary.chunk_indexes;
    let mut damaged = input.clone();
    damaged[(attachment.offset + attachment.length - 8) as usize] ^= 1;
    let (a, b) = (&chunks[1], &chunks[3]);
    damaged[(a.compressed_data_offset().expect("offset") + a.compressed_size / 2) as usize] ^= 0x20;
    // The length field of chunk b: its record claims to end 5 bytes early.
    let length_at = b.chunk_start_offset as usize + 1;
    let length = u64::from_le_bytes(damaged[length_at..length_at + 8].try_into().expect("8 bytes"));
    damaged[length_at..length_at + 8].copy_from_slice(&(length - 5).to_le_bytes());
    // The length field of chunk c claims it runs on over the whole next chunk: that next chunk
    // is still read (reading goes on at the next intact chunk, not at the claimed end).
    let c = &chunks[5];
    let length_at = c.chunk_start_offset as usize + 1;
    let length = u64::from_le_bytes(damaged[length_at..length_at + 8].try_into().expect("8 bytes"));
    damaged[length_at..length_at + 8].copy_from_slice(&(length + chunks[6].chunk_length + 100).to_le_bytes());

    let (out, report) = sliced(&damaged, &SliceOptions { recover: true, ..SliceOptions::default() });
    assert_valid(&out);
    let count = |c: &mcap::records::ChunkIndex| summary.stream_chunk(&input, c).expect("chunk").count();
    let all = messages(&input);
    let kept = messages(&out);
    assert_eq!(kept.len(), all.len() - count(a) - count(b) - count(c), "every message but those of the three damaged chunks");
    assert!(kept.iter().all(|m| all.contains(m)), "nothing changed");
    let damage = report.damage.as_ref().expect("damage");
    assert_eq!(damage.at.offset, attachment.offset, "the first damage is the attachment's");
    let resumed = damage.resumed.as_ref().expect("read on");
    assert_eq!(resumed.at, attachment.offset + attachment.length, "right after the attachment");
    let skipped: Vec<(u64, u64)> = resumed.skipped.iter().map(|s| (s.from, s.to)).collect();
    assert_eq!(skipped[0], (a.chunk_start_offset, a.chunk_start_offset + a.chunk_length), "{resumed:?}");
    assert!(skipped.iter().any(|(from, _)| *from == b.chunk_start_offset), "{resumed:?}");
    assert!(skipped.iter().any(|s| s.1 == chunks[4].chunk_start_offset), "resynced at the chunk after b: {resumed:?}");
    assert!(skipped.iter().any(|s| (s.0, s.1) == (c.chunk_start_offset, chunks[6].chunk_start_offset)), "c skipped up to the next chunk: {resumed:?}");
    let text = report.to_string();
    assert!(text.contains(&format!("bytes {}–{} skipped", a.chunk_start_offset, a.chunk_start_offset + a.chunk_length)), "{text}");
}

#[test]
fn damage_outside_chunks_is_reported_too() {
    let input = recording(Some(Compression::Zstd));
    // A bad start magic.
    let mut bad_magic = input.clone();
    bad_magic[1] = b'X';
    let err = run(&bad_magic, &SliceOptions::default()).expect_err("bad magic");
    assert!(matches!(err, SliceError::Damaged { at, .. } if at.kind == RecordKind::StartMagic && at.offset == 0));
    let (out, report) = sliced(&bad_magic, &SliceOptions { recover: true, ..SliceOptions::default() });
    assert_eq!(messages(&assert_valid_and_return(&out)), messages(&input), "the records after the magic are intact");
    assert!(report.to_string().contains("start magic at byte 0 is damaged"), "{report}");

    // An attachment whose CRC fails.
    let summary = Summary::read(&input).expect("summary").expect("summary");
    let attachment = &summary.attachment_indexes[0];
    let mut bad_attachment = input.clone();
    bad_attachment[(attachment.offset + attachment.length - 8) as usize] ^= 1;
    let err = run(&bad_attachment, &SliceOptions::default()).expect_err("bad attachment");
    let SliceError::Damaged { at, .. } = err else { panic!("{err:?}") };
    assert_eq!((at.offset, at.kind), (attachment.offset, RecordKind::Record(op::ATTACHMENT)));

    // A damaged summary loses nothing with --recover.
    let footer = mcap::read::footer(&input).expect("footer");
    let mut bad_summary = input.clone();
    bad_summary[footer.summary_start as usize + 20] ^= 0xff;
    assert!(run(&bad_summary, &SliceOptions::default()).is_err());
    let (out, report) = sliced(&bad_summary, &SliceOptions { recover: true, ..SliceOptions::default() });
    assert_eq!(messages(&out), messages(&input));
    assert!(report.damage.as_ref().is_some_and(|d| d.after_data), "{report}");
}

#[test]
fn the_binary_slices_a_file_end_to_end() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plunge-slice-test");
    std::fs::create_dir_all(&dir).expect("dir");
    let input = recording(Some(Compression::Zstd));
    let (in_path, out_path) = (dir.join("in.mcap"), dir.join("out.mcap"));
    std::fs::write(&in_path, &input).expect("write input");
    let bin = env!("CARGO_BIN_EXE_plunge-slice");

    let output = std::process::Command::new(bin)
        .arg(&in_path)
        .arg("-o")
        .arg(&out_path)
        .args(["-y", "/particles/state", "-y", "/energy", "-s", "0.002", "-E", "20000000", "--every", "2"])
        .args(["--exclude-metadata", "--compression", "lz4", "--chunk-size", "1024"])
        .output()
        .expect("run plunge-slice");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let out = std::fs::read(&out_path).expect("output");
    let summary = assert_valid(&out);
    let kept = messages(&out);
    let states: Vec<u64> = kept.iter().filter(|m| m.topic == "/particles/state").map(|m| m.log_time / STEP_NS).collect();
    assert_eq!(states, (2..20).step_by(2).collect::<Vec<_>>());
    assert_eq!(kept.iter().filter(|m| m.topic == "/energy").count(), 18);
    assert_eq!(topics_of(&kept), ["/energy", "/particles/state"]);
    let names: Vec<&str> = summary.metadata_indexes.iter().map(|m| m.name.as_str()).collect();
    assert!(names == ["plunge_slice"] && summary.attachment_indexes.len() == 1, "{names:?}");
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"));
    assert!(stderr.contains(&format!("kept {} of {} messages", kept.len(), messages(&input).len())), "{stderr}");

    // A cut file: an error (exit 1) without --recover, and no output left behind; a valid
    // prefix and a report with it.
    let cut_path = dir.join("cut.mcap");
    std::fs::write(&cut_path, &input[..input.len() / 2]).expect("write cut");
    let _ = std::fs::remove_file(&out_path);
    let failed = std::process::Command::new(bin).arg(&cut_path).arg("-o").arg(&out_path).output().expect("run");
    assert_eq!(failed.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert!(stderr.contains("damaged input") && stderr.contains("at byte"), "{stderr}");
    assert!(!out_path.exists());
    let recovered =
        std::process::Command::new(bin).arg(&cut_path).arg("-o").arg(&out_path).arg("--recover").output().expect("run");
    let stderr = String::from_utf8_lossy(&recovered.stderr);
    assert!(recovered.status.success(), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(&format!("input ends at byte {}", input.len() / 2)), "{stderr}");
    let out = std::fs::read(&out_path).expect("output");
    assert_valid(&out);
    let kept = messages(&out);
    assert_eq!(kept[..], messages(&input)[..kept.len()]);

    // A slice that fails (damage without --recover; a selection matching nothing) onto an
    // existing output leaves that file as it was and no temporary file behind: the output is
    // written under a temporary name and renamed only when complete.
    for extra in [&[][..], &["-y", "/no/such/topic"][..]] {
        let source = if extra.is_empty() { &cut_path } else { &in_path };
        let failed = std::process::Command::new(bin).arg(source).arg("-o").arg(&out_path).args(extra).output().expect("run");
        assert_eq!(failed.status.code(), Some(1), "{}", String::from_utf8_lossy(&failed.stderr));
        assert_eq!(std::fs::read(&out_path).expect("the earlier output"), out, "{extra:?}");
        assert!(plunge_format::output::PartialFile::leftovers(&out_path).is_empty(), "{extra:?}");
    }

    // A time slice keeps the last /tf and /checkpoint before its start by default (-l), none
    // with `-l ''`.
    for (extra, expected) in [(&[][..], &["/checkpoint"][..]), (&["-l", ""][..], &[][..])] {
        let _ = std::fs::remove_file(&out_path);
        let sliced = std::process::Command::new(bin).arg(&in_path).arg("-o").arg(&out_path).args(["-s", "0.002"]).args(extra).output().expect("run");
        assert!(sliced.status.success(), "{}", String::from_utf8_lossy(&sliced.stderr));
        let kept = messages(&std::fs::read(&out_path).expect("output"));
        let before: Vec<&str> = kept.iter().filter(|m| m.log_time < 2 * STEP_NS).map(|m| m.topic.as_str()).collect();
        assert_eq!(before, expected, "{extra:?}");
    }

    // Usage errors exit with 2, as in every plunge program; --help names the units.
    let usage = std::process::Command::new(bin).arg(&in_path).output().expect("run");
    assert_eq!(usage.status.code(), Some(2));
    let both =
        std::process::Command::new(bin).arg(&in_path).args(["-o", "x.mcap", "-y", "/a", "-n", "/b"]).output().expect("run");
    assert_eq!(both.status.code(), Some(2));
    let help = std::process::Command::new(bin).arg("--help").output().expect("run");
    assert!(help.status.success());
    let help = String::from_utf8_lossy(&help.stdout);
    for unit in ["(ns)", "(s,", "(bytes)", "--include-topic-regex", "--recover", "--every"] {
        assert!(help.contains(unit), "{unit} in {help}");
    }
    // The output may not be the input.
    let same = std::process::Command::new(bin).arg(&in_path).arg("-o").arg(&in_path).output().expect("run");
    assert_eq!(same.status.code(), Some(1));
    assert_eq!(std::fs::read(&in_path).expect("input"), input);
    // Nor a folder or a device node (/dev/null): refused, and left as they are.
    std::fs::create_dir_all(dir.join("folder.mcap")).expect("mkdir");
    for (target, words) in [(dir.join("folder.mcap"), "is a folder"), ("/dev/null".into(), "not a regular file")] {
        let refused = std::process::Command::new(bin).arg(&in_path).arg("-o").arg(&target).output().expect("run");
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(refused.status.code() == Some(1) && stderr.contains(words), "{stderr}");
        assert!(!std::fs::metadata(&target).expect("still there").is_file(), "{}", target.display());
    }
}
