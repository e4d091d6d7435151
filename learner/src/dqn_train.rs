//! DQN's training loop, Stable-Baselines3's order of events: uniformly random actions for the
//! first `dqn.learning_starts` steps, then epsilon-greedy with SB3's linear schedule; every
//! `dqn.train_freq` env steps after the start, `dqn.gradient_steps` updates on minibatches of
//! the replay buffer; every `dqn.target_update_interval` env steps the target network becomes
//! a copy of the network. Time-limit truncations keep the bootstrap (SB3's
//! `handle_timeout_termination`).
//!
//! It writes `episodes.csv` (one row per episode), `progress.csv` (and its TensorBoard twin)
//! every 1,000 env steps, and `dqn.safetensors` (the trained network) and
//! `dqn_untrained.safetensors` (the same seed's network before any update) into its output
//! directory. A run is short (10k steps in the paper, seconds here), so it has no resume.

use std::collections::VecDeque;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use geonav_common::config::DqnConfig;
use geonav_common::error_context::Context;
use geonav_common::seed_streams::SeedStreams;
use geonav_common::task::TaskError;
use geonav_common::train_env::{EnvStep, TeacherEnv, TrainEnv};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::dqn::{Dqn, DqnUpdate, epsilon};
use crate::dqn_policy;
use crate::error::LearnerError;
use crate::replay::ReplayBuffer;
use crate::train_log::{ProgressLog, open_csv};

/// An environment with `actions()` discrete actions.
pub trait DiscreteEnv {
    fn obs_dim(&self) -> usize;
    fn actions(&self) -> usize;
    /// Starts an episode and writes its first observation.
    fn reset(&mut self, obs: &mut [f32]) -> Result<(), TaskError>;
    /// Takes action `action` (below `actions()`) and writes the next observation.
    fn step(&mut self, action: usize, obs: &mut [f32]) -> EnvStep;
}

/// A teacher's navigation env with `[dqn]`'s action table: action `i` is its turn (a fraction
/// of the yaw limit) and step length, as the env's continuous action.
pub struct DiscreteNav {
    pub env: TeacherEnv,
    table: Vec<(f64, f64)>,
    action: Vec<f32>,
}

impl DiscreteNav {
    pub fn new(env: TeacherEnv, cfg: &DqnConfig) -> Self {
        Self { env, table: (0..cfg.actions()).filter_map(|i| cfg.action(i)).collect(), action: vec![0.0; 2] }
    }
}

impl DiscreteEnv for DiscreteNav {
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn actions(&self) -> usize {
        self.table.len()
    }

    fn reset(&mut self, obs: &mut [f32]) -> Result<(), TaskError> {
        TrainEnv::reset(&mut self.env, None, obs)
    }

    fn step(&mut self, action: usize, obs: &mut [f32]) -> EnvStep {
        let (turn, step_km) = self.table[action];
        let nav = self.env.nav_env();
        self.action.copy_from_slice(&nav.action_for(turn * nav.spec().max_yaw, step_km));
        TrainEnv::step(&mut self.env, &self.action, obs)
    }
}

/// What a DQN run did.
#[derive(Clone, Debug, Serialize)]
pub struct DqnSummary {
    pub env_steps: u64,
    pub gradient_steps: u64,
    pub target_updates: u64,
    pub episodes: u64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// The first episode (0-based) that reached the goal.
    pub first_success_episode: Option<u64>,
    /// Successes among the last 100 episodes, as a fraction.
    pub recent_success_rate: f64,
    pub mean_recent_return: f64,
}

/// The columns of a DQN run's `progress.csv` (cleanrl's `dqn.py` names).
pub const DQN_PROGRESS_COLUMNS: [&str; 8] = [
    "global_step",
    "updates",
    "episodes",
    "charts/episodic_return",
    "charts/success_rate",
    "losses/td_loss",
    "losses/q_values",
    "charts/epsilon",
];

/// Episodes averaged in the summary and in `progress.csv`.
const RECENT: usize = 100;

/// The episodes of a run: the one under way, the last [`RECENT`], and `episodes.csv`.
struct EpisodeLog {
    csv: std::fs::File,
    path: PathBuf,
    count: u64,
    episode_return: f64,
    length: u64,
    first_success: Option<u64>,
    recent: VecDeque<(f64, bool)>,
}

