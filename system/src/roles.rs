//! The role processes the supervisor starts (`geonav actor`, `geonav learner`, `geonav router`):
//! one role per process, stopped cleanly by SIGTERM or SIGINT; the summary is printed as one
//! JSON line on stdout. Each starts its role the one way every caller does (the tests,
//! `deploy/examples/one_actor.rs`, a user's own program): the role's `run` with its own
//! sections of the run's config ([`Config::teacher`]), its options, a transport connected as
//! the role's identity, and the process's shutdown signal.

use geonav_actor::ActorOptions;
use geonav_common::Config;
use geonav_common::config::{RewardMode, TrainConfig};
use geonav_learner::distributed::LearnerOptions;

use crate::signals::{Interrupted, shutdown_on_signals, stop_flag};

/// An ablation teacher's reward by name (`--reward sparse`).
pub fn reward_by_name(name: Option<&str>) -> anyhow::Result<Option<RewardMode>> {
    name.map(|n| RewardMode::from_name(n).ok_or_else(|| anyhow::anyhow!("--reward {n:?}: expected sparse, extrinsic or shaped")))
        .transpose()
}

/// Start-up of a role process: Candle threads `train.threads`, or 1 (processes share the
/// cores), and denormal flushing as `train.flush_denormals` says.
pub fn configure_runtime(train: &TrainConfig) {
    geonav_common::runtime::configure(if train.threads == 0 { 1 } else { train.threads }, train.flush_denormals);
}

/// One actor process until its learner stops it (or a signal does: [`Interrupted`]).
pub fn actor(config: &Config, opts: &ActorOptions) -> anyhow::Result<()> {
    configure_runtime(&config.train);
    let shutdown = shutdown_on_signals()?;
    let transport = geonav_transport::connect(&config.transport, geonav_actor::identity(opts)?)?;
    let summary = geonav_actor::run(&config.teacher(opts.reward), opts, transport, &shutdown)?;
    println!("{}", serde_json::to_string(&summary)?);
    if !summary.stopped_by_learner {
        return Err(Interrupted("the actor was stopped by a signal before its learner stopped it".into()).into());
    }
    Ok(())
}

/// One learner process until its budget is spent (or a signal stops it: [`Interrupted`]).
pub fn learner(config: &Config, opts: &LearnerOptions) -> anyhow::Result<()> {
    configure_runtime(&config.train);
    let shutdown = shutdown_on_signals()?;
    let transport = geonav_transport::connect(&config.transport, geonav_learner::distributed::identity(opts)?)?;
    let summary = geonav_learner::distributed::run(&config.teacher(opts.reward), opts, transport, &shutdown)?;
    println!("{}", serde_json::to_string(&summary)?);
    if !summary.finished {
        let at = summary.checkpoint.map(|c| format!(", checkpoint {}", c.display())).unwrap_or_default();
        return Err(Interrupted(format!("the learner was stopped by a signal at env step {}{at}", summary.env_steps)).into());
    }
    Ok(())
}

/// The zenoh router of run `run`, serving `teachers`, until SIGTERM or SIGINT.
pub fn router(config: &Config, run: &str, teachers: &[String]) -> anyhow::Result<()> {
    let stop = stop_flag()?;
    geonav_transport::zenoh_net::serve_router(&config.transport, run, teachers, &stop)?;
    Ok(())
}
