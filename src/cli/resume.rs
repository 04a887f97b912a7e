//! `plunge resume`: continue an impact recording from one of its checkpoints, bit for bit.

use std::path::PathBuf;

use anyhow::Context;
use plunge::output::refuse_same_file;
use plunge::record::read::{read_attachments_and_metadata, read_checkpoint};
use plunge::run::Impact;
use plunge::scene::Scene;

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
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

impl ResumeCmd {
    pub fn run(self) -> anyhow::Result<std::process::ExitCode> {
        refuse_same_file(&self.recording, "recording to resume", &self.output)?;
        let info = read_attachments_and_metadata(&self.recording)?;
        let toml = info.attachments.get("scene.toml").context("the recording has no scene.toml attachment")?;
        let scene = Scene::from_toml(std::str::from_utf8(toml)?, "scene.toml attached to the recording")?;
        let surface_m: f64 = info
            .metadata
            .get("run")
            .and_then(|m| m.get(SURFACE_KEY))
            .context("the recording's run metadata has no surface height (not an impact recording?)")?
            .parse()?;
        let checkpoint = read_checkpoint(&self.recording, self.step)?;
        eprintln!("resuming from step {} (t = {:e} s)", checkpoint.header.step, checkpoint.header.time_s);
        let world = checkpoint.into_world(scene.walls().len());
        let impact = Impact::resume(&scene, world, surface_m).context("the checkpoint has no projectile")?;
        record_impact(&scene, impact, &self.output, &self.record, &self.recording, self.json)
    }
}
