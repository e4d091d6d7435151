//! The configuration file: one TOML document with a section per concern, every key documented,
//! defaults that reproduce the paper's setting. Unknown keys are errors.
//!
//! Loading goes raw TOML -> `--set key=value` overrides -> typed [`Config`] -> [`Config::validate`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::field::{FieldModel, ModelKind, parse_date};
use crate::region::Bounds;

pub mod baselines;
pub mod distill;
pub mod dqn;
pub mod system;
pub use baselines::{BaselinesConfig, Sensing, TrialFitness, TrialStep};
pub use distill::{DistillConfig, StudentSelection};
pub use dqn::DqnConfig;
pub use system::{Backend, ReportConfig, SystemConfig, TransportConfig, ZenohConfig, ZenohMode, ZenohSecurity};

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
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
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
}

/// `[td3]`: TD3 (Fujimoto et al. 2018) with cleanrl's names and the paper's values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Td3Config {
    /// Adam learning rate of actor and critics (paper: 3e-4; no weight decay).
    pub learning_rate: f64,
    /// The actor's own Adam learning rate; absent: `learning_rate` (the paper).
    pub actor_learning_rate: Option<f64>,
    /// Replay buffer capacity, transitions (paper: 50,000).
    pub buffer_size: usize,
    /// Discount factor (paper: 0.995).
    pub gamma: f64,
    /// Polyak coefficient of the target networks (0.005).
    pub tau: f64,
    /// Minibatch size (paper: 256).
    pub batch_size: usize,
    /// Std of the target policy smoothing noise (0.2).
    pub policy_noise: f64,
    /// Clip of the target policy smoothing noise (0.5).
    pub noise_clip: f64,
    /// Std of the Gaussian exploration noise added to actions (paper: 0.1).
    pub exploration_noise: f64,
    /// Env steps of uniformly random actions before learning starts.
    pub learning_starts: u64,
    /// Delay of actor and target updates, in critic updates (2).
    pub policy_frequency: u64,
    /// Hidden layer sizes of actor and critics (paper: [400, 300]).
    pub hidden: [usize; 2],
    /// Gradient updates per env step (paper: 1).
    pub updates_per_step: u64,
    /// Weight of `mean(z^2)` added to the actor loss, `z` the actor's pre-tanh output. Keeps the
    /// tanh head out of saturation, where its gradient vanishes and an action (here: the step
    /// length) can stick at a bound for good. 0 in the paper and in cleanrl.
    pub preactivation_l2: f64,
    /// The actor's output layer at the start: `"uniform"` like every other layer (the paper), or
    /// `"zero"`, so the untrained actor outputs the zero action. With the `"controller"` motion
    /// references that is the parallel-approach controller, and the actor learns a residual
    /// on it (Silver et al. 2018, "Residual policy learning").
    pub actor_output_init: OutputInit,
    /// TD3+BC's alpha (Fujimoto and Gu 2021) with the zero action as the behaviour: the actor
    /// minimises `-alpha mean Q1 / mean |Q1| + mean(pi(s)^2)`, so it leaves the zero action (with
    /// the `"controller"` motion references: the parallel-approach controller) only where the
    /// critic says that pays. 0: off, the actor maximises Q1 alone (the paper).
    pub zero_action_alpha: f64,
    /// Updates of the critics alone before the actor's start (the burn-in of Silver et al.
    /// 2018's residual policy learning: the critics first learn the value of the starting
    /// policy, so its first gradients are not noise). 0: none (the paper).
    pub critic_burn_in: u64,
}

/// How the actor's output layer starts (`td3.actor_output_init`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputInit {
    /// Uniform in +-1/sqrt(fan_in), like the hidden layers (the paper).
    #[default]
    Uniform,
    /// Weights and bias zero: the untrained actor outputs the zero action. Not the paper's.
    Zero,
}

impl Td3Config {
    /// The actor's learning rate: `actor_learning_rate`, else `learning_rate`.
    pub fn actor_lr(&self) -> f64 {
        self.actor_learning_rate.unwrap_or(self.learning_rate)
    }
}

impl Default for Td3Config {
    fn default() -> Self {
        Self {
            learning_rate: 3e-4,
            actor_learning_rate: None,
            buffer_size: 50_000,
            gamma: 0.995,
            tau: 0.005,
            batch_size: 256,
            policy_noise: 0.2,
            noise_clip: 0.5,
            exploration_noise: 0.1,
            learning_starts: 10_000,
            policy_frequency: 2,
            hidden: [400, 300],
            updates_per_step: 1,
            preactivation_l2: 0.0,
            actor_output_init: OutputInit::Uniform,
            zero_action_alpha: 0.0,
            critic_burn_in: 0,
        }
    }
}

