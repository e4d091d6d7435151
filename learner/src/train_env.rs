//! What the training loop needs from an environment, without allocation per step, implemented
//! for the navigation env and for Pendulum-v1.

use geonav_common::env::NavEnv;

/// The outcome of one step.
#[derive(Clone, Copy, Debug)]
pub struct EnvStep {
    pub reward: f32,
    /// Ended in a way that masks the bootstrap.
    pub terminated: bool,
    /// Cut by a time limit (the bootstrap is kept).
    pub truncated: bool,
    /// The episode ended in success (navigation only).
    pub success: bool,
}

/// A continuous-control environment with actions in [-1, 1]^act_dim.
pub trait TrainEnv {
    fn obs_dim(&self) -> usize;
    fn act_dim(&self) -> usize;
    /// Starts an episode (`Some(seed)` restarts the env's random stream) and writes its first
    /// observation.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> anyhow::Result<()>;
    /// Applies `action` and writes the next observation.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> EnvStep;
}

impl TrainEnv for NavEnv {
    fn obs_dim(&self) -> usize {
        NavEnv::obs_dim(self)
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> anyhow::Result<()> {
        let o = NavEnv::reset(self, seed)?;
        obs.copy_from_slice(o.as_slice());
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> EnvStep {
        let s = NavEnv::step(self, [action[0], action[1]]);
        obs.copy_from_slice(s.obs.as_slice());
        EnvStep { reward: s.reward as f32, terminated: s.terminated, truncated: s.truncated, success: s.info.success() }
    }
}
