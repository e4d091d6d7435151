//! [`EnvConfig`]: the sections a world and the envs in it are made from. Every role that
//! steps or evaluates an env (an actor, a learner's evaluator, the distiller's rollouts, a
//! baseline) builds its [`crate::World`] from this and nothing else.

use serde::{Deserialize, Serialize};

use super::{
    BaselinesConfig, Config, ControllerResidual, FieldConfig, GridConfig, MapConfig, MotionConfig, ObservationConfig, RewardConfig,
    StepReference, TaskConfig, WorldConfig, WorldLevel, YawReference,
};

/// The world's sections of a [`Config`]: the field, its grid and map, the tasks, the motion,
/// the reward, the observation, the disturbed world, and `[baselines]` (the parallel-approach
/// rule that the `"controller"` motion references follow).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    pub field: FieldConfig,
    pub grid: GridConfig,
    pub map: MapConfig,
    pub task: TaskConfig,
    pub motion: MotionConfig,
    pub reward: RewardConfig,
    pub observation: ObservationConfig,
    pub baselines: BaselinesConfig,
    pub world: WorldConfig,
}

impl Config {
    /// The world's sections of this config.
    pub fn env(&self) -> EnvConfig {
        EnvConfig::from(self.clone())
    }
}

impl From<Config> for EnvConfig {
    fn from(c: Config) -> Self {
        Self {
            field: c.field,
            grid: c.grid,
            map: c.map,
            task: c.task,
            motion: c.motion,
            reward: c.reward,
            observation: c.observation,
            baselines: c.baselines,
            world: c.world,
        }
    }
}

impl EnvConfig {
    /// The same sections with actions that name the motion itself (`motion.yaw_reference =
    /// "heading"`, `motion.step_reference = "absolute"`). A method that decides a heading and a
    /// step length (the oracle, the bionic methods, the parallel-approach controller) is
    /// evaluated under it: relative to the controller or the advice not every length can be
    /// expressed (`"controller"` reaches only 25 km either side of the controller's step).
    pub fn with_physical_motion(&self) -> EnvConfig {
        let mut c = self.clone();
        c.motion.yaw_reference = YawReference::Heading;
        c.motion.step_reference = StepReference::Absolute;
        c.motion.controller_residual = ControllerResidual::Always;
        c
    }

    /// The same sections with `[world]` at `level` ([`WorldConfig::at_level`]).
    pub fn at_world_level(&self, level: WorldLevel) -> EnvConfig {
        EnvConfig { world: self.world.at_level(level), ..self.clone() }
    }
}
