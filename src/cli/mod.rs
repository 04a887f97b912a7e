//! Command-line interface: clap-derive arguments and one file per subcommand.

mod accuracy;
mod bed_cache;
mod bed_record;
mod bench;
mod pool;
mod prepare;
mod progress;
mod record_args;
mod resume;
mod run;
mod scene;
mod scene_args;
mod signals;
mod slurm;
mod sweep;
mod sweep_status;

use clap::{Parser, Subcommand};

/// plunge: 2D DEM simulations of projectiles penetrating granular beds (SI units throughout).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Threads of the pool that steps beds of ≥ 20,000 discs in parallel (smaller beds stay
    /// serial); results are bit for bit the same for any number. The pool is shared by the
    /// simulations that `sweep` and `accuracy` run at once (their --jobs). Given before the
    /// command: `plunge --threads 2 run …`.
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the validated scene, its derived quantities and the expected impact overlap.
    Scene(scene::SceneCmd),
    /// Pour and settle a bed; write it as a bed recording (.mcap) or a bed CSV (.csv).
    Prepare(prepare::PrepareCmd),
    /// Run one impact on a bed (prepared on the fly when none is given).
    Run(run::RunCmd),
    /// Continue an impact recording from one of its checkpoints (bit for bit).
    Resume(resume::ResumeCmd),
    /// Run a sweep (speeds × diameters × densities × seeds) on a local pool, resumably, or as
    /// Slurm job arrays (--slurm); --status reports a sweep folder.
    Sweep(sweep::SweepCmd),
    /// Time the impact stepper on a bed for a fixed number of steps, with each recording mode
    /// and kernel asked for (--recording, --kernel).
    Bench(bench::BenchCmd),
    /// Speed against error: ensemble depths at several dt and stiffnesses vs the scene's own dt.
    Accuracy(accuracy::AccuracyCmd),
}

/// Runs `f` on a thread of the global pool if it has more than one thread, else here (a lone
/// pool thread gains nothing, and measured 4 % slower on the reference bed).
fn on_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    if threads > 1 {
        rayon::scope(|_| f())
    } else {
        f()
    }
}

/// Runs the command line; errors go to stderr with a non-zero exit status.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    // More threads than a few per core only cost memory and wake-ups (results are the same).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cli.threads == 0 || cli.threads > 4 * cores {
        plunge_format::stderrln!("error: --threads {}: must be between 1 and {} (4 × the {cores} cores here)", cli.threads, 4 * cores);
        return std::process::ExitCode::from(2);
    }
    // The main thread's stack size for the pool thread a command may run on.
    let stack_bytes = 8 << 20;
    if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(cli.threads).stack_size(stack_bytes).build_global() {
        plunge_format::stderrln!("error: cannot start {} threads: {e}", cli.threads);
        return std::process::ExitCode::FAILURE;
    }
    if let Err(e) = signals::install() {
        plunge_format::stderrln!("warning: cannot install the SIGINT/SIGTERM handlers (a signal will kill the process and leave its recordings unfinished): {e}");
    }
    let done = |r: anyhow::Result<()>| r.map(|()| std::process::ExitCode::SUCCESS);
    // A command that steps one simulation runs on a thread of the pool when there are several,
    // which then takes part in every parallel loop instead of waiting for the pool at each one.
    // `sweep` and `accuracy`, which run several simulations at once, call the pool from their
    // own threads.
    let threads = cli.threads;
    let result = match cli.command {
        Command::Scene(c) => done(c.run()),
        Command::Prepare(c) => on_pool(threads, || done(c.run())),
        Command::Run(c) => on_pool(threads, || c.run()),
        Command::Resume(c) => on_pool(threads, || c.run()),
        Command::Bench(c) => on_pool(threads, || done(c.run())),
        Command::Sweep(c) => done(c.run()),
        Command::Accuracy(c) => done(c.run()),
    };
    let code = match result {
        Ok(code) => code,
        Err(e) => {
            plunge_format::stderrln!("error: {}", plunge_format::command_line::error_text(&e));
            // Work a signal stopped exits as the signal would have (128 + its number).
            signals::exit_status().map_or(std::process::ExitCode::FAILURE, std::process::ExitCode::from)
        }
    };
    plunge_format::console::exit_status(code)
}
