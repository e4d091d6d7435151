//! A Rust port of gymnasium's `Pendulum-v1` (gymnasium/envs/classic_control/pendulum.py), an
//! independent check that the learner learns: same constants, dynamics, reward, observation
//! `[cos theta, sin theta, theta_dot]`, 200-step truncation, and reset `theta ~ U(-pi, pi)`,
//! `theta_dot ~ U(-1, 1)`. Actions in [-1, 1] are scaled to torques in [-2, 2].
//! `tests/data/pendulum_gymnasium.csv` holds a trajectory produced by gymnasium itself.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use geonav_common::train_env::{EnvStep, TrainEnv};

pub const MAX_SPEED: f64 = 8.0;
pub const MAX_TORQUE: f64 = 2.0;
pub const DT: f64 = 0.05;
pub const G: f64 = 10.0;
pub const M: f64 = 1.0;
pub const L: f64 = 1.0;
pub const MAX_EPISODE_STEPS: u32 = 200;

/// The pendulum.
#[derive(Clone, Debug)]
pub struct Pendulum {
    pub theta: f64,
    pub theta_dot: f64,
    pub steps: u32,
    rng: Pcg64Mcg,
}

/// `((x + pi) mod 2 pi) - pi`, as gymnasium's `angle_normalize`.
pub fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    pub fn new(seed: u64) -> Self {
        Self { theta: 0.0, theta_dot: 0.0, steps: 0, rng: Pcg64Mcg::seed_from_u64(seed) }
    }

    /// Starts from a given state (to replay gymnasium's trajectories).
    pub fn reset_to(&mut self, theta: f64, theta_dot: f64) {
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.steps = 0;
    }

    pub fn observation(&self) -> [f32; 3] {
        [self.theta.cos() as f32, self.theta.sin() as f32, self.theta_dot as f32]
    }

    /// One step with torque `u` (clipped to ±2); returns the reward.
    pub fn step_torque(&mut self, u: f64) -> f64 {
        let u = u.clamp(-MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot * thdot + 0.001 * u * u;
        let new_thdot = (thdot + (3.0 * G / (2.0 * L) * th.sin() + 3.0 / (M * L * L) * u) * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.steps += 1;
        -cost
    }
}

impl TrainEnv for Pendulum {
    fn obs_dim(&self) -> usize {
        3
    }

    fn act_dim(&self) -> usize {
        1
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), geonav_common::task::TaskError> {
        if let Some(seed) = seed {
            self.rng = Pcg64Mcg::seed_from_u64(seed);
        }
        let theta = self.rng.random_range(-PI..PI);
        let theta_dot = self.rng.random_range(-1.0..1.0);
        self.reset_to(theta, theta_dot);
        obs.copy_from_slice(&self.observation());
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> EnvStep {
        let u = action[0].clamp(-1.0, 1.0) as f64 * MAX_TORQUE;
        let reward = self.step_torque(u);
        obs.copy_from_slice(&self.observation());
        EnvStep { reward: reward as f32, terminated: false, truncated: self.steps >= MAX_EPISODE_STEPS, success: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Replays a trajectory recorded from gymnasium 1.x `Pendulum-v1` (tools/make_pendulum_vectors.py):
    /// the initial state from `reset(seed=0)`, then known torques; observations and rewards must
    /// agree to float precision.
    #[test]
    fn matches_gymnasium() {
        let text = include_str!("../tests/data/pendulum_gymnasium.csv");
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
        let mut p = Pendulum::new(0);
        p.reset_to(header[0], header[1]);
        let mut rows = 0;
        for line in lines {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            let (u, reward, obs) = (v[0], v[1], &v[2..5]);
            let r = p.step_torque(u);
            assert!((r - reward).abs() < 1e-5, "step {rows}: reward {r} vs {reward}");
            for (a, b) in p.observation().iter().zip(obs) {
                assert!((*a as f64 - b).abs() < 1e-5, "step {rows}: obs {:?} vs {obs:?}", p.observation());
            }
            rows += 1;
        }
        assert_eq!(rows, 200);
    }

    #[test]
    fn truncates_at_200_steps() {
        let mut p = Pendulum::new(1);
        let mut obs = [0.0; 3];
        p.reset(Some(1), &mut obs).unwrap();
        for k in 1..=200 {
            let s = p.step(&[0.3], &mut obs);
            assert_eq!(s.truncated, k == 200);
            assert!(!s.terminated);
        }
    }
}
