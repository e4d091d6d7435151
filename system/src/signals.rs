//! SIGTERM and SIGINT become the process's shutdown signal (for the roles) or a flag (for the
//! supervisor's loop): what they run stops cleanly (a learner writes its checkpoint) instead of
//! dying mid-write.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use geonav_common::shutdown::Shutdown;
use signal_hook::consts::{SIGINT, SIGTERM};

/// The process's shutdown signal, requested by the first SIGTERM or SIGINT (a thread waits for
/// them). Every role of the process is handed a clone.
pub fn shutdown_on_signals() -> anyhow::Result<Shutdown> {
    let shutdown = Shutdown::new();
    let mut signals = signal_hook::iterator::Signals::new([SIGTERM, SIGINT])?;
    let requester = shutdown.clone();
    std::thread::Builder::new().name("signals".into()).spawn(move || {
        if signals.forever().next().is_some() {
            requester.request();
        }
    })?;
    Ok(shutdown)
}

/// A flag raised by SIGTERM or SIGINT.
pub fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGTERM, SIGINT] {
        signal_hook::flag::register(sig, Arc::clone(&flag))?;
    }
    Ok(flag)
}

/// The exit code of a role (learner, actor, distiller) that a signal stopped before its work
/// was done. Its supervisor restarts it like a crash unless the supervisor is stopping too: a
/// stray SIGTERM to one process must not pass for its end.
pub const EXIT_INTERRUPTED: u8 = 3;

/// A role stopped by SIGTERM or SIGINT before its work was done (it exits with
/// [`EXIT_INTERRUPTED`]).
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted: {}", self.0)
    }
}

impl std::error::Error for Interrupted {}