/// `[train]`: the single-process training loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Env steps to train for (the paper: 600,000 per teacher).
    pub total_timesteps: u64,
    /// Run seed; every other seed derives from it.
    pub seed: u64,
    /// Write a CSV row every this many env steps.
    pub log_every: u64,
    /// Write a checkpoint every this many env steps (and at the end).
    pub checkpoint_every: u64,
    /// Checkpoints kept on disk (the newest ones).
    pub keep_checkpoints: usize,
    /// Also save the replay buffer with each checkpoint, so `--resume` continues warm.
    pub save_replay: bool,
    /// Episodes in the sliding window of the logged success rate.
    pub success_window: usize,
    /// Candle compute threads; 0: one per core when alone, set to 1 when processes share cores.
    pub threads: usize,
    /// Flush denormal floats to zero (FTZ and DAZ) on every thread of the learner, actor and
    /// distiller processes: values below 1.18e-38 become 0. Off, Adam's moments fill with
    /// denormals in real training and updates run several times slower on x86
    /// (docs/performance.md#denormal-floats).
    pub flush_denormals: bool,
    /// Evaluate the deterministic policy every this many env steps on a fixed validation set
    /// of the teacher's own region (never the report's tasks), log `eval/sr` and `eval/spl`,
    /// and keep the best policy so far as `best.safetensors` (0: never, the paper).
    pub eval_every: u64,
    /// Tasks in the validation set.
    pub eval_tasks: usize,
    /// Seed of the validation set (its tasks come from a stream of their own, so they differ
    /// from every evaluation suite whatever the seeds).
    pub eval_seed: u64,
    /// Regions whose validation sets (`eval_tasks` tasks each) are pooled into one; empty: the
    /// teacher's own region.
    pub eval_regions: Vec<String>,
    /// Regions the training episodes are drawn from, in turn episode by episode (each env of
    /// `geonav train` and of every actor); empty: the teacher's own region (the paper).
    pub task_regions: Vec<String>,
    /// A candidate replaces the best policy only if its SPL leads by more than this many
    /// standard errors of the paired per-task differences on the same validation tasks (0: any
    /// lead, the plain rule).
    pub selection_margin: f64,
    /// Which policy of a teacher the distiller and the report use: `best` (the best
    /// validation evaluation's `best.safetensors`, when there is one) or `last`.
    pub teacher: TeacherChoice,
    /// Training episodes end as failures (terminated, with `reward.out_of_map_reward`) once F
    /// exceeds this: the vehicle is lost (F = 12 is about twice the start distance). Keeps
    /// random-walk episodes from filling the buffer with returns of -10^5. 0 disables (the
    /// paper). Evaluation never uses it.
    pub lost_f: f64,
    /// Also write every `progress.csv` (and `distill.csv`) row as TensorBoard scalars, with
    /// the CSV's column names as tags, into an event file beside it.
    pub tensorboard: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            total_timesteps: 100_000,
            seed: 1,
            log_every: 1_000,
            checkpoint_every: 25_000,
            keep_checkpoints: 3,
            save_replay: false,
            success_window: 100,
            threads: 1,
            flush_denormals: true,
            eval_every: 0,
            eval_tasks: 200,
            eval_seed: 7,
            eval_regions: Vec::new(),
            task_regions: Vec::new(),
            selection_margin: 0.0,
            teacher: TeacherChoice::Best,
            lost_f: 0.0,
            tensorboard: true,
        }
    }
}

/// Which policy of a trained teacher is handed on (`train.teacher`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TeacherChoice {
    /// The best validation evaluation's policy (`best.safetensors`), else the last.
    Best,
    /// The newest checkpoint's policy.
    Last,
}

/// `[field]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// Main-field model: `"igrf14"`.
    pub model: ModelKind,
    /// Epoch of the field, `YYYY-MM-DD` (IGRF-14 here: 2020-01-01 to 2030-01-01).
    pub date: String,
    /// Altitude above the WGS-84 ellipsoid, km.
    pub altitude_km: f64,
}

impl Default for FieldConfig {
    fn default() -> Self {
        Self { model: ModelKind::Igrf14, date: "2025-01-01".into(), altitude_km: 0.0 }
    }
}

impl FieldConfig {
    /// The field model this section describes.
    pub fn model(&self) -> Result<FieldModel, ConfigError> {
        let date = parse_date(&self.date).map_err(|e| ConfigError::Invalid(format!("field.date: {e}")))?;
        FieldModel::new(self.model, date, self.altitude_km).map_err(|e| ConfigError::Invalid(format!("field: {e}")))
    }
}

/// `[grid]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Cell size, degrees of longitude and latitude (0.01 degrees is about 1.1 km).
    pub cell_deg: f64,
    /// Directory of cached grids. Empty: `$GEONAV_CACHE_DIR`, else `$XDG_CACHE_HOME/geonav`,
    /// else `$HOME/.cache/geonav`.
    pub cache_dir: String,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self { cell_deg: 0.01, cache_dir: String::new() }
    }
}

impl GridConfig {
    /// The directory grids are cached in.
    pub fn cache_dir(&self) -> PathBuf {
        if !self.cache_dir.is_empty() {
            return PathBuf::from(&self.cache_dir);
        }
        if let Some(dir) = std::env::var_os("GEONAV_CACHE_DIR").filter(|d| !d.is_empty()) {
            return PathBuf::from(dir);
        }
        if let Some(dir) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
            return PathBuf::from(dir).join("geonav");
        }
        match std::env::var_os("HOME").filter(|d| !d.is_empty()) {
            Some(home) => PathBuf::from(home).join(".cache").join("geonav"),
            None => std::env::temp_dir().join("geonav-cache"),
        }
    }
}

