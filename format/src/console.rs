//! Printing to stdout and stderr that never panics.
//!
//! `println!` panics when its write fails: on a pipe whose reader has gone (`plunge scene |
//! head -1`) or on a terminal that hung up. A panic in the middle of a run left its recording
//! cut, so every binary of the project prints through [`stdoutln!`](crate::stdoutln) and
//! [`stderrln!`](crate::stderrln) instead. A reader that closed stdout early is not an error,
//! as for the Unix tools: the rest of the output is dropped and the work goes on to its end
//! (recordings are finished; the exit status is the work's). Any other failure to write stdout
//! (a full disk under `> file`) is remembered, and [`stdout_failure`] lets `main` report it
//! and exit 1, so a cut report never ends with exit 0. Failures to write stderr (messages and
//! progress only) are ignored.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Set once stdout could not be written: later output is dropped.
static STDOUT_GONE: AtomicBool = AtomicBool::new(false);
/// The first failure to write stdout that was not a closed pipe.
static STDOUT_FAILURE: Mutex<Option<String>> = Mutex::new(None);

/// Writes `args` to stdout (used by [`stdoutln!`](crate::stdoutln) and
/// [`stdout!`](crate::stdout)); never panics.
pub fn write_stdout(args: fmt::Arguments<'_>) {
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        note_stdout_error(&e);
    }
}

/// Writes `args` to stderr (used by [`stderrln!`](crate::stderrln) and
/// [`stderr!`](crate::stderr)); never panics, and a failure is ignored.
pub fn write_stderr(args: fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// Records that writing stdout failed with `e` (for writers that hold stdout themselves):
/// a closed pipe only stops further output; anything else is kept for [`stdout_failure`].
pub fn note_stdout_error(e: &std::io::Error) {
    STDOUT_GONE.store(true, Ordering::Relaxed);
    if e.kind() != std::io::ErrorKind::BrokenPipe {
        let mut failure = STDOUT_FAILURE.lock().unwrap_or_else(|p| p.into_inner());
        failure.get_or_insert_with(|| e.to_string());
    }
}

/// Why stdout could not be written, if it failed other than by its reader closing it.
pub fn stdout_failure() -> Option<String> {
    STDOUT_FAILURE.lock().unwrap_or_else(|p| p.into_inner()).clone()
}

/// `println!` that never panics (see [`crate::console`]).
#[macro_export]
macro_rules! stdoutln {
    () => { $crate::console::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::console::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` that never panics (see [`crate::console`]).
#[macro_export]
macro_rules! stdout {
    ($($arg:tt)*) => { $crate::console::write_stdout(format_args!($($arg)*)) };
}

/// `eprintln!` that never panics (see [`crate::console`]).
#[macro_export]
macro_rules! stderrln {
    () => { $crate::console::write_stderr(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::console::write_stderr(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `eprint!` that never panics (see [`crate::console`]).
#[macro_export]
macro_rules! stderr {
    ($($arg:tt)*) => { $crate::console::write_stderr(format_args!($($arg)*)) };
}

/// The exit status of a binary whose work ended with `code`: a successful one becomes 1
/// (after saying why) if its stdout could not be written whole.
pub fn exit_status(code: std::process::ExitCode) -> std::process::ExitCode {
    match stdout_failure() {
        Some(e) if code == std::process::ExitCode::SUCCESS => {
            write_stderr(format_args!("error: cannot write the output to stdout: {e}\n"));
            std::process::ExitCode::FAILURE
        }
        _ => code,
    }
}
