//! The `plunge` command: scenes, bed preparation and impact runs.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