/// `[map]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapConfig {
    /// The navigation map; leaving it ends an episode. The paper's figures: lon 90..135, lat -35..-10.
    pub bounds: Bounds,
    /// Training regions by name (the paper's A-D, 5x5 degrees each). The "unknown" suite is the
    /// map minus all of them.
    pub regions: BTreeMap<String, Bounds>,
    /// The paper's preliminary study region in the Atlantic (its own map): lon -43..-33, lat 10..20.
    pub atlantic: Bounds,
    /// The study's unknown area (its own map; the paper does not say which it used): by default
    /// the 10 x 10 degree square east of `atlantic`, lon -33..-23, lat 10..20.
    pub atlantic_unknown: Bounds,
}

impl Default for MapConfig {
    fn default() -> Self {
        let regions = [
            ("A", Bounds::new([90.0, 95.0], [-15.0, -10.0])),
            ("B", Bounds::new([130.0, 135.0], [-15.0, -10.0])),
            ("C", Bounds::new([90.0, 95.0], [-35.0, -30.0])),
            ("D", Bounds::new([130.0, 135.0], [-35.0, -30.0])),
        ];
        Self {
            bounds: Bounds::new([90.0, 135.0], [-35.0, -10.0]),
            regions: regions.into_iter().map(|(n, b)| (n.to_string(), b)).collect(),
            atlantic: Bounds::new([-43.0, -33.0], [10.0, 20.0]),
            atlantic_unknown: Bounds::new([-33.0, -23.0], [10.0, 20.0]),
        }
    }
}

/// `[task]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    /// Shortest start-goal great-circle distance, km (paper: 30).
    pub min_km: f64,
    /// Longest start-goal great-circle distance, km (paper: 50).
    pub max_km: f64,
    /// Steps before an episode is truncated (paper: 250).
    pub max_steps: u32,
    /// Tasks whose start-goal gap of some parameter is smaller than this fraction of what it would
    /// be along that parameter's gradient are redrawn: F divides by the gap, so a near-zero gap
    /// makes F (and the reward) explode. Not in the paper, which does not discuss it; 0 disables.
    pub min_gap_ratio: f64,
    /// Shortest distance of the `long` suite (beyond the paper: one step cannot reach), km.
    pub long_min_km: f64,
    /// Longest distance of the `long` suite, km.
    pub long_max_km: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self { min_km: 30.0, max_km: 50.0, max_steps: 250, min_gap_ratio: 0.05, long_min_km: 200.0, long_max_km: 500.0 }
    }
}

/// `[motion]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Longest step, km: the action's step length is `(a1 + 1) / 2 * max_step_km` (paper: 50).
    pub max_step_km: f64,
    /// Largest yaw change per step, degrees: `psi = a0 * max_yaw_deg` (the paper's ±pi/2).
    pub max_yaw_deg: f64,
    /// Radius of the spherical Earth used for motion and distances, km.
    pub earth_radius_km: f64,
    /// What the yaw `a0` turns from: the vehicle's `"heading"` (the paper), or the gradient
    /// estimate's `"advice"` (the direction of its Gauss-Newton step; needs
    /// `observation.gradient_estimate`), falling back to the heading while there is no estimate.
    /// `"controller"` turns from the heading the map-free parallel-approach controller would
    /// fly (probing while it has no estimate). Either way the turn from the heading is at most
    /// `max_yaw_deg`.
    pub yaw_reference: YawReference,
    /// What the step length `a1` scales: `"absolute"`, `(a1 + 1) / 2 * max_step_km` (the
    /// paper), or the gradient estimate's `"advice"`, `(a1 + 1)` times the length of its
    /// Gauss-Newton step (so `a1 = 0` flies the advised length; at most `max_step_km`; needs
    /// `observation.gradient_estimate`), absolute while there is no estimate. `"controller"`
    /// adds `a1` times half the longest step to the map-free parallel-approach controller's
    /// step (`[baselines]`'s `parallel_*` keys), within [0, `max_step_km`].
    pub step_reference: StepReference,
    /// With both references `"controller"`, when the action acts on the motion: `"always"`, or
    /// only `"while_probing"`, the controller's blind first steps before its readings span two
    /// dimensions (after them the controller flies alone and the action is ignored), or only on
    /// the `"probe_headings"`, the turns of those steps (`a1` ignored throughout). Not the
    /// paper's.
    pub controller_residual: ControllerResidual,
}

/// When a residual on the controller acts (`motion.controller_residual`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerResidual {
    /// On every step.
    #[default]
    Always,
    /// Only while the controller probes; afterwards the zero action is flown whatever the
    /// policy asks.
    WhileProbing,
    /// Only the headings of the probing steps: their lengths and every later step are the
    /// controller's.
    ProbeHeadings,
}

/// What the action's step length scales (`motion.step_reference`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepReference {
    /// A fraction of the longest step (the paper).
    #[default]
    Absolute,
    /// A multiple (0 to 2) of the advised step's length. Not the paper's.
    Advice,
    /// The map-free parallel-approach controller's step length plus `a1` times half the
    /// longest step (so `a1 = 0` flies the controller's step). Not the paper's.
    Controller,
}

