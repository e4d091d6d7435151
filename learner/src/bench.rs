//! Benchmarks of the learner: TD3 updates per second with the paper's sizes, and TD3 learning
//! Pendulum-v1 (the independent check that it learns).

use std::path::Path;
use std::time::Instant;

use geonav_common::config::{Config, Td3Config};
use geonav_common::runtime::count_denormals;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::checkpoint::{self, Loaded};
use crate::pendulum::Pendulum;
use crate::replay::ReplayBuffer;
use crate::td3::{Profile, Td3};
use crate::train::{TrainOptions, train};
use geonav_common::train_env::TrainEnv;

/// `geonav bench td3`'s result.
#[derive(Clone, Debug, Serialize)]
pub struct Td3Bench {
    pub updates_per_s: f64,
    pub threads: usize,
    pub updates: u64,
    pub gflop_per_update: f64,
    pub gflop_per_s: f64,
    /// `fresh` (random networks, random buffer) or the checkpoint the state came from.
    pub state: String,
    /// Updates the networks had seen before the timed ones.
    pub start_updates: u64,
    /// Whether this thread flushed denormal floats (`train.flush_denormals`).
    pub flush_denormals: bool,
    /// Share of denormal floats in the optimisers' moments before and after the timed updates.
    pub denormals_before: Denormals,
    pub denormals_after: Denormals,
    /// Share of the wall time in each phase.
    pub profile: Profile,
}

/// Shares of denormal floats in Adam's moments (first and second, all parameters).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Denormals {
    pub critic_adam: f64,
    pub actor_adam: f64,
    pub critic_adam_count: u64,
    pub actor_adam_count: u64,
}

impl Denormals {
    pub fn of(td3: &Td3) -> Self {
        let count = |a: &geonav_common::nn::adam::Adam| count_denormals(a.m.iter().chain(&a.v).map(|v| v.as_slice()));
        let ((c, cn), (a, an)) = (count(&td3.critic_opt), count(&td3.actor_opt));
        let share = |d: u64, n: u64| if n == 0 { 0.0 } else { d as f64 / n as f64 };
        Self { critic_adam: share(c, cn), actor_adam: share(a, an), critic_adam_count: c, actor_adam_count: a }
    }
}

