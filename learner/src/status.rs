//! A learner's live status, `status.json` in its output directory, rewritten atomically every
//! `system.status_every_ms`: what the supervisor's progress display shows.

use std::path::Path;

use geonav_common::error_context::Context;
use serde::{Deserialize, Serialize};

/// One learner's status.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LearnerStatus {
    pub region: String,
    pub env_steps: u64,
    pub total_timesteps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub env_steps_per_s: f64,
    pub updates_per_s: f64,
    /// Success rate over the last `train.success_window` episodes, in [0, 1].
    pub recent_success_rate: f64,
    /// Mean policy lag (updates between the weights an actor used and the learner's), over the
    /// last status interval.
    pub policy_lag: f64,
    pub actors_alive: usize,
    /// Fresh experience batches taken in by this learner process (since its last start).
    #[serde(default)]
    pub batches: u64,
    pub duplicates: u64,
    pub gaps: u64,
    pub rejected: u64,
    pub done: bool,
}

impl LearnerStatus {
    pub fn write(&self, dir: &Path) -> crate::error::Result<()> {
        let json = serde_json::to_string_pretty(self).context_of(|| "the learner status".into())?;
        geonav_common::atomic_file::write_atomic(&dir.join("status.json"), &[json.as_bytes()])
            .context_of(|| format!("writing {}/status.json", dir.display()))?;
        Ok(())
    }

    /// The status in `dir`, if one has been written and is readable.
    pub fn read(dir: &Path) -> Option<Self> {
        serde_json::from_slice(&std::fs::read(dir.join("status.json")).ok()?).ok()
    }
}
