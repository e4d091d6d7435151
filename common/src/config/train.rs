//! `[train]`: the training loop: budget, seed, logging, checkpoints, evaluation during training.

use serde::{Deserialize, Serialize};

/// `[train]`: the single-process training loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// World levels the training episodes are drawn from, in turn with the regions (every env
    /// of `geonav train` and of every actor, and the distiller's rollouts, round by round):
    /// each level's `[world]` as `world.level` would set it, keeping `world.seed`, `goal`,
    /// `speed_kmh`, `start_dates` and `[world.calibration]`. Empty: the config's own world
    /// alone. Validation and selection stay in the config's own world (`world.level`), on their
    /// own seeds.
    pub world_levels: Vec<crate::config::WorldLevel>,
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
            world_levels: Vec::new(),
            selection_margin: 0.0,
            teacher: TeacherChoice::Best,
            lost_f: 0.0,
            tensorboard: true,
        }
    }
}

/// Which policy of a trained teacher is handed on (`train.teacher`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TeacherChoice {
    /// The best validation evaluation's policy (`best.safetensors`), else the last.
    Best,
    /// The newest checkpoint's policy.
    Last,
}
