//! What the training loop needs from an environment, without allocation per step, implemented
//! for the navigation env and for Pendulum-v1.

use crate::env::NavEnv;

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

/// The navigation env as the training loop sees it: optionally ending episodes early, as
/// failures, when the vehicle is lost (`train.lost_f`).
pub struct NavTrainEnv {
    pub env: NavEnv,
    /// End the episode once F exceeds this (`None`: never).
    pub lost_f: Option<f64>,
    /// Reward of a lost episode's last step.
    pub lost_reward: f32,
}

impl NavTrainEnv {
    pub fn new(env: NavEnv, config: &crate::Config) -> Self {
        let lost_f = (config.train.lost_f > 0.0).then_some(config.train.lost_f);
        Self { env, lost_f, lost_reward: config.reward.out_of_map_reward as f32 }
    }
}

impl TrainEnv for NavTrainEnv {
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> anyhow::Result<()> {
        TrainEnv::reset(&mut self.env, seed, obs)
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> EnvStep {
        let mut s = TrainEnv::step(&mut self.env, action, obs);
        if !s.terminated && self.lost_f.is_some_and(|limit| self.env.state().f > limit) {
            s = EnvStep { reward: self.lost_reward, terminated: true, truncated: false, success: false };
        }
        s
    }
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
