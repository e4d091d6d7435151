//! `geonav config show` and `geonav config docs`: the resolved config of the given layers, and
//! the reference of every key (docs/config.md), made from the config types.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use geonav_system::presets::Preset;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct ConfigArgs {
    #[command(subcommand)]
    pub what: ConfigCommand,
}

#[derive(Subcommand, Debug)]
pub enum ConfigCommand {
    /// Print the resolved config (defaults, the preset's layers if one is named, --config,
    /// --set) as TOML, every key.
    Show {
        /// Resolve it over this preset, as `geonav run --preset NAME` does.
        #[arg(long)]
        preset: Option<Preset>,
    },
    /// Print (or write to --out) the configuration reference: every section and key with its
    /// default and meaning, from the config types' doc comments (docs/config.md).
    Docs {
        /// Write it to this file instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

pub fn run(global: &GlobalArgs, args: ConfigArgs) -> anyhow::Result<()> {
    match args.what {
        ConfigCommand::Show { preset } => {
            let layers = preset.map(Preset::layers).unwrap_or_default();
            print!("{}", global.source().load_over(&layers)?.to_toml());
        }
        ConfigCommand::Docs { out: None } => print!("{}", geonav_common::config::reference::markdown()),
        ConfigCommand::Docs { out: Some(path) } => {
            let text = geonav_common::config::reference::markdown();
            geonav_common::atomic_file::replace_file(&path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    Ok(())
}
