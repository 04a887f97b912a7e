//! `plunge-replay FILE`: replay a plunge recording (MCAP) from the file alone.
//!
//! - default: every selected message decoded, in log-time order, one JSON object per line in
//!   the envelope of `mcap cat --json` (`{"topic","sequence","log_time","publish_time","data"}`,
//!   times in decimal seconds), or `--csv` for the CSV table of a single topic; `--pace F`
//!   plays them at F wall seconds per simulated second; a selection (-y/-n, a time range)
//!   that matches no message is an error;
//! - `--at T`: the whole bed (the `/particles/state` frame at or just before simulated time T)
//!   as CSV;
//! - `--picture OUT.png|OUT.svg [--times T1,T2,…]`: a row of panels of the bed (the paper's
//!   Figure 1).
//!
//! Data goes to stdout, diagnostics to stderr; the exit status is 1 on any error (usage
//! errors included). Topic and time flags are those of `plunge-slice` and `mcap filter`.

use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use plunge_format::number::number;
use plunge_tools::replay::{
    bed_state_at, draw_picture, seconds_to_ns, stream, write_bed_state_csv, DecodeOptions, McapFile, MessageFilter,
    OutputFormat, PictureOptions, ReplayError, StreamOptions,
};

/// Flags of the message stream, meaningless with --at or --picture.
const STREAM_ONLY: [&str; 10] =
    ["csv", "format", "pace", "full_scene", "include", "exclude", "start", "start_secs", "end", "end_secs"];

/// `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// JSON lines in `mcap cat --json`'s envelope.
    Json,
    /// One CSV table of a single topic.
    Csv,
    /// Extended XYZ of the particle frames.
    Xyz,
}

/// Replay a plunge recording: decoded messages (JSON lines or CSV), the bed at a time, or a
/// picture of the impact.
///
/// Three modes: the message stream (default), --at-s (the bed at a time) and --picture; the
/// stream's flags (-y or -n, which exclude each other; -S/-s and -E/-e; --csv, --pace,
/// --full-scene) combine with each other, not with the other modes. Simulated times (--at-s,
/// --times-s) are the payloads' exact `time_s`; the range flags act on MCAP log time
/// (= simulated time × the recording's viewer_time_scale, 1 by default). A selection (-y/-n,
/// a time range) that matches no message exits with 1.
#[derive(Debug, Parser)]
#[command(name = "plunge-replay", version, long_about)]
struct Args {
    /// The recording (.mcap). Files without a summary (unfinished, truncated) are read linearly.
    file: PathBuf,

    /// Keep only topics matching this regex, matched against the whole topic (repeatable:
    /// any; default: all topics). As in `plunge-slice` and `mcap filter`.
    #[arg(short = 'y', long = "include-topic-regex", value_name = "REGEX", conflicts_with = "exclude")]
    include: Vec<String>,

    /// Drop topics matching this regex, matched against the whole topic (repeatable: any).
    #[arg(short = 'n', long = "exclude-topic-regex", value_name = "REGEX")]
    exclude: Vec<String>,

    /// Keep messages logged at or after this log time (ns).
    #[arg(short = 'S', long = "start", value_name = "NS", conflicts_with = "start_secs")]
    start: Option<u64>,

    /// Keep messages logged at or after this log time (s).
    #[arg(short = 's', long = "start-secs", value_name = "S")]
    start_secs: Option<f64>,

    /// Keep messages logged before this log time (ns, exclusive).
    #[arg(short = 'E', long = "end", value_name = "NS", conflicts_with = "end_secs")]
    end: Option<u64>,

    /// Keep messages logged before this log time (s, exclusive).
    #[arg(short = 'e', long = "end-secs", value_name = "S")]
    end_secs: Option<f64>,

    /// Write the selected topic as one CSV table instead of JSON lines (exactly one topic must
    /// be selected, e.g. -y '^/energy$'; one row per disc, contact event or body for array
    /// messages). The same as --format csv.
    #[arg(long, conflicts_with = "format")]
    csv: bool,

    /// Output of the stream: json (JSON lines), csv (as --csv) or xyz (extended XYZ of the
    /// /particles/state frames, for OVITO: id, radius, position, velocity and angular
    /// velocity per disc, SI units; selects /particles/state unless -y says otherwise).
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,

    /// Emit messages paced at FACTOR wall-clock seconds per simulated second (1000 plays a
    /// 2 ms impact in 2 s; 0 = as fast as possible).
    #[arg(long, value_name = "FACTOR", default_value_t = 0.0)]
    pace: f64,

    /// Decode every sphere and cube of /particles/scene (default: entity ids and counts).
    #[arg(long)]
    full_scene: bool,

    /// Print the whole bed at simulated time T (s) as CSV
    /// (id,x_m,y_m,vx_m_per_s,vy_m_per_s,angle_rad,omega_rad_per_s,radius_m): the
    /// /particles/state frame at or just before T; stderr says which frame was used. A time
    /// beyond the recording, or farther after its frame than the recording's frame interval
    /// (a sweep's runs record frames at the start and the end only), exits 1 naming the frames
    /// on either side, unless --nearest.
    #[arg(long = "at-s", visible_alias = "at", value_name = "T", allow_hyphen_values = true, conflicts_with_all = STREAM_ONLY, conflicts_with = "picture")]
    at: Option<f64>,
    /// With --at-s: answer with the frame nearest to T, however far.
    #[arg(long, requires = "at")]
    nearest: bool,

    /// Draw a row of bed panels to OUT (.png or .svg): discs at world size coloured by speed
    /// (m/s, 0 to the 99th percentile of the bed discs shown, or --speed-range-m-per-s), the
    /// projectile in orange as in the viewer, the box walls, each panel titled with its time
    /// (ms), a scale bar (mm).
    #[arg(long, value_name = "OUT", conflicts_with_all = STREAM_ONLY)]
    picture: Option<PathBuf>,

