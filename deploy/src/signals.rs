//! SIGTERM and SIGINT become a flag the role loops poll: they stop cleanly (a learner writes
//! its checkpoint) instead of dying mid-write.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// A flag raised by SIGTERM or SIGINT.
pub fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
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
