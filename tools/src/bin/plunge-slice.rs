//! `plunge-slice IN -o OUT`: copy a plunge recording keeping some topics, a log-time range and
//! every N-th particle frame, or salvage a damaged one with `--recover`. The flags are those of
//! `mcap filter` where it has the option; see [`plunge_tools::slice`] for the differences.

use std::fs;
use std::io::{BufWriter, Write};
use std::num::NonZeroU64;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Parser;
use plunge_tools::slice::{seconds_to_ns, slice, OutputCompression, SliceOptions, SliceReport, TimeRange, DEFAULT_CHUNK_SIZE};
use plunge_format::output::{refuse_same_file, PartialFile};
use plunge_format::topic_filter::TopicFilter;

/// Filter, decimate or salvage a plunge recording (MCAP) into a new one with a full summary.
///
/// Times are log times: nanoseconds (ns) with -S/-E, seconds (s) with -s/-e; a message is kept
/// when start <= log time < end. -y and -n exclude each other (as in `mcap filter`); every
/// other flag combines with them and with each other. Prints a one-line report on stderr;
/// exits with 1 on error, and when a selection (-y/-n, a time range) matches no message
/// (nothing is written).
#[derive(Parser, Debug)]
#[command(name = "plunge-slice", version, long_about)]
struct Args {
    /// Input recording (.mcap).
    input: PathBuf,
    /// Output file (.mcap); must not be the input.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Keep only topics matching this regex, matched against the whole topic (repeatable: any).
    #[arg(short = 'y', long = "include-topic-regex", value_name = "RE", conflicts_with = "exclude")]
    include: Vec<String>,
    /// Drop topics matching this regex, matched against the whole topic (repeatable: any).
    #[arg(short = 'n', long = "exclude-topic-regex", value_name = "RE")]
    exclude: Vec<String>,
    /// Keep messages logged at or after this log time (ns).
    #[arg(short = 'S', long, value_name = "NS", alias = "start-nsecs", conflicts_with = "start_secs")]
    start: Option<u64>,
    /// Keep messages logged at or after this log time (s, decimals allowed).
    #[arg(short = 's', long, value_name = "S")]
    start_secs: Option<f64>,
    /// Keep messages logged before this log time (ns).
    #[arg(short = 'E', long, value_name = "NS", alias = "end-nsecs", conflicts_with = "end_secs")]
    end: Option<u64>,
    /// Keep messages logged before this log time (s, decimals allowed).
    #[arg(short = 'e', long, value_name = "S")]
    end_secs: Option<f64>,
    /// With a start time: on kept topics matching any of these regexes (whole topics), also
    /// keep the last message before the start, as `mcap filter -l` does. By default the frame
    /// transform and the latest checkpoint, so that a time slice still shows in the viewer and
    /// holds the state it starts from; `-l ''` keeps none.
    #[arg(short = 'l', long = "last-per-channel-topic-regex", value_name = "RE", default_values_t = [String::from("/tf"), String::from("/checkpoint")])]
    last_per_channel: Vec<String>,
    /// Keep every N-th message of /particles/state, /particles/scene and /contacts/forces
    /// (each counted among the messages the other filters keep; the first is kept). Other
    /// topics keep all.
    #[arg(long, value_name = "N", default_value = "1")]
    every: NonZeroU64,
    /// Do not copy Metadata records (copied by default).
    #[arg(long)]
    exclude_metadata: bool,
    /// Do not copy attachments (copied by default, whatever their log time).
    #[arg(long)]
    exclude_attachments: bool,
    /// Chunk compression of the output.
    #[arg(long, value_enum, default_value_t, alias = "output-compression")]
    compression: OutputCompression,
    /// Target uncompressed chunk size of the output (bytes).
    #[arg(long, value_name = "BYTES", default_value_t = DEFAULT_CHUNK_SIZE)]
    chunk_size: u64,
    /// Salvage a truncated or damaged input: keep everything before the first damage, report
    /// what was lost, and still write a valid output. Without it, damage is an error.
    #[arg(long)]
    recover: bool,
}

impl Args {
    /// The library's options.
    fn options(&self) -> anyhow::Result<SliceOptions> {
        let time = |ns: Option<u64>, secs: Option<f64>| secs.map(seconds_to_ns).transpose().map(|s| ns.or(s));
        Ok(SliceOptions {
            topics: TopicFilter::new(&self.include, &self.exclude)?,
            time_range: TimeRange::new(time(self.start, self.start_secs)?, time(self.end, self.end_secs)?)?,
            last_per_channel: Some(TopicFilter::new(&self.last_per_channel, &[])?),
            every: self.every,
            metadata: !self.exclude_metadata,
            attachments: !self.exclude_attachments,
            compression: self.compression,
            chunk_size: self.chunk_size,
            recover: self.recover,
        })
    }
}

/// Refuses an input that the other tools refuse: read once through plunge-format's reader
/// (its CRCs, chunk layout, metadata and every message with its checks), so that a slice is
/// never the one tool that accepts a file contradicting itself. `--recover` salvages instead.
fn refuse_what_the_readers_refuse(input: &std::path::Path) -> anyhow::Result<()> {
    let recording = plunge_format::recording::Recording::open(input)?;
    for message in recording.every_message() {
        message?;
    }
    Ok(())
}

fn run(args: &Args) -> anyhow::Result<SliceReport> {
    let options = args.options()?;
    // A missing folder or an output that is no regular file is named as the user gave it.
    PartialFile::check_destination(&args.output)?;
    let input = fs::read(&args.input).with_context(|| format!("reading {}", args.input.display()))?;
    refuse_same_file(&args.input, "input", &args.output)?;
    // Written under a temporary name and renamed onto OUT only when complete: a failed or
    // killed slice never leaves half a file under OUT nor destroys the file OUT was.
    let partial = PartialFile::new(&args.output);
    let file = partial.create().with_context(|| format!("creating {} (the temporary file of {})", partial.partial().display(), args.output.display()))?;
    let mut out = BufWriter::new(file);
    let written = slice(&input, &options, &mut out).map_err(anyhow::Error::from).and_then(|report| {
        out.flush()?;
        Ok(report)
    });
    drop(out);
    let discard = || {
        // What was written is no slice of the input; a failure to remove it changes nothing.
        let _ = fs::remove_file(partial.partial());
    };
    // The slicer's own checks first (they name the damage its way); then what the other
    // tools refuse, before the slice is committed.
    let written = written.and_then(|report| if args.recover { Ok(report) } else { refuse_what_the_readers_refuse(&args.input).map(|()| report) });
    let report = match written {
        Ok(report) => report,
        Err(e) => {
            discard();
            return Err(e.context(format!("{} -> {}", args.input.display(), args.output.display())));
        }
    };
    let selects = !(options.topics.keeps_all() && options.time_range == TimeRange::all());
    if report.messages_kept == 0 && selects && !args.recover {
        discard();
        bail!(
            "no message of {} matches the selection (-y/-n, whole topics, and the time range): nothing written to {}",
            args.input.display(),
            args.output.display()
        );
    }
    partial.commit()?;
    Ok(report)
}

fn main() -> ExitCode {
    let args: Args = match plunge_format::command_line::parse_args() {
        Ok(args) => args,
        Err(code) => return code,
    };
    let code = match run(&args) {
        Ok(report) => {
            plunge_format::stderrln!("plunge-slice: {}: {report}", args.output.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            plunge_format::stderrln!("plunge-slice: error: {}", plunge_format::command_line::error_text(&e));
            ExitCode::FAILURE
        }
    };
    plunge_format::console::exit_status(code)
}
