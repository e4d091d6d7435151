//! `geonav actor`, `geonav learner` and `geonav router`: one role per process, stopped cleanly
//! by SIGTERM or SIGINT; the summary is printed as one JSON line on stdout.

use geonav_common::config::RewardMode;

use crate::cli::{ActorArgs, GlobalArgs, LearnerArgs, RouterArgs};

fn reward(name: Option<&str>) -> anyhow::Result<Option<RewardMode>> {
    name.map(|n| RewardMode::from_name(n).ok_or_else(|| anyhow::anyhow!("--reward {n:?}: expected sparse, extrinsic or shaped")))
        .transpose()
}
use crate::signals::stop_flag;

/// Candle threads of a role process: `train.threads`, or 1 (processes share the cores).
pub fn configure_runtime(threads: usize) {
    geonav_learner::runtime::configure(if threads == 0 { 1 } else { threads });
}

pub fn actor(global: &GlobalArgs, args: ActorArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    configure_runtime(config.train.threads);
    let stop = stop_flag()?;
    let opts =
        geonav_actor::ActorOptions { run: args.run, region: args.region, index: args.index, reward: reward(args.reward.as_deref())? };
    let summary = geonav_actor::run_actor(&config, &opts, &stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}

pub fn learner(global: &GlobalArgs, args: LearnerArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    configure_runtime(config.train.threads);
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
    Ok(())
}

pub fn router(global: &GlobalArgs, args: RouterArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    let stop = stop_flag()?;
    geonav_transport::zenoh_net::serve_router(&config.transport, &args.run, &args.teachers, &stop)?;
    Ok(())
}
