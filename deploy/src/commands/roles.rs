//! `geonav actor`, `geonav learner` and `geonav router`: the role processes the supervisor
//! starts (`geonav_system::roles`).

use std::path::PathBuf;

use clap::Args;
use geonav_actor::ActorOptions;
use geonav_learner::distributed::LearnerOptions;
use geonav_system::roles::reward_by_name;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct ActorArgs {
    /// The run's name (its key space: processes of other runs are never seen).
    #[arg(long)]
    pub run: String,
    /// The actor's region.
    #[arg(long)]
    pub region: String,
    /// The actor's index within its region.
    #[arg(long, default_value_t = 0)]
    pub index: u32,
    /// An ablation teacher's reward, sparse or extrinsic (default: reward.mode).
    #[arg(long)]
    pub reward: Option<String>,
    /// This process replaces an earlier one of the same actor (the supervisor passes it on a
    /// restart and on every start of a resumed run): it draws tasks and exploration noise of
    /// its own instead of flying the first life's again.
    #[arg(long)]
    pub restarted: bool,
}

#[derive(Args, Debug)]
pub struct LearnerArgs {
    /// The run's name.
    #[arg(long)]
    pub run: String,
    /// The learner's region.
    #[arg(long)]
    pub region: String,
    /// Output directory (logs, checkpoints, status.json, summary.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the newest usable checkpoint in --out (a fresh start if there is none).
    #[arg(long)]
    pub resume: bool,
    /// Grant no credits until this many actors have joined (or system.join_grace_ms passed).
    #[arg(long, default_value_t = 0)]
    pub expect_actors: u32,
    /// An ablation teacher's reward, sparse or extrinsic (default: reward.mode).
    #[arg(long)]
    pub reward: Option<String>,
}

#[derive(Args, Debug)]
pub struct RouterArgs {
    /// The run whose keys it routes (and guards, with access control on).
    #[arg(long)]
    pub run: String,
    /// The teachers whose processes it serves, comma-separated (`A,B,A-sparse`): the subjects
    /// of its access rules.
    #[arg(long, value_delimiter = ',', required = true)]
    pub teachers: Vec<String>,
}

pub fn actor(global: &GlobalArgs, args: ActorArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    let opts = ActorOptions {
        run: args.run,
        region: args.region,
        index: args.index,
        reward: reward_by_name(args.reward.as_deref())?,
        restarted: args.restarted,
    };
    geonav_system::roles::actor(&config, &opts)
}

pub fn learner(global: &GlobalArgs, args: LearnerArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    let opts = LearnerOptions {
        run: args.run,
        region: args.region,
        out_dir: args.out,
        resume: args.resume,
        expected_actors: args.expect_actors,
        reward: reward_by_name(args.reward.as_deref())?,
    };
    geonav_system::roles::learner(&config, &opts)
}

pub fn router(global: &GlobalArgs, args: RouterArgs) -> anyhow::Result<()> {
    geonav_system::roles::router(&global.config()?, &args.run, &args.teachers)
}
