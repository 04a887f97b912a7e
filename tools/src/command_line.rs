//! What the tools' binaries share about their command lines.

use std::process::ExitCode;

/// Parses the command line into `A`. `--help` and `--version` print to stdout and the
/// program succeeds; a usage error is printed to stderr and exits with 1, like any other error.
pub fn parse_args<A: clap::Parser>() -> Result<A, ExitCode> {
    A::try_parse().map_err(|e| {
        let _ = e.print();
        if e.use_stderr() {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        }
    })
}
