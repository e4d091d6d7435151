//! `geonav run`: the whole system on this machine (`geonav_system::run`).

use std::path::PathBuf;

use clap::Args;
use geonav_system::presets::Preset;
use geonav_system::run::RunOptions;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The preset under --config and --set (configs/presets/<preset>.toml): smoke, quick,
    /// full, paper, residual or robust.
    #[arg(long, default_value = "quick")]
    pub preset: Preset,
    /// The transport: ipc (iceoryx2 shared memory) or zenoh (TCP). Default: transport.backend.
    #[arg(long)]
    pub transport: Option<String>,
    /// The run's name (default: <preset>-<date>-<time>); outputs go to <results>/<name>/.
    #[arg(long)]
    pub name: Option<String>,
    /// Where runs are written.
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// A topology file (see docs/system.md); default: a learner and system.actors_per_region
    /// actors for each of system.regions.
    #[arg(long, value_name = "FILE")]
    pub topology: Option<PathBuf>,
    /// Continue the run --name from its checkpoints, with the config it was started with.
    #[arg(long)]
    pub resume: bool,
    /// Run N seeds one after another (train.seed, train.seed + 1, ...), each a whole run in
    /// <results>/<name>/s<seed>/, then write the report over them (<results>/<name>/aggregate.md).
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// No progress display; print the final summary as one JSON object (with --seeds: one per
    /// seed, then the aggregate report's).
    #[arg(long)]
    pub json: bool,
}

pub fn run(global: &GlobalArgs, args: RunArgs) -> anyhow::Result<()> {
    let transport = args.transport.as_deref().map(str::parse).transpose().map_err(anyhow::Error::msg)?;
    geonav_system::run::run(RunOptions {
        config: global.source(),
        preset: args.preset,
        transport,
        name: args.name,
        results: args.results,
        topology: args.topology,
        resume: args.resume,
        seeds: args.seeds,
        json: args.json,
    })
}
