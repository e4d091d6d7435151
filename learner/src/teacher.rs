//! One teacher of a region as `geonav train` trains it, for every front end that does
//! (the CLI and `geonav.train` in Python): its env (`TeacherEnv`: the region, or
//! `train.task_regions`, at every level of `train.world_levels`), the evaluator of
//! `train.eval_every` on the region's validation set, and the serial loop.

use std::path::PathBuf;

use geonav_common::World;
use geonav_common::config::TeacherConfig;
use geonav_common::train_env::TeacherEnv;

use crate::evaluation::Evaluator;
use crate::train::{TrainOptions, TrainSummary, train_watched};
use crate::watch::TrainWatch;

/// Trains a teacher of `region` with `config` in `world` (made from `config.env`) into `opts.out_dir`, telling `watch` of every
/// evaluation and log row.
pub fn train_teacher(
    config: &TeacherConfig,
    world: &World,
    region: &str,
    opts: &TrainOptions,
    watch: &mut dyn TrainWatch,
) -> crate::error::Result<TrainSummary> {
    let mut env = TeacherEnv::new(world, &config.train, region, config.train.seed)?;
    let mut evaluator = Evaluator::new(world, region, config, &opts.out_dir, opts.resume)?;
    train_watched(&mut env, config, opts, evaluator.as_mut(), watch)
}

/// Where a teacher of `region` goes unless told: `results/train-<region>-<reward>-s<seed>`.
pub fn default_run_dir(config: &TeacherConfig, region: &str) -> PathBuf {
    PathBuf::from(format!("results/train-{region}-{}-s{}", config.env.reward.mode.name(), config.train.seed))
}
