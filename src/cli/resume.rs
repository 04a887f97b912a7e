//! `plunge resume`: continue an impact recording from one of its checkpoints into a whole run.

use std::path::{Path, PathBuf};

use anyhow::Context;
use plunge::record::metadata::flatten;
use plunge::record::metadata::{outcome_stop_reason, STOP_REASON};
use plunge::record::read::{checkpoint_headers, checkpoint_of};
use plunge::run::StopReason;
use plunge::record::Recorder;
use plunge::run::Impact;
use plunge::scene::Scene;
use plunge_schemas::metadata::{BED, CONTINUED_FROM_FILE, CONTINUED_FROM_STEP, OUTCOME, RESUMED_AT_STEP, RUN, SCENE};
use plunge_schemas::topics;
use plunge_format::number::number;
use plunge_format::output::refuse_same_file;
use plunge_format::recording::Recording;

use super::progress::ProgressArgs;
use super::record_args::{create_recorder_with, recorded_options};
use super::run::{projectile_context, report_recorded, run_recorded, SURFACE_KEY};

/// Continue an impact from a checkpoint of its recording: the output is the whole run, the
/// recording's messages up to the checkpoint and the continuation, recorded as the original
/// was (its summary and statistics those of the uninterrupted run).
#[derive(clap::Args, Debug)]
pub struct ResumeCmd {
    /// The impact recording (from `plunge run`).
    recording: PathBuf,
    /// Step of the checkpoint to resume from [default: the last one; for a run stopped by a
    /// signal (interrupted), the last one before the stop, so that the whole run it writes is
    /// the uninterrupted run bit for bit].
    #[arg(long)]
    step: Option<u64>,
    /// List the recording's checkpoints (step, time, why written) and exit.
    #[arg(long, conflicts_with_all = ["step", "output"])]
    list: bool,
    /// Output recording of the whole run.
    #[arg(long, short = 'o', required_unless_present = "list")]
    output: Option<PathBuf>,
    #[command(flatten)]
    progress: ProgressArgs,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// Resume from a recording that was not finished (its writer killed): from its last
    /// checkpoint before the damage.
    #[arg(long)]
    allow_unfinished: bool,
}

impl ResumeCmd {
    pub fn run(self) -> anyhow::Result<std::process::ExitCode> {
        if self.list {
            let recording = Recording::open_with(&self.recording, self.allow_unfinished)?;
            plunge_format::stdout!("{}", checkpoint_list(&recording)?);
            return Ok(std::process::ExitCode::SUCCESS);
        }
        let output = self.output.clone().context("--output is required")?;
        let progress = self.progress.interval()?;
        let (scene, online) = continue_run(&self.recording, &output, self.step, self.allow_unfinished, progress)?;
        report_recorded(&scene, &online, &output, self.json)
    }
}

