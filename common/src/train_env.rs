//! What the training loop needs from an environment, without allocation per step, implemented
//! for the navigation env and for Pendulum-v1; a teacher's training env, whose episodes may
//! come from several regions in turn (`train.task_regions`) and several world levels
//! (`train.world_levels`).

use crate::config::TrainConfig;
use crate::env::NavEnv;
use crate::seed_streams::SeedStreams;
use crate::task::TaskError;
use crate::world::{World, WorldError};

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
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), TaskError>;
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
    /// `env`, ending episodes once F exceeds `train.lost_f` (0: never) with the out-of-map
    /// reward.
    pub fn new(env: NavEnv, train: &TrainConfig) -> Self {
        let lost_f = (train.lost_f > 0.0).then_some(train.lost_f);
        let lost_reward = env.spec().reward.out_of_map_reward as f32;
        Self { env, lost_f, lost_reward }
    }
}

impl TrainEnv for NavTrainEnv {
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), TaskError> {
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

/// A teacher's training env: one env per region of `train.task_regions` (or of its own region
/// alone) and per level of `train.world_levels` (or the config's world alone), each episode
/// from the next in turn.
pub struct TeacherEnv {
    envs: Vec<NavTrainEnv>,
    current: usize,
}

impl TeacherEnv {
    /// The env of teacher `region` seeded by `seed`: with `train.task_regions` empty, the
    /// region's env with `seed` itself; otherwise one env per listed region, each seeded from
    /// `seed` by a stream named after the region (so the order of the list does not change
    /// any region's tasks).
    pub fn new(world: &World, train: &TrainConfig, region: &str, seed: u64) -> Result<Self, WorldError> {
        let regions = &train.task_regions;
        let one_world = |w: &World, seed: u64| -> Result<Vec<NavTrainEnv>, WorldError> {
            if regions.is_empty() {
                Ok(vec![NavTrainEnv::new(w.env(region, seed)?, train)])
            } else {
                let streams = SeedStreams::new(seed);
                regions.iter().map(|r| Ok(NavTrainEnv::new(w.env(r, streams.named(&format!("task-region-{r}")))?, train))).collect()
            }
        };
        let levels = world.training_worlds(&train.world_levels)?;
        let envs = if levels.is_empty() {
            one_world(world, seed)?
        } else {
            // One env per (level, region), each level's from a stream named after it.
            let streams = SeedStreams::new(seed);
            let mut envs = Vec::new();
            for (w, level) in levels.iter().zip(&train.world_levels) {
                envs.extend(one_world(w, streams.named(&format!("world-level-{}", level.name())))?);
            }
            envs
        };
        // The first reset moves to the first region.
        Ok(Self { current: envs.len() - 1, envs })
    }

    /// The region index of the episode in progress.
    pub fn current(&self) -> usize {
        self.current
    }

    /// The navigation env of the episode in progress.
    pub fn nav_env(&self) -> &NavEnv {
        &self.envs[self.current].env
    }
}

impl TrainEnv for TeacherEnv {
    fn obs_dim(&self) -> usize {
        self.envs[0].obs_dim()
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), TaskError> {
        self.current = (self.current + 1) % self.envs.len();
        self.envs[self.current].reset(seed, obs)
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> EnvStep {
        self.envs[self.current].step(action, obs)
    }
}

impl TrainEnv for NavEnv {
    fn obs_dim(&self) -> usize {
        NavEnv::obs_dim(self)
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), TaskError> {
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
