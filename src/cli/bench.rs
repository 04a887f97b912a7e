//! `plunge bench`: the impact stepper's speed on a bed, without and with recording, modes
//! interleaved in one go so that machine noise hits them alike.

use std::path::{Path, PathBuf};

use plunge::bed::BedState;
use plunge::physics::kernel::Kernel;
use plunge::physics::{StepSink, StepView};
use plunge::record::{ProjectileContext, RecorderOptions};
use plunge::run::Impact;
use plunge::scene::Scene;

use super::record_args::{create_recorder, run_metadata};
use super::scene_args::SceneArgs;

/// Time a fixed number of impact steps.
#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Bed (`.mcap` from `plunge prepare`, or CSV) to launch the projectile on.
    #[arg(long)]
    bed: PathBuf,
    /// Steps to time per repetition.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Recording modes to compare: off, contacts (contact events computed, nothing written),
    /// analysis (what a sweep records by default), default (the impact defaults), forces (the
    /// defaults and `/contacts/forces`), every-step (every channel at every step).
    #[arg(long, value_delimiter = ',', default_value = "off")]
    recording: Vec<String>,
    /// Repetitions of the whole set of modes.
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// Bed–bed kernels to compare, interleaved with the recording modes: simd (the default:
    /// four pairs at a time in AVX2, or unchecked where the CPU lacks it), unchecked (scalar)
    /// and checked (the bounds-checked scalar reference); the same bits with each.
    #[arg(long, value_delimiter = ',', default_value = "simd")]
    kernel: Vec<String>,
}

/// A sink that asks for contact events and drops them: the kernel's share of recording.
struct EventsOnly;

impl StepSink for EventsOnly {
    type Error = std::convert::Infallible;

    fn wants_contact_events(&self) -> bool {
        true
    }

    fn end_step(&mut self, _view: &StepView<'_>) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl BenchCmd {
    pub fn run(self) -> anyhow::Result<()> {
        let scene = self.scene.load()?;
        let bed = super::run::load_bed(&scene, Some(&self.bed), Path::new("."), false)?.state;
        let dir = std::env::temp_dir().join(format!("plunge-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let kernels: Vec<Kernel> = self
            .kernel
            .iter()
            .map(|k| {
                Kernel::from_name(k).ok_or_else(|| {
                    let names: Vec<&str> = Kernel::ALL.iter().map(|k| k.name()).collect();
                    anyhow::anyhow!("--kernel: unknown kernel {k:?} ({})", names.join(", "))
                })
            })
            .collect::<anyhow::Result<_>>()?;
        for repetition in 0..self.repeat {
            for (mode, (kernel, name)) in self.recording.iter().flat_map(|m| kernels.iter().zip(&self.kernel).map(move |k| (m, k))) {
                let (seconds, bytes, last) = self.time_mode(&scene, &bed, mode, *kernel, &dir)?;
                plunge_format::stdoutln!(
                    "repeat={repetition} recording={mode} kernel={name} plunge_steps_per_s={:.1} file_mb={:.3} writer_mb_per_s={:.1}",
                    self.steps as f64 / seconds,
                    bytes as f64 / 1e6,
                    bytes as f64 / 1e6 / seconds
                );
                if repetition == 0 && mode == &self.recording[0] && name == &self.kernel[0] {
                    plunge_format::stdoutln!("atoms={}", last.world.particles.len());
                    plunge_format::stdoutln!("kernel_in_use={}", last.stepper.kernel_in_use(&last.world).name());
                    plunge_format::stdoutln!("neighbour_rebuilds={}", last.stepper.rebuilds());
                    plunge_format::stdoutln!("candidate_pairs={}", last.world.contacts.bed.second.len());
                    plunge_format::stdoutln!("contacts={}", last.world.tally.contact_count);
                    let p = last.projectile;
                    plunge_format::stdoutln!("projectile_y_m={}", last.world.particles.position_m[p].y);
                    plunge_format::stdoutln!("projectile_vy_m_per_s={}", last.world.particles.velocity_m_per_s[p].y);
                }
            }
        }
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }

    /// Runs `steps` steps in `mode`; returns wall seconds (recording finished included),
    /// file bytes and the final state.
    fn time_mode(&self, scene: &Scene, bed: &BedState, mode: &str, kernel: Kernel, dir: &Path) -> anyhow::Result<(f64, u64, Impact)> {
        let mut impact = Impact::launch(scene, bed);
        impact.stepper.set_kernel(kernel);
        let dt = scene.time.dt_s;
        let options = match mode {
            "off" | "contacts" => None,
            "default" => Some(RecorderOptions::impact()),
            "forces" => Some(RecorderOptions { contact_forces: true, ..RecorderOptions::impact() }),
            "analysis" => Some(RecorderOptions::analysis()),
            "every-step" => Some(RecorderOptions {
                frame_interval_s: 0.0,
                viewer_interval_s: 0.0,
                sample_interval_s: 0.0,
                ..RecorderOptions::impact()
            }),
            other => anyhow::bail!("--recording: unknown mode {other:?} (off, contacts, analysis, default, forces, every-step)"),
        };
        let clock = std::time::Instant::now();
        let mut bytes = 0;
        match (mode, options) {
            ("contacts", _) => {
                for _ in 0..self.steps {
                    impact.stepper.step(&mut impact.world, &mut EventsOnly)?;
                }
            }
            (_, None) => {
                for _ in 0..self.steps {
                    impact.stepper.step(&mut impact.world, &mut ())?;
                }
            }
            (_, Some(options)) => {
                let path = dir.join(format!("{mode}.mcap"));
                let run = run_metadata("bench", scene, &scene.time, None, &options);
                let context = ProjectileContext { index: impact.projectile, surface_m: impact.surface_m };
                let mut recorder = create_recorder(&path, scene, options, dt, Some(context), run)?;
                recorder.start(&impact.world, dt)?;
                for _ in 0..self.steps {
                    impact.stepper.step(&mut impact.world, &mut recorder)?;
                }
                bytes = recorder.finish(&impact.world, dt)?.file_bytes;
            }
        }
        Ok((clock.elapsed().as_secs_f64(), bytes, impact))
    }
}