/// Continues the impact of `recording_path` from its checkpoint at `step` (default: the last; an
/// interrupted run's last before its stop) into the whole run at `output`, recorded as the
/// original was: `plunge resume`, and a sweep rerun of a stopped or killed job.
pub fn continue_run(
    recording_path: &Path,
    output: &Path,
    step: Option<u64>,
    allow_unfinished: bool,
    progress: Option<std::time::Duration>,
) -> anyhow::Result<(Scene, plunge::run::RunSummary)> {
    let name = recording_path.display().to_string();
    refuse_same_file(recording_path, "recording to resume", output)?;
    plunge_format::output::PartialFile::check_destination(output)?;
    let recording = Recording::open_with(recording_path, allow_unfinished)?;
    let metadata = recording.metadata_so_far().clone();
    let run = metadata.get(RUN).with_context(|| format!("{name}: no run metadata (not a plunge recording?)"))?;
    anyhow::ensure!(run.get("kind").is_some_and(|k| k == "impact"), "{name}: not an impact recording (run.kind is not impact)");
    if let Some(step) = run.get(RESUMED_AT_STEP) {
        anyhow::bail!("{name} holds only the tail, from step {step}, of a run resumed by an older plunge: resume its parent instead");
    }
    let toml = recording.attachment("scene.toml")?.with_context(|| format!("{name}: the recording has no scene.toml attachment"))?;
    let scene = Scene::from_toml(std::str::from_utf8(&toml)?, &format!("scene.toml attached to {name}"))?;
    let surface_m: f64 = run
        .get(SURFACE_KEY)
        .with_context(|| format!("{name}: its run metadata has no surface height (not an impact recording?)"))?
        .parse()?;
    let options = recorded_options(run).with_context(|| format!("{name}: cannot record the continuation as the run was recorded"))?;
    let end = metadata.get(OUTCOME).and_then(|o| o.get("steps")).and_then(|s| s.parse::<u64>().ok());
    let interrupted = outcome_stop_reason(&metadata) == Some(StopReason::Interrupted);
    let chosen = match (step, end) {
        // A run stopped by a signal wrote a checkpoint at the stop, beside that step's
        // end-of-run messages; the periodic checkpoint before it continues the run as if
        // it had never stopped.
        (None, Some(end)) if interrupted => Some(
            checkpoint_headers(&recording)?
                .iter()
                .rev()
                .find(|h| h.step < end)
                .with_context(|| format!("{name}: no checkpoint before its stop at step {end}"))?
                .step,
        ),
        (given, _) => given,
    };
    let checkpoint = checkpoint_of(&recording, chosen)?;
    let step = checkpoint.header.step;
    if let Some(end) = end {
        anyhow::ensure!(step < end, "{name}: the run ended at step {end}, so its checkpoint at step {step} has nothing to continue (give the --step of an earlier one)");
    }
    let monitors = checkpoint.impact.with_context(|| {
        format!("{name}: the checkpoint at step {step} carries no impact monitors (recorded by an older plunge), so the run cannot be continued as a whole run")
    })?;
    plunge_format::stderrln!("resuming from step {step} (t = {} s)", number(checkpoint.header.time_s));
    let world = checkpoint.into_world(scene.walls().len());
    let impact = Impact::resume(&scene, world, surface_m, &monitors).context("the checkpoint has no projectile")?;
    // The parent's records (its identity: bed, scene, launch), noting where it was continued.
    let mut run = run.clone();
    run.insert(CONTINUED_FROM_STEP.into(), step.to_string());
    run.insert(CONTINUED_FROM_FILE.into(), name.clone());
    let scene_record = metadata.get(SCENE).cloned().unwrap_or_else(|| flatten(&scene));
    let mut records = vec![(SCENE.to_string(), scene_record), (RUN.to_string(), run)];
    // What the parent recorded of its bed (recordings before session 24 have no such record).
    records.extend(metadata.get(BED).map(|bed| (BED.to_string(), bed.clone())));
    let dt = scene.time.dt_s;
    let mut recorder = create_recorder_with(output, &scene, options, dt, Some(projectile_context(&impact)), records)?;
    copy_first_part(&recording, step, &mut recorder).with_context(|| format!("{name}: copying its messages up to step {step}"))?;
    recorder.continue_after(&impact.world, monitors.since_launch.launch_total_energy_j);
    let online = run_recorded(&scene, impact, recorder, progress)?;
Ok((scene, online))
}

/// The checkpoints of `recording`, one a line: step, simulated time (s) and why it was written
/// (the start; periodic, every `--checkpoint-interval-s`; the end of the run, with its stop
/// reason).
fn checkpoint_list(recording: &Recording) -> anyhow::Result<String> {
    let outcome = recording.metadata_so_far().get(OUTCOME).cloned().unwrap_or_default();
    let end = outcome.get("steps").and_then(|s| s.parse::<u64>().ok());
    let reason = outcome.get(STOP_REASON).cloned().unwrap_or_else(|| "no outcome: cut before its end".into());
    let mut text = String::from("step\ttime_s\twritten\n");
    for h in checkpoint_headers(recording)? {
        let why = if h.step == 0 {
            "start".to_string()
        } else if Some(h.step) == end {
            format!("end ({reason})")
        } else {
            "periodic".to_string()
        };
        text += &format!("{}\t{}\t{why}\n", h.step, number(h.time_s));
    }
    Ok(text)
}

/// Copies every message of `recording` up to and including its `/checkpoint` of `step` (the
/// last message the run wrote for that step) into `recorder`, but the static `/tf`, which
/// every recording starts with of its own.
fn copy_first_part(recording: &Recording, step: u64, recorder: &mut Recorder) -> anyhow::Result<()> {
    for message in recording.every_message() {
        let message = message?;
        if message.topic == topics::TF {
            continue;
        }
        let last = message.topic == topics::CHECKPOINT
            && plunge_schemas::plunge::root_as_checkpoint(&message.data).is_ok_and(|c| c.step() == step);
        recorder.copy(&message.topic, message.log_time_ns, message.data)?;
        if last {
            return Ok(());
        }
    }
    anyhow::bail!("the messages end before the checkpoint of step {step}")
}