/// What the action's yaw is relative to (`motion.yaw_reference`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum YawReference {
    /// The vehicle's heading: `a0 = 0` flies straight on (the paper).
    #[default]
    Heading,
    /// The gradient estimate's advised direction: `a0 = 0` follows it. Not the paper's.
    Advice,
    /// The map-free parallel-approach controller's heading (probing while it has no estimate):
    /// `a0 = 0` turns as it would. Not the paper's.
    Controller,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            max_step_km: 50.0,
            max_yaw_deg: 90.0,
            earth_radius_km: crate::geo::EARTH_RADIUS_KM,
            yaw_reference: YawReference::Heading,
            step_reference: StepReference::Absolute,
            controller_residual: ControllerResidual::Always,
        }
    }
}

/// The paper's three reward designs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardMode {
    /// TD3-SR: `r_goal` on success, else 0.
    Sparse,
    /// TD3-ER: `r_goal` on success, else `alpha * (F_{t-1} - F_t)`.
    Extrinsic,
    /// TD3-ST: extrinsic plus the intrinsic parallel-approach reward.
    Shaped,
}

impl RewardMode {
    pub fn name(self) -> &'static str {
        match self {
            RewardMode::Sparse => "sparse",
            RewardMode::Extrinsic => "extrinsic",
            RewardMode::Shaped => "shaped",
        }
    }

    /// The paper's name of a TD3 agent trained with this reward.
    pub fn method(self) -> &'static str {
        match self {
            RewardMode::Sparse => "TD3-SR",
            RewardMode::Extrinsic => "TD3-ER",
            RewardMode::Shaped => "TD3-ST",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        [RewardMode::Sparse, RewardMode::Extrinsic, RewardMode::Shaped].into_iter().find(|m| m.name() == s)
    }
}

/// A teacher's id: its region, or `<region>-<reward>` for an ablation teacher trained with a
/// reward other than `reward.mode`. It names the teacher's key-space segment and its directory.
pub fn teacher_id(region: &str, reward: Option<RewardMode>) -> String {
    match reward {
        None => region.to_string(),
        Some(m) => format!("{region}-{}", m.name()),
    }
}

/// How the intrinsic reward is paid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntrinsicScale {
    /// The paper: `beta * (pi/4 - |lambda - lambda'|)` every step, whatever the step length.
    PerStep,
    /// Multiplied by `L / max_step_km`, so turning in place earns nothing.
    ByDistance,
}

/// The potential whose change the extrinsic reward pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Potential {
    /// The paper: `alpha * (F_{t-1} - F_t)`. F grows with the square of the distance, so a
    /// vehicle that wanders 500 km off earns about -alpha * 500 per step.
    F,
    /// `alpha * (sqrt(F_{t-1}) - sqrt(F_t))`: sqrt(F) grows like the distance (about sqrt(3)
    /// at the start), so per-step rewards stay bounded by the step length. Not the paper's.
    SqrtF,
}

/// `[reward]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `"sparse"`, `"extrinsic"` or `"shaped"`.
    pub mode: RewardMode,
    /// Reward on success (the paper's reward curves saturate at 200).
    pub r_goal: f64,
    /// Weight of the progress term `alpha * (F_{t-1} - F_t)` (sign: progress is rewarded; the
    /// paper prints the opposite sign).
    pub alpha: f64,
    /// The potential of the progress term: `"f"` (paper) or `"sqrt_f"`.
    pub potential: Potential,
    /// Weight of the intrinsic reward `beta * (pi/4 - |lambda - lambda'|)`.
    pub beta: f64,
    /// How the intrinsic reward is paid: `"per_step"` (paper) or `"by_distance"`.
    pub intrinsic_scale: IntrinsicScale,
    /// Reward for leaving the map (the episode ends, a failure). Not in the paper.
    pub out_of_map_reward: f64,
    /// Added to the reward of every step that does not succeed (a time penalty when negative).
    /// 0 in the paper.
    pub step_reward: f64,
    /// Added per kilometre flown to the reward of every step, the last one too (a path-length
    /// cost when negative, so that the return favours the short paths SPL scores). 0 in the
    /// paper.
    pub km_reward: f64,
    /// Success threshold on the objective F (`F < zeta`). With the default grid and tasks a
    /// straight-line approach crosses it about 1.5 km from the goal (median; see docs/world.md).
    pub zeta: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            mode: RewardMode::Shaped,
            r_goal: 200.0,
            alpha: 50.0,
            potential: Potential::F,
            beta: 10.0,
            intrinsic_scale: IntrinsicScale::PerStep,
            out_of_map_reward: -100.0,
            step_reward: 0.0,
            km_reward: 0.0,
            zeta: 0.005,
        }
    }
}

/// What the agent observes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationMode {
    /// The paper's six values only: [D, I, B_H] here and at the goal, standardised.
    Strict,
    /// The six values plus (cos phi, sin phi) of the heading (default: the action is a relative
    /// yaw, so the agent needs its heading; a compass gives it).
    Heading,
    /// The same information re-coded: current values standardised, goal-minus-current gaps
    /// divided by their typical 40 km size, plus the heading. Not the paper's.
    GapsHeading,
    /// Scale-free re-coding: current values standardised, the unit vector of the scaled gaps,
    /// the log of their norm, plus the heading (9 values). Near the goal the gaps shrink to
    /// nothing; their direction does not. Not the paper's.
    DirectionHeading,
}