impl EpisodeLog {
    fn open(dir: &Path) -> crate::error::Result<Self> {
        let path = dir.join("episodes.csv");
        let csv = open_csv(&path, &["episode", "env_step", "return", "length", "success"], None)?;
        Ok(Self { csv, path, count: 0, episode_return: 0.0, length: 0, first_success: None, recent: VecDeque::with_capacity(RECENT) })
    }

    fn step(&mut self, reward: f32) {
        self.episode_return += reward as f64;
        self.length += 1;
    }

    /// The episode under way ended at `env_step`.
    fn end(&mut self, env_step: u64, success: bool) -> crate::error::Result<()> {
        writeln!(self.csv, "{},{env_step},{},{},{}", self.count, self.episode_return, self.length, success as u8)
            .context_of(|| format!("writing {}", self.path.display()))?;
        if success && self.first_success.is_none() {
            self.first_success = Some(self.count);
        }
        if self.recent.len() == RECENT {
            self.recent.pop_front();
        }
        self.recent.push_back((self.episode_return, success));
        (self.count, self.episode_return, self.length) = (self.count + 1, 0.0, 0);
        Ok(())
    }

    /// The mean return and the success rate of the last episodes.
    fn means(&self) -> (f64, f64) {
        if self.recent.is_empty() {
            return (0.0, 0.0);
        }
        let n = self.recent.len() as f64;
        (self.recent.iter().map(|r| r.0).sum::<f64>() / n, self.recent.iter().filter(|r| r.1).count() as f64 / n)
    }

    fn flush(&mut self) -> crate::error::Result<()> {
        Ok(self.csv.flush().context_of(|| format!("writing {}", self.path.display()))?)
    }
}

