//! The single-process training loop: the paper's serial TD3 (one env, one gradient update per
//! env step after `learning_starts` uniformly random steps). The reference the distributed
//! system must match.
//!
//! Outputs in the run directory: `config.toml`, `progress.csv` (a row every `train.log_every`
//! env steps, cleanrl's metric names), `episodes.csv` (a row per episode), `checkpoints/`.
//! Resuming (`resume = true`) continues from the newest usable checkpoint: networks,
//! optimisers, counters and RNG streams are restored; the episode in flight at the checkpoint
//! is dropped (a new one starts); without a saved replay buffer the buffer restarts empty and
//! `learning_starts` transitions are collected with the restored policy before updates resume.

use std::fs;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use geonav_common::Config;
use geonav_common::exploration;
use geonav_common::metrics::SuccessTracker;
use geonav_common::task::derive_seed;
use geonav_common::train_env::TrainEnv;
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::checkpoint::{self, TrainState, checkpoint_dir};
use crate::evaluation::{Evaluation, Evaluator};
use crate::replay::ReplayBuffer;
use crate::td3::Td3;
use crate::train_log::{EPISODE_COLUMNS, PROGRESS_COLUMNS, Window, open_csv};

/// How to run.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    pub out_dir: PathBuf,
    pub resume: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// What a finished run reports.
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    pub env_steps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub first_success_episode: Option<u64>,
    /// The episode of the first success under the learned policy (after `learning_starts`;
    /// the random warm-up is the same for every reward mode, so this is what they differ in).
    pub first_policy_success_episode: Option<u64>,
    /// Success rate over the last `train.success_window` episodes, in [0, 1].
    pub recent_success_rate: f64,
    /// Mean return of the last `train.success_window` episodes.
    pub recent_return: f64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub checkpoint: PathBuf,
    /// The best evaluation on the validation set (`best.safetensors`), if evaluated.
    pub best: Option<Evaluation>,
}

/// Trains TD3 on `env` with `config` (`[td3]`, `[train]`), writing into `opts.out_dir`.
pub fn train<E: TrainEnv>(env: &mut E, config: &Config, opts: &TrainOptions) -> anyhow::Result<TrainSummary> {
    train_with(env, config, opts, None)
}