/// `[observation]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// `"strict"`, `"heading"`, `"gaps_heading"` or `"direction_heading"`.
    pub mode: ObservationMode,
    /// Global centres of [D deg, I deg, B_H nT] subtracted before scaling (never per region).
    pub center: [f64; 3],
    /// Global scales of [D deg, I deg, B_H nT].
    pub scale: [f64; 3],
    /// Typical start-goal gaps of [D deg, I deg, B_H nT] over 40 km, for `gaps_heading`.
    pub gap_scale: [f64; 3],
    /// `direction_heading` only: the log of the gaps' norm is capped at this value, so a goal
    /// farther than any training task looks like the farthest one (absent: no cap).
    pub log_gap_max: Option<f64>,
    /// `direction_heading` only: append the map-free gradient estimate's advice (five values:
    /// whether there is an estimate, the direction of its Gauss-Newton step relative to the
    /// heading as cos and sin, the log of its length and of the path the fit rests on), from
    /// the field's gradients fitted to the vehicle's own readings along its dead-reckoned path
    /// (docs/learning.md#the-gradient-estimate-as-input). Not the paper's.
    pub gradient_estimate: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            mode: ObservationMode::Heading,
            center: [0.0, -50.0, 32_000.0],
            scale: [5.0, 10.0, 5_000.0],
            gap_scale: [0.21, 0.48, 232.0],
            log_gap_max: None,
            gradient_estimate: false,
        }
    }
}