    /// Simulated times of the panels (s, comma-separated), each drawn from the frame at or
    /// just before it (default: five evenly spaced over the recorded frames).
    #[arg(long = "times-s", visible_alias = "times", value_name = "T1,T2,...", value_delimiter = ',', requires = "picture")]
    times: Option<Vec<f64>>,

    /// Width of the window of each panel (pixels; default: the smallest disc gets a 5 px
    /// radius, within 320–640 px).
    #[arg(long, value_name = "PX", requires = "picture")]
    panel_width_px: Option<u32>,

    /// Fixed colour scale of --picture (m/s): the speeds of its bottom and top colours, so
    /// that pictures of different runs compare (default: 0 to this picture's 99th percentile).
    #[arg(long, value_name = "MIN,MAX", value_parser = plunge_format::command_line::number_range, requires = "picture")]
    speed_range_m_per_s: Option<(f64, f64)>,

    /// Also report how the file was read (chunks decompressed, …) on stderr.
    #[arg(short, long)]
    verbose: bool,

    /// Read a file that was not finished (no footer: cut short, or its writer killed) up to
    /// its damage, instead of refusing it; the exit status is still 1 if the read ends early.
    #[arg(long)]
    allow_unfinished: bool,
}

fn main() -> ExitCode {
    let args: Args = match plunge_format::command_line::parse_args() {
        Ok(args) => args,
        Err(code) => return code,
    };
    let code = match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            plunge_format::stderrln!("plunge-replay: error: {}", plunge_format::command_line::error_text(&e));
            ExitCode::FAILURE
        }
    };
    plunge_format::console::exit_status(code)
}

/// A reader that closed stdout early (`| head`) is not an error.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            || matches!(c.downcast_ref::<ReplayError>(), Some(ReplayError::Io { source, .. }) if source.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn run(args: &Args) -> anyhow::Result<()> {
    let file = McapFile::open_with(&args.file, args.allow_unfinished)?;
    for note in file.notes() {
        plunge_format::stderrln!("plunge-replay: {}: {note}", file.name());
    }
    let mut out = BufWriter::new(std::io::stdout().lock());
    if let Some(t) = args.at {
        let frame = bed_state_at(&file, t, args.nearest)?;
        plunge_format::stderrln!(
            "plunge-replay: bed at t = {} s: frame at t = {} s (step {}, sequence {}, {} discs)",
            number(t),
            number(frame.frame.time_s),
            frame.frame.step,
            frame.sequence,
            frame.frame.len()
        );
        write_bed_state_csv(&mut out, &frame.frame).context("writing the bed state")?;
        out.flush().context("writing the bed state")?;
        return Ok(());
    }
    if let Some(path) = &args.picture {
        let options = PictureOptions {
            times_s: args.times.clone(),
            panel_width_px: args.panel_width_px,
            speed_range_m_per_s: args.speed_range_m_per_s,
        };
        let report = draw_picture(&file, path, &options)?;
        for w in &report.warnings {
            plunge_format::stderrln!("plunge-replay: warning: {w}");
        }
        for p in &report.panels {
            plunge_format::stderrln!(
                "plunge-replay: panel t = {} s: frame at t = {} s (step {}, {} discs)",
                number(p.requested_s),
                number(p.frame_time_s),
                p.step,
                p.discs
            );
        }
        plunge_format::stderrln!(
            "plunge-replay: wrote {} ({}×{} px; colour scale {}–{:.3e} m/s, fastest bed disc {:.3e} m/s; projectile: {})",
            path.display(),
            report.width_px,
            report.height_px,
            number(report.speed_min_m_per_s),
            report.speed_max_m_per_s,
            report.fastest_m_per_s,
            report.projectile.reason
        );
        return Ok(());
    }
    let start = match (args.start, args.start_secs) {
        (Some(ns), _) => ns,
        (None, Some(s)) => seconds_to_ns(s, "--start-secs")?,
        (None, None) => 0,
    };
    let end = match (args.end, args.end_secs) {
        (Some(ns), _) => Some(ns),
        (None, Some(s)) => Some(seconds_to_ns(s, "--end-secs")?),
        (None, None) => None,
    };
    if !(args.pace.is_finite() && args.pace >= 0.0) {
        anyhow::bail!("--pace must be a finite factor ≥ 0, got {}", args.pace);
    }
    let format = match (args.csv, args.format) {
        (true, _) | (_, Format::Csv) => OutputFormat::Csv,
        (_, Format::Json) => OutputFormat::JsonLines,
        (_, Format::Xyz) => OutputFormat::Xyz,
    };
    let frames_only = [regex::escape(plunge_schemas::topics::PARTICLES_STATE)];
    let include = if format == OutputFormat::Xyz && args.include.is_empty() && args.exclude.is_empty() { &frames_only[..] } else { &args.include[..] };
    let filter = MessageFilter::new(include, &args.exclude, start, end)?;
    let options = StreamOptions {
        format,
        pace: args.pace,
        decode: DecodeOptions { full_scene: args.full_scene },
    };
    let report = stream(&file, &filter, options, &mut out)?;
    if report.messages == 0 && !filter.keeps_all() {
        let topics = file.selected_topics(&MessageFilter::all()).map_or("unknown (no summary)".into(), |t| t.into_iter().collect::<Vec<_>>().join(", "));
        anyhow::bail!("no message matches the selection (-y/-n, whole topics, and the time range); the file's topics: {topics}");
    }
    if args.verbose {
        plunge_format::stderrln!(
            "plunge-replay: {} messages; {} of {} chunks decompressed",
            report.messages, report.chunks_read, report.chunks_in_file
        );
    }
    Ok(())
}
