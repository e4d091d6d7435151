//! `geonav up`: one host's share of a multi-host run (`geonav_system::up`).

use std::path::PathBuf;

use clap::Args;
use geonav_system::presets::Preset;
use geonav_system::up::UpOptions;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct UpArgs {
    /// The topology file (docs/system.md#several-hosts): the same file on every host.
    #[arg(long, value_name = "FILE")]
    pub topology: PathBuf,
    /// This host: a name in the topology's [hosts] (or `localhost` without one).
    #[arg(long)]
    pub host: String,
    /// The preset under --config and --set (as for `geonav run`).
    #[arg(long, default_value = "quick")]
    pub preset: Preset,
    /// The run's name, the same on every host (default: the topology file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Where this host writes the run.
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// Check the config and topology, print the processes this host would start with their
    /// command lines, and exit.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress display; print the final summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

pub fn run(global: &GlobalArgs, args: UpArgs) -> anyhow::Result<()> {
    geonav_system::up::run(UpOptions {
        config: global.source(),
        preset: args.preset,
        topology: args.topology,
        host: args.host,
        name: args.name,
        results: args.results,
        dry_run: args.dry_run,
        json: args.json,
    })
}