impl Config {
    /// Reads `path` (if any), applies `key=value` overrides, and validates the result.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self, ConfigError> {
        Self::load_layered(None, path, overrides)
    }

    /// Like [`Config::load`], over a base layer (a preset: its name and TOML text): keys of the
    /// file replace the preset's, and `--set` overrides replace both.
    pub fn load_layered(base: Option<(&str, &str)>, path: Option<&Path>, overrides: &[String]) -> Result<Self, ConfigError> {
        let mut table = match base {
            Some((name, text)) => toml::from_str::<toml::Table>(text)
                .map_err(|e| ConfigError::Parse { path: format!("preset {name}"), message: e.to_string() })?,
            None => toml::Table::new(),
        };
        let (file_table, origin) = match path {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|source| ConfigError::Read { path: p.to_path_buf(), source })?;
                let table: toml::Table =
                    toml::from_str(&text).map_err(|e| ConfigError::Parse { path: p.display().to_string(), message: e.to_string() })?;
                (table, p.display().to_string())
            }
            None => (toml::Table::new(), base.map_or("(defaults)".to_string(), |(n, _)| format!("preset {n}"))),
        };
        merge(&mut table, file_table);
        for item in overrides {
            apply_override(&mut table, item)?;
        }
        let config: Config = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse { path: origin, message: e.to_string() })?;
        config.validate()?;
        Ok(config)
    }

    /// The same config with actions that name the motion itself (`motion.yaw_reference =
    /// "heading"`, `motion.step_reference = "absolute"`). A method that decides a heading and a
    /// step length (the oracle, the bionic methods, the parallel-approach controller) is
    /// evaluated under it: relative to the controller or the advice not every length can be
    /// expressed (`"controller"` reaches only 25 km either side of the controller's step).
    pub fn with_physical_motion(&self) -> Config {
        let mut c = self.clone();
        c.motion.yaw_reference = YawReference::Heading;
        c.motion.step_reference = StepReference::Absolute;
        c.motion.controller_residual = ControllerResidual::Always;
        c
    }

    /// Checks every value that serde's types cannot.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.field.model()?;
        self.validate_map()?;
        self.validate_task_and_motion()?;
        self.validate_reward()?;
        self.validate_td3()?;
        self.validate_train()?;
        self.validate_observation()?;
        let regions: Vec<&str> = self.map.regions.keys().map(String::as_str).collect();
        self.system.validate(&regions)?;
        let a = &self.system.ablations;
        if a.contains(&self.reward.mode) || (1..a.len()).any(|i| a[..i].contains(&a[i])) {
            return bad(format!("system.ablations {a:?} must not repeat a reward or contain reward.mode ({:?})", self.reward.mode));
        }
        self.transport.validate()?;
        self.baselines.validate(self.motion.max_step_km)?;
        self.distill.validate()?;
        self.report.validate()?;
        self.dqn.validate()?;
        Ok(())
    }

    /// `[grid]` and `[map]`: the cell size, the bounds, the regions' names and extents.
    fn validate_map(&self) -> Result<(), ConfigError> {
        let g = &self.grid;
        if !(g.cell_deg.is_finite() && g.cell_deg >= 0.001 && g.cell_deg <= 1.0) {
            return bad(format!("grid.cell_deg must be within 0.001..=1 degrees, got {}", g.cell_deg));
        }
        let m = &self.map;
        m.bounds.validate("map.bounds")?;
        m.atlantic.validate("map.atlantic")?;
        m.atlantic_unknown.validate("map.atlantic_unknown")?;
        if m.regions.is_empty() {
            return bad("map.regions must name at least one training region".into());
        }
        for (name, b) in &m.regions {
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return bad(format!("map.regions: region name {name:?} must be ASCII letters, digits or _"));
            }
            if RESERVED_SUITES.contains(&name.as_str()) {
                return bad(format!("map.regions: {name:?} is reserved for a built-in suite"));
            }
            b.validate(&format!("map.regions.{name}"))?;
            if !m.bounds.encloses(b) {
                return bad(format!("map.regions.{name} must lie inside map.bounds"));
            }
        }
        Ok(())
    }

    /// `[task]` and `[motion]`.
    fn validate_task_and_motion(&self) -> Result<(), ConfigError> {
        let t = &self.task;
        if !(t.min_km > 0.0 && t.min_km <= t.max_km && t.max_km <= 5000.0) {
            return bad(format!("task: need 0 < min_km <= max_km <= 5000, got {} and {}", t.min_km, t.max_km));
        }
        if !(t.long_min_km > 0.0 && t.long_min_km <= t.long_max_km && t.long_max_km <= 5000.0) {
            return bad(format!("task: need 0 < long_min_km <= long_max_km <= 5000, got {} and {}", t.long_min_km, t.long_max_km));
        }
        if t.max_steps == 0 {
            return bad("task.max_steps must be at least 1".into());
        }
        if !(0.0..1.0).contains(&t.min_gap_ratio) {
            return bad(format!("task.min_gap_ratio must be within 0..1, got {}", t.min_gap_ratio));
        }
        let mo = &self.motion;
        if !(mo.max_step_km > 0.0 && mo.max_step_km.is_finite()) {
            return bad(format!("motion.max_step_km must be positive, got {}", mo.max_step_km));
        }
        if !(mo.max_yaw_deg > 0.0 && mo.max_yaw_deg <= 180.0) {
            return bad(format!("motion.max_yaw_deg must be within (0, 180], got {}", mo.max_yaw_deg));
        }
        if !(mo.earth_radius_km > 1000.0 && mo.earth_radius_km < 10_000.0) {
            return bad(format!("motion.earth_radius_km looks wrong: {}", mo.earth_radius_km));
        }
        Ok(())
    }

    /// `[reward]`: finite terms, zeta within F's range.
    fn validate_reward(&self) -> Result<(), ConfigError> {
        let r = &self.reward;
        for (name, v) in [
            ("r_goal", r.r_goal),
            ("alpha", r.alpha),
            ("beta", r.beta),
            ("out_of_map_reward", r.out_of_map_reward),
            ("step_reward", r.step_reward),
            ("km_reward", r.km_reward),
        ] {
            if !v.is_finite() {
                return bad(format!("reward.{name} must be a finite number, got {v}"));
            }
        }
        if !(r.zeta > 0.0 && r.zeta < 3.0) {
            return bad(format!("reward.zeta must be within (0, 3) (F is 3 at the start), got {}", r.zeta));
        }
        Ok(())
    }

    /// `[td3]`: rates, noises, sizes.
    fn validate_td3(&self) -> Result<(), ConfigError> {
        let t = &self.td3;
        for (name, v) in [("learning_rate", t.learning_rate), ("actor_learning_rate", t.actor_lr()), ("gamma", t.gamma), ("tau", t.tau)] {
            if !(v > 0.0 && v <= 1.0) {
                return bad(format!("td3.{name} must be within (0, 1], got {v}"));
            }
        }
        for (name, v) in [
            ("policy_noise", t.policy_noise),
            ("noise_clip", t.noise_clip),
            ("exploration_noise", t.exploration_noise),
            ("preactivation_l2", t.preactivation_l2),
            ("zero_action_alpha", t.zero_action_alpha),
        ] {
            if !(0.0..=10.0).contains(&v) {
                return bad(format!("td3.{name} must be within [0, 10], got {v}"));
            }
        }
        if t.batch_size == 0 || t.buffer_size < t.batch_size {
            return bad(format!("td3: need 0 < batch_size <= buffer_size, got {} and {}", t.batch_size, t.buffer_size));
        }
        if t.policy_frequency == 0 || t.updates_per_step == 0 || t.hidden.contains(&0) {
            return bad("td3.policy_frequency, td3.updates_per_step and td3.hidden must be positive".into());
        }
        Ok(())
    }

    /// `[train]`: schedules, evaluation, selection.
    fn validate_train(&self) -> Result<(), ConfigError> {
        let tr = &self.train;
        if tr.log_every == 0 || tr.checkpoint_every == 0 || tr.keep_checkpoints == 0 || tr.success_window == 0 {
            return bad("train.log_every, train.checkpoint_every, train.keep_checkpoints and train.success_window must be positive".into());
        }
        if !(tr.lost_f == 0.0 || tr.lost_f > 3.0) || !tr.lost_f.is_finite() {
            return bad(format!("train.lost_f must be 0 (off) or above 3 (F at the start), got {}", tr.lost_f));
        }
        if tr.eval_every > 0 && tr.eval_tasks == 0 {
            return bad("train.eval_tasks must be positive when train.eval_every is".into());
        }
        if let Some(r) = tr.eval_regions.iter().find(|r| !self.map.regions.contains_key(*r)) {
            return bad(format!("train.eval_regions: {r:?} is not a region of map.regions"));
        }
        if let Some(r) = tr.task_regions.iter().find(|r| !self.map.regions.contains_key(*r)) {
            return bad(format!("train.task_regions: {r:?} is not a region of map.regions"));
        }
        if !(tr.selection_margin.is_finite() && (0.0..=10.0).contains(&tr.selection_margin)) {
            return bad(format!("train.selection_margin must be within [0, 10] standard errors, got {}", tr.selection_margin));
        }
        if tr.threads > 256 {
            return bad(format!("train.threads looks wrong: {}", tr.threads));
        }
        Ok(())
    }

    /// `[observation]`, and the motion references that need the gradient estimate.
    fn validate_observation(&self) -> Result<(), ConfigError> {
        let o = &self.observation;
        if o.scale.iter().chain(o.gap_scale.iter()).any(|s| !(s.is_finite() && *s > 0.0)) {
            return bad("observation.scale and observation.gap_scale must be positive".into());
        }
        if o.center.iter().any(|c| !c.is_finite()) {
            return bad("observation.center must be finite".into());
        }
        if let Some(m) = o.log_gap_max {
            if !m.is_finite() {
                return bad(format!("observation.log_gap_max must be finite, got {m}"));
            }
            if o.mode != ObservationMode::DirectionHeading {
                return bad(format!("observation.log_gap_max applies only to mode \"direction_heading\", not {:?}", o.mode));
            }
        }
        if self.motion.yaw_reference != YawReference::Heading && !o.gradient_estimate {
            return bad(format!("motion.yaw_reference = {:?} needs observation.gradient_estimate = true", self.motion.yaw_reference));
        }
        if self.motion.step_reference != StepReference::Absolute && !o.gradient_estimate {
            return bad(format!("motion.step_reference = {:?} needs observation.gradient_estimate = true", self.motion.step_reference));
        }
        if o.gradient_estimate && o.mode != ObservationMode::DirectionHeading {
            return bad(format!("observation.gradient_estimate applies only to mode \"direction_heading\", not {:?}", o.mode));
        }
        let on_controller =
            self.motion.yaw_reference == YawReference::Controller && self.motion.step_reference == StepReference::Controller;
        if self.motion.controller_residual != ControllerResidual::Always && !on_controller {
            return bad(format!(
                "motion.controller_residual = {:?} needs motion.yaw_reference and motion.step_reference both \"controller\"",
                self.motion.controller_residual
            ));
        }
        Ok(())
    }

    /// The config of one teacher's processes: `reward` (an ablation teacher's reward) replaces
    /// `reward.mode`, and the run's list of ablations, which is no business of that process,
    /// is cleared (it would otherwise contain the process's own reward mode).
    pub fn for_teacher(&self, reward: Option<RewardMode>) -> Config {
        let mut c = self.clone();
        if let Some(m) = reward {
            c.reward.mode = m;
            c.system.ablations.clear();
        }
        c
    }

    /// The config as TOML, as written next to every run's results.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise config: {e}\n"))
    }
}