/// [`train`], evaluating the policy on a validation set on the evaluator's schedule and
/// keeping the best one (`train.eval_every`).
pub fn train_with<E: TrainEnv>(
    env: &mut E,
    config: &Config,
    opts: &TrainOptions,
    mut evaluator: Option<&mut Evaluator>,
) -> anyhow::Result<TrainSummary> {
    let c = &config.td3;
    let t = &config.train;
    fs::create_dir_all(&opts.out_dir).with_context(|| format!("creating {}", opts.out_dir.display()))?;
    fs::write(opts.out_dir.join("config.toml"), config.to_toml())?;
    let (obs_dim, act_dim) = (env.obs_dim(), env.act_dim());
    let ckpt_dir = checkpoint_dir(&opts.out_dir);

    let mut tracker = SuccessTracker::new(t.success_window);
    let mut recent_returns = std::collections::VecDeque::with_capacity(t.success_window);
    let (mut td3, mut replay, mut explore_rng, mut env_steps, mut warmup_until);
    let mut first_policy_success = None;
    if opts.resume {
        let loaded = checkpoint::load_latest(&ckpt_dir).context("resuming")?;
        anyhow::ensure!(
            loaded.state.shape.obs_dim == obs_dim && loaded.state.shape.act_dim == act_dim,
            "checkpoint {} was trained with obs_dim {} / act_dim {}, this env has {obs_dim} / {act_dim}",
            loaded.path.display(),
            loaded.state.shape.obs_dim,
            loaded.state.shape.act_dim
        );
        tracing::info!(path = %loaded.path.display(), env_steps = loaded.state.env_steps, "resuming");
        td3 = loaded.td3;
        td3.cfg = c.clone();
        env_steps = loaded.state.env_steps;
        explore_rng = loaded.state.explore_rng;
        tracker.episodes = loaded.state.episodes;
        tracker.first_success_episode = loaded.state.first_success_episode;
        first_policy_success = loaded.state.first_policy_success_episode;
        for s in &loaded.state.recent_successes {
            tracker.record_window_only(*s);
        }
        warmup_until = env_steps;
        replay = match loaded.replay {
            Some(rb) => rb,
            None => {
                warmup_until = env_steps + c.learning_starts;
                ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, derive_seed(t.seed, 2 + env_steps))
            }
        };
    } else {
        td3 = Td3::new(c, obs_dim, act_dim, derive_seed(t.seed, 1))?;
        replay = ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, derive_seed(t.seed, 2));
        explore_rng = Pcg64Mcg::seed_from_u64(derive_seed(t.seed, 3));
        env_steps = 0;
        warmup_until = c.learning_starts;
    }
    let append = opts.resume;
    let mut progress_csv = open_csv(&opts.out_dir.join("progress.csv"), &PROGRESS_COLUMNS, append)?;
    let mut episodes_csv = open_csv(&opts.out_dir.join("episodes.csv"), &EPISODE_COLUMNS, append)?;

    let bar = if opts.progress { ProgressBar::new(t.total_timesteps) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {pos}/{len} steps {per_sec} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(env_steps);

    let mut obs = vec![0.0f32; obs_dim];
    let mut next_obs = vec![0.0f32; obs_dim];
    let mut action = vec![0.0f32; act_dim];
    env.reset(Some(derive_seed(t.seed, 1_000_000 + tracker.episodes)), &mut obs)?;
    let mut policy = td3.actor.snapshot()?;
    let (mut ep_return, mut ep_len) = (0.0f64, 0u64);
    let mut window = Window::default();
    let start = Instant::now();
    let (mut last_log_t, mut last_log_step) = (Instant::now(), env_steps);
    let mut last_checkpoint = None;

    while env_steps < t.total_timesteps {
        if env_steps < c.learning_starts {
            exploration::random_action(&mut action, &mut explore_rng);
        } else {
            policy.act_into(&obs, &mut action);
            exploration::add_noise(&mut action, c.exploration_noise, &mut explore_rng);
        }
        let s = env.step(&action, &mut next_obs);
        replay.push(&obs, &action, s.reward, &next_obs, s.terminated);
        ep_return += s.reward as f64;
        ep_len += 1;
        env_steps += 1;
        std::mem::swap(&mut obs, &mut next_obs);
        if s.terminated || s.truncated {
            tracker.record(s.success);
            if s.success && env_steps > c.learning_starts && first_policy_success.is_none() {
                first_policy_success = Some(tracker.episodes);
            }
            if recent_returns.len() == t.success_window {
                recent_returns.pop_front();
            }
            recent_returns.push_back(ep_return);
            window.record_return(ep_return);
            writeln!(episodes_csv, "{},{},{},{},{}", tracker.episodes, env_steps, ep_return, ep_len, s.success as u8)?;
            ep_return = 0.0;
            ep_len = 0;
            env.reset(None, &mut obs)?;
        }
        if env_steps > warmup_until && replay.len >= c.batch_size {
            for _ in 0..c.updates_per_step {
                let batch = replay.sample(c.batch_size)?;
                let u = td3.update(&batch)?;
                window.record_update(&u);
                if u.actor_loss.is_some() {
                    policy = td3.actor.snapshot()?;
                }
            }
        }
        if let Some(ev) = evaluator.as_deref_mut().filter(|ev| ev.due(env_steps - 1, env_steps)) {
            window.record_eval(ev.evaluate(env_steps, &td3.actor)?);
        }
        if env_steps % t.log_every == 0 || env_steps == t.total_timesteps {
            let sps = (env_steps - last_log_step) as f64 / last_log_t.elapsed().as_secs_f64().max(1e-9);
            writeln!(progress_csv, "{}", window.row(env_steps, td3.updates, tracker.episodes, tracker.recent_rate(), sps))?;
            progress_csv.flush()?;
            episodes_csv.flush()?;
            window = Window::default();
            (last_log_t, last_log_step) = (Instant::now(), env_steps);
            bar.set_position(env_steps);
            bar.set_message(format!(
                "SR(last {}) {:.0} per mille, {} episodes",
                t.success_window,
                1000.0 * tracker.recent_rate(),
                tracker.episodes
            ));
        }
        if env_steps % t.checkpoint_every == 0 || env_steps == t.total_timesteps {
            let state = TrainState::capture(&td3, env_steps, &tracker, first_policy_success, &explore_rng, config);
            let path = checkpoint::save(&ckpt_dir, &td3, &state, t.save_replay.then_some(&replay), t.keep_checkpoints)?;
            last_checkpoint = Some(path);
        }
    }
    bar.finish_and_clear();
    let wall_s = start.elapsed().as_secs_f64();
    let summary = TrainSummary {
        env_steps,
        updates: td3.updates,
        episodes: tracker.episodes,
        first_success_episode: tracker.first_success_episode,
        first_policy_success_episode: first_policy_success,
        recent_success_rate: tracker.recent_rate(),
        recent_return: if recent_returns.is_empty() { 0.0 } else { recent_returns.iter().sum::<f64>() / recent_returns.len() as f64 },
        wall_s,
        steps_per_s: env_steps as f64 / wall_s.max(1e-9),
        checkpoint: last_checkpoint.unwrap_or_else(|| ckpt_dir.clone()),
        best: evaluator.and_then(|ev| ev.best()),
    };
    fs::write(opts.out_dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    Ok(summary)
}
