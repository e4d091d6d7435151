//! `geonav assess [RUN]`: the impact assessment (`geonav_report::assess`), every method at every
//! world level, written to `--out` (default: the run directory, or `results/assess`).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use geonav_common::World;
use geonav_common::config::WorldLevel;
use geonav_report::assess::{AssessOptions, assess, write_assessment};
use geonav_report::report::{built_in_methods, methods};

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct AssessArgs {
    /// A run directory (`results/<run>`): its teachers and student are assessed too, with its
    /// config (its `config.toml`, unless --config is given).
    pub run: Option<PathBuf>,
    /// The levels, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "L0,L1,L2,L3,L4")]
    pub levels: Vec<WorldLevel>,
    /// The suites, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "unknown,long")]
    pub suites: Vec<String>,
    /// Tasks per suite (default: report.tasks).
    #[arg(long)]
    pub tasks: Option<usize>,
    /// Suite seed (default: report.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Leave out the breakdown at L2 with each source alone.
    #[arg(long)]
    pub no_breakdown: bool,
    /// Output directory of assess.json, assess.md and figures/fig_assess_levels.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: AssessArgs) -> anyhow::Result<()> {
    let source = match &args.run {
        Some(run) => global.source_of_run(run),
        None => global.source(),
    };
    let config = source.load()?;
    let obs_dim = World::new(config.clone())?.env_spec("unknown")?.obs_dim();
    let methods = match &args.run {
        Some(run) => {
            let (teachers, others) = methods(run, &config, obs_dim)?;
            teachers.into_iter().chain(others).collect()
        }
        None => built_in_methods(&config, obs_dim)?,
    };
    let opts = AssessOptions {
        levels: args.levels.clone(),
        suites: args.suites.clone(),
        tasks: args.tasks.unwrap_or(config.report.tasks),
        seed: args.seed.unwrap_or(config.report.seed),
        breakdown: !args.no_breakdown,
    };
    let a = assess(&config, &methods, &opts)?;
    let out = args.out.clone().or_else(|| args.run.clone()).unwrap_or_else(|| PathBuf::from("results/assess"));
    let written = write_assessment(&out, &a).with_context(|| format!("writing the assessment to {}", out.display()))?;
    for p in written {
        println!("{}", p.display());
    }
    Ok(())
}
