//! Where a training run starts: fresh, or from the newest usable checkpoint of its run
//! directory. One path for `geonav train` and the distributed learner.
//!
//! A resumed run gets back its networks, optimisers, counters, success window and RNG
//! streams. Without a saved replay buffer the buffer restarts empty, and `learning_starts`
//! transitions are collected with the restored policy before updates resume.

use std::path::Path;

use geonav_common::config::TeacherConfig;
use geonav_common::metrics::SuccessTracker;
use geonav_common::seed_streams::SeedStreams;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::checkpoint;
use crate::error::LearnerError;
use crate::replay::ReplayBuffer;
use crate::td3::Td3;

/// The state a training loop starts from.
pub struct Start {
    pub td3: Td3,
    pub replay: ReplayBuffer,
    /// The exploration stream (warm-up actions and noise).
    pub explore_rng: Pcg64Mcg,
    pub tracker: SuccessTracker,
    /// The episode of the first success after the random warm-up.
    pub first_policy_success: Option<u64>,
    pub env_steps: u64,
    /// No updates before the replay holds transitions past this step: `learning_starts` when
    /// fresh or resumed with a saved replay (the run's schedule goes on), the checkpoint's step
    /// plus `learning_starts` without one.
    pub warmup_until: u64,
    /// Whether it came from a checkpoint.
    pub resumed: bool,
}

/// A fresh start, or with `resume` the newest usable checkpoint in `ckpt_dir` (an error if
/// none is usable, or if it was trained for other observation or action sizes).
pub fn start(config: &TeacherConfig, obs_dim: usize, act_dim: usize, ckpt_dir: &Path, resume: bool) -> crate::error::Result<Start> {
    let (c, t) = (&config.td3, &config.train);
    let seeds = SeedStreams::new(t.seed);
    let mut tracker = SuccessTracker::new(t.success_window);
    if !resume {
        return Ok(Start {
            td3: Td3::new(c, obs_dim, act_dim, seeds.network_init())?,
            replay: ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, seeds.replay(0)),
            explore_rng: Pcg64Mcg::seed_from_u64(seeds.exploration()),
            tracker,
            first_policy_success: None,
            env_steps: 0,
            warmup_until: c.learning_starts,
            resumed: false,
        });
    }
    let loaded = checkpoint::load_latest(ckpt_dir).map_err(LearnerError::Resume)?;
    let shape = loaded.state.shape;
    if shape.obs_dim != obs_dim || shape.act_dim != act_dim {
        return Err(LearnerError::Mismatch(format!(
            "checkpoint {} was trained with obs_dim {} / act_dim {}, this env has {obs_dim} / {act_dim}",
            loaded.path.display(),
            shape.obs_dim,
            shape.act_dim
        )));
    }
    tracing::info!(path = %loaded.path.display(), env_steps = loaded.state.env_steps, "resuming");
    let mut td3 = loaded.td3;
    td3.cfg = c.clone();
    tracker.episodes = loaded.state.episodes;
    tracker.first_success_episode = loaded.state.first_success_episode;
    for s in &loaded.state.recent_successes {
        tracker.record_window_only(*s);
    }
    let env_steps = loaded.state.env_steps;
    let (replay, warmup_until) = match loaded.replay {
        Some(replay) => (replay, c.learning_starts),
        None => (ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, seeds.replay(env_steps)), env_steps + c.learning_starts),
    };
    Ok(Start {
        td3,
        replay,
        explore_rng: loaded.state.explore_rng,
        tracker,
        first_policy_success: loaded.state.first_policy_success_episode,
        env_steps,
        warmup_until,
        resumed: true,
    })
}
