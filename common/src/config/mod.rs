//! The configuration file: one TOML document with a section per concern, every key documented,
//! defaults that reproduce the paper's setting. Unknown keys are errors.
//!
//! Loading goes layers (a preset, a file) -> `--set key=value` overrides -> typed [`Config`] ->
//! [`Config::validate`].
//!
//! # Layout
//! - this file: [`Config`], the whole document, and [`ConfigError`];
//! - a file per section: [`td3`], [`train`], [`map`] (`[field]`, `[grid]`, `[map]`, `[task]`),
//!   [`motion`], [`reward`], [`observation`], [`system`] (`[system]`, `[transport]`,
//!   `[report]`), [`baselines`], [`distill`], [`dqn`], [`world`];
//! - [`env`]: [`EnvConfig`], the world's sections, what every env is made from;
//! - [`roles`]: [`TeacherConfig`] and [`DistillerConfig`], the sections each role runs with;
//! - [`load`]: layers and `--set` overrides, [`ConfigSource`];
//! - [`validate`]: the checks serde's types cannot make.
//! - [`reference`]: the reference of every key (docs/config.md), from the types themselves.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub mod baselines;
pub mod distill;
pub mod dqn;
pub mod env;
pub mod load;
pub mod map;
pub mod motion;
pub mod observation;
pub mod reference;
pub mod reward;
pub mod roles;
pub mod system;
pub mod td3;
pub mod train;
pub mod validate;
pub mod world;
pub use baselines::{BaselinesConfig, JumpFrom, Sensing, TrialFitness, TrialStep, WideTurn};
pub use distill::{DistillConfig, StudentSelection};
pub use dqn::DqnConfig;
pub use env::EnvConfig;
pub use load::{ConfigSource, override_arg};
pub use map::{FieldConfig, GridConfig, MapConfig, TaskConfig};
pub use motion::{ControllerResidual, MotionConfig, StepReference, YawReference};
pub use observation::{ObservationConfig, ObservationMode};
pub use reward::{IntrinsicScale, Potential, RewardConfig, RewardMode, teacher_id};
pub use roles::{DistillerConfig, TeacherConfig};
pub use system::{
    Backend, ReportConfig, SecureLink, SystemConfig, TransportConfig, ZenohConfig, ZenohMode, ZenohSecurity, policy_base, with_student,
    without_student,
};
pub use td3::{OutputInit, Td3Config};
pub use train::{TeacherChoice, TrainConfig};
pub use world::{
    AnomalyConfig, CalibrationConfig, GoalKnowledge, LithosphereConfig, SensorConfig, SqConfig, StormConfig, WorldConfig, WorldEvaluation,
    WorldLevel,
};

/// Errors from reading or checking a configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config file {path}: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    #[error("config file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("bad override {0:?}: expected key=value, e.g. reward.alpha=20")]
    BadOverride(String),
    #[error("override {key}: {message}")]
    OverridePath { key: String, message: String },
    #[error("invalid config: {0}")]
    Invalid(String),
}

/// The whole configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The geomagnetic field model.
    pub field: FieldConfig,
    /// The precomputed grid of field values.
    pub grid: GridConfig,
    /// The map, the training regions and the Atlantic study region.
    pub map: MapConfig,
    /// How navigation tasks are drawn.
    pub task: TaskConfig,
    /// The vehicle's motion.
    pub motion: MotionConfig,
    /// The reward.
    pub reward: RewardConfig,
    /// What the agent observes.
    pub observation: ObservationConfig,
    /// TD3 hyperparameters (cleanrl's names, the paper's values).
    pub td3: Td3Config,
    /// The training loop: budget, logging, checkpoints.
    pub train: TrainConfig,
    /// The distributed system: regions, actors, rate limit, restarts.
    pub system: SystemConfig,
    /// The transport between processes.
    pub transport: TransportConfig,
    /// The bionic navigation baselines (PSO, AFSA, DE, GA).
    pub baselines: BaselinesConfig,
    /// Policy distillation of the teachers into one student.
    pub distill: DistillConfig,
    /// The evaluation and report of a run.
    pub report: ReportConfig,
    /// The paper's §2.3 study: DQN in the Atlantic.
    pub dqn: DqnConfig,
    /// The disturbed world: crust, daily variation, storms, time and sensor errors (all off
    /// by default: the paper's ideal world).
    pub world: WorldConfig,
}

impl Config {
    /// The same config with `[world]` at `level` ([`WorldConfig::at_level`]).
    pub fn at_world_level(&self, level: WorldLevel) -> Config {
        Config { world: self.world.at_level(level), ..self.clone() }
    }

    /// The config as TOML, as written next to every run's results.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise config: {e}\n"))
    }
}

/// Suite names that are not training regions.
pub const RESERVED_SUITES: [&str; 4] = ["unknown", "atlantic", "atlantic_unknown", "long"];
