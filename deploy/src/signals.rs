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
