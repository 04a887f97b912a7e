//! Stop requests by signal: SIGINT (Ctrl-C), SIGTERM (Slurm's time limit, `scancel`, `kill`)
//! and SIGHUP set one flag that pouring, settling and impacts poll between steps; the work then
//! stops, its recording is finished, and the process exits with 128 + the signal's number.
//! A second SIGINT ends the process at once (for a user who will not wait).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

/// Set by the first stop signal.
static STOP: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));
/// The number of the last stop signal received (0: none).
static SIGNAL: LazyLock<Arc<AtomicUsize>> = LazyLock::new(|| Arc::new(AtomicUsize::new(0)));

/// Set by the first SIGINT: a second one ends the process at once.
static INTERRUPTED_ONCE: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));

/// Installs the handlers.
pub fn install() -> std::io::Result<()> {
    // Registered before the flag it reads, so it sees the flag as the previous SIGINT left it.
    signal_hook::flag::register_conditional_shutdown(SIGINT, 128 + SIGINT, Arc::clone(&INTERRUPTED_ONCE))?;
    signal_hook::flag::register(SIGINT, Arc::clone(&INTERRUPTED_ONCE))?;
    for signal in [SIGINT, SIGTERM, SIGHUP] {
        // The signal's number first: whoever sees the stop flag can name the signal.
        signal_hook::flag::register_usize(signal, Arc::clone(&SIGNAL), signal as usize)?;
        signal_hook::flag::register(signal, Arc::clone(&STOP))?;
    }
    Ok(())
}

/// The flag that work polls: set once a stop signal has arrived.
pub fn stop_flag() -> &'static AtomicBool {
    &STOP
}

/// Whether a stop signal has arrived.
pub fn stopped() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// The name of the stop signal received, for messages ("SIGTERM"); "a signal" if none.
pub fn name() -> &'static str {
    match SIGNAL.load(Ordering::Relaxed) as i32 {
        SIGINT => "SIGINT (Ctrl-C)",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a stop signal",
    }
}

/// The exit status of a process stopped by a signal: 128 + its number (130 for SIGINT, 143 for
/// SIGTERM), as a shell reports a process the signal killed; `None` when none arrived.
pub fn exit_status() -> Option<u8> {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => None,
        s => u8::try_from(128 + s).ok(),
    }
}