/// Where `geonav bench td3` starts from.
pub enum BenchState<'a> {
    /// Fresh networks and a buffer of 50,000 random transitions with the paper's sizes (obs 8,
    /// act 2, batch 256, 400-300).
    Fresh(&'a Td3Config),
    /// A learner's checkpoint (a file, a run directory or its `checkpoints/`): its networks,
    /// optimiser moments and, when saved, its replay buffer (else random transitions).
    Checkpoint(&'a Path),
}

/// Times `updates` TD3 updates (after 20 untimed ones) from `state`.
pub fn bench_td3(state: BenchState<'_>, updates: u64) -> crate::error::Result<Td3Bench> {
    let (mut td3, replay, label) = match state {
        BenchState::Fresh(cfg) => (Td3::new(cfg, 8, 2, 7)?, None, "fresh".to_string()),
        BenchState::Checkpoint(path) => {
            let loaded = load_any(path)?;
            (loaded.td3, loaded.replay, loaded.path.display().to_string())
        }
    };
    let cfg = td3.cfg.clone();
    let mut rb = match replay {
        Some(rb) if rb.len >= cfg.batch_size => rb,
        _ => random_replay(td3.shape.obs_dim, td3.shape.act_dim, cfg.buffer_size),
    };
    let start_updates = td3.updates;
    let denormals_before = Denormals::of(&td3);
    for _ in 0..20 {
        td3.update(&rb.sample(cfg.batch_size)?)?;
    }
    td3.profile = Profile::default();
    let start = Instant::now();
    for _ in 0..updates {
        td3.update(&rb.sample(cfg.batch_size)?)?;
    }
    let secs = start.elapsed().as_secs_f64();
    let p = td3.profile;
    let share = |x: f64| x / secs;
    let gflop = td3.flops_per_update() / 1e9;
    Ok(Td3Bench {
        updates_per_s: updates as f64 / secs,
        threads: geonav_common::runtime::compute_threads(),
        updates,
        gflop_per_update: gflop,
        gflop_per_s: gflop * updates as f64 / secs,
        state: label,
        start_updates,
        flush_denormals: geonav_common::runtime::denormals_flushed(),
        denormals_before,
        denormals_after: Denormals::of(&td3),
        profile: Profile {
            target_s: share(p.target_s),
            critic_forward_backward_s: share(p.critic_forward_backward_s),
            critic_adam_s: share(p.critic_adam_s),
            actor_forward_backward_s: share(p.actor_forward_backward_s),
            actor_adam_s: share(p.actor_adam_s),
            polyak_s: share(p.polyak_s),
        },
    })
}

/// A checkpoint from a file, a run directory or a checkpoint directory (the newest usable one).
fn load_any(path: &Path) -> crate::error::Result<Loaded> {
    if path.is_file() {
        return Ok(checkpoint::load(path)?);
    }
    let dir = checkpoint::checkpoint_dir(path);
    Ok(checkpoint::load_latest(if dir.is_dir() { &dir } else { path })?)
}

/// A full buffer of uniformly random transitions.
fn random_replay(obs_dim: usize, act_dim: usize, size: usize) -> ReplayBuffer {
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let mut rb = ReplayBuffer::new(obs_dim, act_dim, size, 6);
    for _ in 0..size {
        let o: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let n: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        rb.push(&o, &a, rng.random_range(-1.0..1.0), &n, rng.random_range(0.0..1.0) < 0.01);
    }
    rb
}

/// `geonav bench pendulum`'s result.
#[derive(Clone, Debug, Serialize)]
pub struct PendulumBench {
    pub mean_return: f64,
    pub eval_returns: Vec<f64>,
    pub steps: u64,
    pub train_s: f64,
}

/// The hyperparameters RL Baselines3 Zoo uses for TD3 on Pendulum-v1 (lr 1e-3, gamma 0.98,
/// 10,000 random steps, N(0, 0.1) exploration, 400-300), scaled to `steps`.
pub fn pendulum_config(steps: u64, seed: u64) -> Config {
    let mut c = Config {
        td3: Td3Config {
            learning_rate: 1e-3,
            gamma: 0.98,
            buffer_size: 200_000,
            learning_starts: (steps / 2).min(10_000),
            ..Td3Config::default()
        },
        ..Config::default()
    };
    c.train.total_timesteps = steps;
    c.train.seed = seed;
    c.train.log_every = 1_000;
    c.train.checkpoint_every = steps.max(1);
    c.train.keep_checkpoints = 1;
    c
}

/// Trains TD3 on Pendulum for `steps` and returns the mean return of 10 deterministic episodes.
pub fn bench_pendulum(steps: u64, seed: u64, out_dir: &std::path::Path, progress: bool) -> crate::error::Result<PendulumBench> {
    let config = pendulum_config(steps, seed);
    let mut env = Pendulum::new(seed);
    let start = Instant::now();
    train(&mut env, &config.teacher(None), &TrainOptions { out_dir: out_dir.to_path_buf(), resume: false, progress })?;
    let train_s = start.elapsed().as_secs_f64();
    let (net, _) = geonav_common::nn::network_file::load_policy(out_dir)?;
    let mut policy = net.snapshot()?;
    let mut eval = Pendulum::new(seed + 1000);
    let mut obs = [0.0f32; 3];
    let mut action = [0.0f32; 1];
    let mut returns = Vec::new();
    for k in 0..10 {
        eval.reset(Some(seed + 1000 + k), &mut obs)?;
        let mut ret = 0.0;
        loop {
            policy.act_into(&obs, &mut action);
            let s = eval.step(&action, &mut obs);
            ret += s.reward as f64;
            if s.truncated || s.terminated {
                break;
            }
        }
        returns.push(ret);
    }
    Ok(PendulumBench { mean_return: returns.iter().sum::<f64>() / returns.len() as f64, eval_returns: returns, steps, train_s })
}