/// A validation failure with its message.
fn bad(message: String) -> Result<(), ConfigError> {
    Err(ConfigError::Invalid(message))
}

/// A `--set` override, `key=value`, with `value` written as TOML by serde: a string quoted and
/// escaped, an enum by its name in the config, a list as an array. What a process hands on to
/// another is built here, never by formatting TOML by hand.
pub fn override_arg<T: Serialize + ?Sized>(key: &str, value: &T) -> String {
    match toml::Value::try_from(value) {
        Ok(v) => format!("{key}={v}"),
        // Only a value TOML has no form for (a unit, a map with non-string keys) lands here,
        // and then the override names the key with an empty value, which loading refuses.
        Err(_) => format!("{key}="),
    }
}

/// Suite names that are not training regions.
pub const RESERVED_SUITES: [&str; 4] = ["unknown", "atlantic", "atlantic_unknown", "long"];

/// Deep-merges `top` into `base`: tables merge key by key, anything else is replaced.
fn merge(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => merge(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Sets `a.b.c = value` in a TOML table. The value is parsed as TOML (numbers, booleans, arrays,
/// quoted strings) and taken as a bare string when it does not parse.
fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), ConfigError> {
    let (key, raw) = item.split_once('=').ok_or_else(|| ConfigError::BadOverride(item.to_string()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(ConfigError::BadOverride(item.to_string()));
    }
    let raw = raw.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = table;
    for part in &parts[..parts.len() - 1] {
        let entry = node.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry
            .as_table_mut()
            .ok_or_else(|| ConfigError::OverridePath { key: key.to_string(), message: format!("{part} is not a table") })?;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_overrides_load_back_to_their_values() {
        let sets = [
            override_arg("transport.zenoh.mode", &ZenohMode::Router),
            override_arg("transport.zenoh.connect", &["tcp/10.0.0.1:7451"]),
            override_arg("reward.mode", &RewardMode::Sparse),
            override_arg("system.regions", &["A", "B"]),
            override_arg("train.seed", &7u64),
            override_arg("grid.cache_dir", "a \"quoted\" dir"),
        ];
        assert_eq!(sets[0], "transport.zenoh.mode=\"router\"");
        let c = Config::load(None, &sets).unwrap();
        assert_eq!(c.transport.zenoh.mode, ZenohMode::Router);
        assert_eq!(c.transport.zenoh.connect, ["tcp/10.0.0.1:7451"]);
        assert_eq!(c.reward.mode, RewardMode::Sparse);
        assert_eq!(c.system.regions, ["A", "B"]);
        assert_eq!(c.train.seed, 7);
        assert_eq!(c.grid.cache_dir, "a \"quoted\" dir");
    }

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let c = Config::default();
        c.validate().unwrap();
        let back: Config = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn overrides_set_nested_keys() {
        let c = Config::load(None, &["reward.alpha=7.5".into(), "reward.mode=sparse".into()]).unwrap();
        assert_eq!(c.reward.alpha, 7.5);
        assert_eq!(c.reward.mode, RewardMode::Sparse);
    }

    #[test]
    fn unknown_keys_are_errors_that_name_the_key() {
        let err = Config::load(None, &["reward.alpah=7".into()]).unwrap_err().to_string();
        assert!(err.contains("alpah"), "{err}");
        let err = Config::load(None, &["rewards.alpha=7".into()]).unwrap_err().to_string();
        assert!(err.contains("rewards"), "{err}");
    }

    #[test]
    fn invalid_values_are_named() {
        let err = Config::load(None, &["reward.zeta=5".into()]).unwrap_err().to_string();
        assert!(err.contains("reward.zeta"), "{err}");
        let err = Config::load(None, &["field.date=2040-01-01".into()]).unwrap_err().to_string();
        assert!(err.contains("2040-01-01"), "{err}");
        let err = Config::load(None, &["map.regions.A.lon=[95.0, 90.0]".into()]).unwrap_err().to_string();
        assert!(err.contains("map.regions.A"), "{err}");
        let err = Config::load(None, &["observation.log_gap_max=1.25".into()]).unwrap_err().to_string();
        assert!(err.contains("log_gap_max") && err.contains("direction_heading"), "{err}");
        let scale_free = ["observation.mode=\"direction_heading\"".to_string(), "observation.log_gap_max=1.25".into()];
        assert_eq!(Config::load(None, &scale_free).unwrap().observation.log_gap_max, Some(1.25));
        let err = Config::load(None, &["observation.gradient_estimate=true".into()]).unwrap_err().to_string();
        assert!(err.contains("gradient_estimate") && err.contains("direction_heading"), "{err}");
        let err = Config::load(None, &["motion.yaw_reference=\"advice\"".into()]).unwrap_err().to_string();
        assert!(err.contains("yaw_reference") && err.contains("gradient_estimate"), "{err}");
        let err = Config::load(None, &["motion.step_reference=\"advice\"".into()]).unwrap_err().to_string();
        assert!(err.contains("step_reference") && err.contains("gradient_estimate"), "{err}");
        let err = Config::load(None, &["motion.controller_residual=\"while_probing\"".into()]).unwrap_err().to_string();
        assert!(err.contains("controller_residual") && err.contains("\"controller\""), "{err}");
        for bad in ["baselines.parallel_probe_km=60.0", "baselines.parallel_memory_km=0.0", "baselines.parallel_trust=-1.0"] {
            let err = Config::load(None, &[bad.into()]).unwrap_err().to_string();
            assert!(err.contains(bad.split('=').next().unwrap()), "{bad}: {err}");
        }
    }

    #[test]
    fn layers_merge_preset_then_file_then_overrides() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("c.toml");
        std::fs::write(&file, "[td3]\nbatch_size = 64\n[system]\nactors_per_region = 3\n").unwrap();
        let preset = "[td3]\nbatch_size = 32\nlearning_starts = 7\n[train]\nseed = 9\n";
        let c = Config::load_layered(Some(("p", preset)), Some(&file), &["train.seed=11".into()]).unwrap();
        assert_eq!((c.td3.batch_size, c.td3.learning_starts, c.train.seed, c.system.actors_per_region), (64, 7, 11, 3));
        let err = Config::load_layered(Some(("p", "[td3]\nbatch_sise = 1\n")), None, &[]).unwrap_err().to_string();
        assert!(err.contains("batch_sise") && err.contains("preset p"), "{err}");
        let err = Config::load(None, &["system.regions=[\"Z\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("system.regions"), "{err}");
        let err = Config::load(None, &["train.eval_regions=[\"A\", \"unknown\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("train.eval_regions") && err.contains("unknown"), "{err}");
        let err = Config::load(None, &["train.task_regions=[\"B\", \"Q\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("train.task_regions") && err.contains("\"Q\""), "{err}");
        let err = Config::load(None, &["train.selection_margin=-1".into()]).unwrap_err().to_string();
        assert!(err.contains("train.selection_margin"), "{err}");
        let err = Config::load(None, &["transport.backend=shm".into()]).unwrap_err().to_string();
        assert!(err.contains("shm"), "{err}");
    }

    #[test]
    fn a_missing_file_is_named() {
        let err = Config::load(Some(Path::new("/nonexistent/geonav.toml")), &[]).unwrap_err().to_string();
        assert!(err.contains("/nonexistent/geonav.toml"), "{err}");
    }
}
