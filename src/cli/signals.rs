//! Stop requests by signal: SIGINT (Ctrl-C), SIGTERM (Slurm's time limit, `scancel`, `kill`)
//! and SIGHUP set one flag that pouring, settling and impacts poll between steps; the work then
//! stops, its recording is finished, and the process exits with 128 + the signal's number.
//! A second SIGINT a second or more after the first ends the process at once (for a user who
//! will not wait); one sooner is the same request.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};

use std::time::{Duration, Instant};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Set by the first stop signal.
static STOP: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));
/// The number of the last stop signal received (0: none).
static SIGNAL: LazyLock<Arc<AtomicUsize>> = LazyLock::new(|| Arc::new(AtomicUsize::new(0)));

/// A second SIGINT this soon after the first is taken as the same request (coreutils
/// `timeout -s INT` signals the child and then its whole group, microseconds apart).
const SECOND_SIGINT_GRACE: Duration = Duration::from_secs(1);

/// Installs the handlers: the flags, and a thread that ends the process at a second SIGINT
/// that comes at least [`SECOND_SIGINT_GRACE`] after the first.
pub fn install() -> std::io::Result<()> {
    for signal in [SIGINT, SIGTERM, SIGHUP] {
        // The signal's number first: whoever sees the stop flag can name the signal.
        signal_hook::flag::register_usize(signal, Arc::clone(&SIGNAL), signal as usize)?;
        signal_hook::flag::register(signal, Arc::clone(&STOP))?;
    }
    let mut interrupts = Signals::new([SIGINT])?;
    std::thread::Builder::new().name("plunge-signals".into()).spawn(move || {
        let mut first: Option<Instant> = None;
        for _ in interrupts.forever() {
            match first {
                None => first = Some(Instant::now()),
                Some(at) if at.elapsed() >= SECOND_SIGINT_GRACE => {
                    plunge_format::stderrln!(
                        "second SIGINT: stopping at once; an unfinished recording stays beside its destination as NAME.<pid>-<k>.partial \
                         (plunge-slice --recover NAME.<pid>-<k>.partial -o NAME, or plunge resume --allow-unfinished)"
                    );
                    std::process::exit(128 + SIGINT);
                }
                Some(_) => {}
            }
        }
    })?;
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
