//! Benchmarks of the learner: TD3 updates per second with the paper's sizes, and TD3 learning
//! Pendulum-v1 (the independent check that it learns).

use std::time::Instant;

use geonav_common::config::{Config, Td3Config};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::pendulum::Pendulum;
use crate::replay::ReplayBuffer;
use crate::td3::{Profile, Td3};
use crate::train::{TrainOptions, train};
use crate::train_env::TrainEnv;

/// `geonav bench td3`'s result.
#[derive(Clone, Debug, Serialize)]
pub struct Td3Bench {
    pub updates_per_s: f64,
    pub threads: usize,
    pub updates: u64,
    pub gflop_per_update: f64,
    pub gflop_per_s: f64,
    /// Share of the wall time in each phase.
    pub profile: Profile,
}

/// Times `updates` TD3 updates (after a warm-up) on a buffer of 50,000 random transitions with
/// the paper's sizes (obs 8, act 2, batch 256, 400-300).
pub fn bench_td3(cfg: &Td3Config, updates: u64) -> anyhow::Result<Td3Bench> {
    let (obs_dim, act_dim) = (8, 2);
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let mut rb = ReplayBuffer::new(obs_dim, act_dim, cfg.buffer_size, 6);
    for _ in 0..cfg.buffer_size {
        let o: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let n: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        rb.push(&o, &a, rng.random_range(-1.0..1.0), &n, rng.random_range(0.0..1.0) < 0.01);
    }
    let mut td3 = Td3::new(cfg, obs_dim, act_dim, 7)?;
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
        threads: crate::runtime::compute_threads(),
        updates,
        gflop_per_update: gflop,
        gflop_per_s: gflop * updates as f64 / secs,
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
    let mut c = Config::default();
    c.td3 = Td3Config {
        learning_rate: 1e-3,
        gamma: 0.98,
        buffer_size: 200_000,
        learning_starts: (steps / 2).min(10_000),
        ..Td3Config::default()
    };
    c.train.total_timesteps = steps;
    c.train.seed = seed;
    c.train.log_every = 1_000;
    c.train.checkpoint_every = steps.max(1);
    c.train.keep_checkpoints = 1;
    c
}

/// Trains TD3 on Pendulum for `steps` and returns the mean return of 10 deterministic episodes.
pub fn bench_pendulum(steps: u64, seed: u64, out_dir: &std::path::Path, progress: bool) -> anyhow::Result<PendulumBench> {
    let config = pendulum_config(steps, seed);
    let mut env = Pendulum::new(seed);
    let start = Instant::now();
    train(&mut env, &config, &TrainOptions { out_dir: out_dir.to_path_buf(), resume: false, progress })?;
    let train_s = start.elapsed().as_secs_f64();
    let (net, _) = crate::checkpoint::load_policy(out_dir)?;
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
