//! `geonav actor`, `geonav learner` and `geonav router`: one role per process, stopped cleanly
//! by SIGTERM or SIGINT; the summary is printed as one JSON line on stdout.

use geonav_common::config::{RewardMode, TrainConfig};

use crate::cli::{ActorArgs, GlobalArgs, LearnerArgs, RouterArgs};

fn reward(name: Option<&str>) -> anyhow::Result<Option<RewardMode>> {
    name.map(|n| RewardMode::from_name(n).ok_or_else(|| anyhow::anyhow!("--reward {n:?}: expected sparse, extrinsic or shaped")))
        .transpose()
}
use crate::signals::{Interrupted, stop_flag};

/// Start-up of a role process: Candle threads `train.threads`, or 1 (processes share the
/// cores), and denormal flushing as `train.flush_denormals` says.
pub fn configure_runtime(train: &TrainConfig) {
    geonav_common::runtime::configure(if train.threads == 0 { 1 } else { train.threads }, train.flush_denormals);
}

pub fn actor(global: &GlobalArgs, args: ActorArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    configure_runtime(&config.train);
    let stop = stop_flag()?;
    let opts = geonav_actor::ActorOptions {
        run: args.run,
        region: args.region,
        index: args.index,
        reward: reward(args.reward.as_deref())?,
        restarted: args.restarted,
    };
    let summary = geonav_actor::run_actor(&config, &opts, &stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    if !summary.stopped_by_learner {
        return Err(Interrupted("the actor was stopped by a signal before its learner stopped it".into()).into());
    }
    Ok(())
}

pub fn learner(global: &GlobalArgs, args: LearnerArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    configure_runtime(&config.train);
    let stop = stop_flag()?;
    let opts = geonav_learner::distributed::LearnerOptions {
        run: args.run,
        region: args.region,
        out_dir: args.out,
        resume: args.resume,
        expected_actors: args.expect_actors,
        reward: reward(args.reward.as_deref())?,
    };
    let summary = geonav_learner::distributed::run_learner(&config, &opts, &stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    if !summary.finished {
        let at = summary.checkpoint.map(|c| format!(", checkpoint {}", c.display())).unwrap_or_default();
        return Err(Interrupted(format!("the learner was stopped by a signal at env step {}{at}", summary.env_steps)).into());
    }
    Ok(())
}

pub fn router(global: &GlobalArgs, args: RouterArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    let stop = stop_flag()?;
    geonav_transport::zenoh_net::serve_router(&config.transport, &args.run, &args.teachers, &stop)?;
    Ok(())
}
