//! `plunge resume`: continue an impact recording from one of its checkpoints, bit for bit.

use std::path::PathBuf;

use anyhow::Context;
use plunge_tools::output::refuse_same_file;
use plunge::record::read::checkpoint_of;
use plunge_tools::number::number;
use plunge_tools::recording::Recording;
use plunge::run::Impact;
use plunge::scene::Scene;

use super::progress::ProgressArgs;
use super::record_args::RecordArgs;
use super::run::{record_impact, SURFACE_KEY};

/// Continue an impact from a checkpoint of its recording.
#[derive(clap::Args, Debug)]
pub struct ResumeCmd {
    /// The impact recording (from `plunge run`).
    recording: PathBuf,
    /// Step of the checkpoint to resume from [default: the last one].
    #[arg(long)]
    step: Option<u64>,
    /// Output recording of the continued run.
    #[arg(long, short = 'o')]
    output: PathBuf,
    #[command(flatten)]
    record: RecordArgs,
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
        refuse_same_file(&self.recording, "recording to resume", &self.output)?;
        plunge_tools::output::PartialFile::check_destination(&self.output)?;
        let recording = Recording::open_with(&self.recording, self.allow_unfinished)?;
        let toml = recording.attachment("scene.toml")?.context("the recording has no scene.toml attachment")?;
        let scene = Scene::from_toml(std::str::from_utf8(&toml)?, &format!("scene.toml attached to {}", self.recording.display()))?;
        let surface_m: f64 = recording
            .metadata_so_far()
            .get("run")
            .and_then(|m| m.get(SURFACE_KEY))
            .with_context(|| format!("{}: its run metadata has no surface height (not an impact recording?)", self.recording.display()))?
            .parse()?;
        let checkpoint = checkpoint_of(&recording, self.step)?;
        plunge_tools::stderrln!("resuming from step {} (t = {} s)", checkpoint.header.step, number(checkpoint.header.time_s));
        // From step 0 the continuation is the whole run again, on the parent's own bed: its bed
        // is that bed, not the parent recording (a later checkpoint's state is the parent's).
        let parent_bed = recording.metadata_so_far().get("run").and_then(|m| m.get("bed_file")).map(std::path::PathBuf::from);
        let bed = match parent_bed {
            Some(bed) if checkpoint.header.step == 0 => bed,
            _ => self.recording.clone(),
        };
        let world = checkpoint.into_world(scene.walls().len());
        let impact = Impact::resume(&scene, world, surface_m).context("the checkpoint has no projectile")?;
        record_impact(&scene, impact, &self.output, &self.record, &bed, self.json, self.progress.interval()?)
    }
}