/// Trains DQN on `env` with `cfg` from `seed` (its network, replay and exploration streams),
/// writing into `out_dir`. Returns the agent and the run's summary.
pub fn train_dqn<E: DiscreteEnv>(
    env: &mut E,
    cfg: &DqnConfig,
    seed: u64,
    out_dir: &Path,
    tensorboard: bool,
) -> crate::error::Result<(Dqn, DqnSummary)> {
    std::fs::create_dir_all(out_dir).context_of(|| format!("creating {}", out_dir.display()))?;
    let streams = SeedStreams::new(seed);
    let mut dqn = Dqn::new(env.obs_dim(), cfg, &mut Pcg64Mcg::seed_from_u64(streams.network_init()))?;
    if dqn.q.actions() != env.actions() {
        return Err(LearnerError::Mismatch(format!("the env has {} actions, the network {}", env.actions(), dqn.q.actions())));
    }
    dqn_policy::save(&out_dir.join("dqn_untrained.safetensors"), &dqn.q, cfg)?;
    let mut replay = ReplayBuffer::new(env.obs_dim(), 1, cfg.buffer_size, streams.replay(0));
    let mut rng = Pcg64Mcg::seed_from_u64(streams.exploration());
    let mut episodes = EpisodeLog::open(out_dir)?;
    let mut progress = ProgressLog::open(out_dir, &DQN_PROGRESS_COLUMNS, None, tensorboard)?;
    let (mut obs, mut next_obs) = (vec![0.0f32; env.obs_dim()], vec![0.0f32; env.obs_dim()]);
    env.reset(&mut obs)?;
    let start = Instant::now();
    let (mut gradient_steps, mut target_updates, mut last_update) = (0u64, 0u64, DqnUpdate::default());
    for step in 1..=cfg.total_timesteps {
        let action = if step <= cfg.learning_starts || rng.random::<f64>() < epsilon(cfg, step - 1) {
            rng.random_range(0..env.actions())
        } else {
            dqn.q.greedy(&obs)?
        };
        let outcome = env.step(action, &mut next_obs);
        replay.push(&obs, &[action as f32], outcome.reward, &next_obs, outcome.terminated);
        episodes.step(outcome.reward);
        if outcome.terminated || outcome.truncated {
            episodes.end(step, outcome.success)?;
            env.reset(&mut obs)?;
        } else {
            std::mem::swap(&mut obs, &mut next_obs);
        }
        if step > cfg.learning_starts && step % cfg.train_freq == 0 && replay.len >= cfg.batch_size {
            for _ in 0..cfg.gradient_steps {
                last_update = dqn.update(&replay.sample(cfg.batch_size)?)?;
                gradient_steps += 1;
            }
        }
        if step % cfg.target_update_interval == 0 {
            dqn.sync_target()?;
            target_updates += 1;
        }
        if step % 1000 == 0 || step == cfg.total_timesteps {
            let (mean_return, success_rate) = episodes.means();
            let (loss, q, eps) = (last_update.td_loss, last_update.q_mean, epsilon(cfg, step));
            progress.write_row(&format!("{step},{gradient_steps},{},{mean_return},{success_rate},{loss},{q},{eps}", episodes.count))?;
        }
    }
    episodes.flush()?;
    dqn_policy::save(&out_dir.join("dqn.safetensors"), &dqn.q, cfg)?;
    let wall_s = start.elapsed().as_secs_f64();
    let (mean_recent_return, recent_success_rate) = episodes.means();
    let summary = DqnSummary {
        env_steps: cfg.total_timesteps,
        gradient_steps,
        target_updates,
        episodes: episodes.count,
        wall_s,
        steps_per_s: cfg.total_timesteps as f64 / wall_s.max(1e-9),
        first_success_episode: episodes.first_success,
        recent_success_rate,
        mean_recent_return,
    };
    Ok((dqn, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A corridor of `len` cells: start in the middle, action 1 steps right, action 0 left;
    /// the right end pays 1 and ends the episode, the left end ends it with nothing; 30 steps
    /// at most. The observation is the position, one-hot.
    struct Corridor {
        len: usize,
        at: usize,
        steps: u32,
    }

    impl DiscreteEnv for Corridor {
        fn obs_dim(&self) -> usize {
            self.len
        }
        fn actions(&self) -> usize {
            2
        }
        fn reset(&mut self, obs: &mut [f32]) -> Result<(), TaskError> {
            (self.at, self.steps) = (self.len / 2, 0);
            obs.fill(0.0);
            obs[self.at] = 1.0;
            Ok(())
        }
        fn step(&mut self, action: usize, obs: &mut [f32]) -> EnvStep {
            self.at = if action == 1 { self.at + 1 } else { self.at - 1 };
            self.steps += 1;
            obs.fill(0.0);
            obs[self.at] = 1.0;
            let success = self.at == self.len - 1;
            let terminated = success || self.at == 0;
            EnvStep { reward: success as u8 as f32, terminated, truncated: !terminated && self.steps >= 30, success }
        }
    }

    #[test]
    fn dqn_learns_to_walk_to_the_rewarding_end_of_a_corridor() {
        for double in [false, true] {
            let cfg = DqnConfig {
                total_timesteps: 3000,
                learning_starts: 200,
                train_freq: 1,
                gamma: 0.9,
                target_update_interval: 250,
                exploration_fraction: 0.3,
                learning_rate: 1e-3,
                turns: vec![-1.0, 1.0],
                steps_km: vec![1.0],
                hidden: [32, 32],
                double,
                ..DqnConfig::default()
            };
            let dir = tempfile::tempdir().unwrap();
            let mut env = Corridor { len: 9, at: 4, steps: 0 };
            let (dqn, summary) = train_dqn(&mut env, &cfg, 5, dir.path(), false).unwrap();
            assert_eq!(summary.env_steps, 3000);
            assert!(summary.gradient_steps == 2800 && summary.target_updates == 12, "{summary:?}");
            // Greedy, from the start: straight to the right end.
            let mut obs = vec![0.0; 9];
            env.reset(&mut obs).unwrap();
            let mut outcome = None;
            for _ in 0..30 {
                let s = env.step(dqn.q.greedy(&obs).unwrap(), &mut obs);
                if s.terminated || s.truncated {
                    outcome = Some(s);
                    break;
                }
            }
            let steps = env.steps;
            assert!(outcome.is_some_and(|s| s.success) && steps == 4, "double {double}: {outcome:?} after {steps} steps");
            assert!(dir.path().join("dqn.safetensors").exists() && dir.path().join("episodes.csv").exists());
        }
    }
}
