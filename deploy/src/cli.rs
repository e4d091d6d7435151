//! The command line's top: the global options and the list of subcommands. Each subcommand's
//! arguments and what it does are in `commands/<name>.rs`.

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use geonav_common::config::ConfigSource;
use geonav_common::{Config, World};

use crate::commands::assess::AssessArgs;
use crate::commands::bench::BenchArgs;
use crate::commands::chaos::ChaosArgs;
use crate::commands::config::ConfigArgs;
use crate::commands::credentials::CredentialsArgs;
use crate::commands::distill::DistillArgs;
use crate::commands::eval::EvalArgs;
use crate::commands::export::ExportArgs;
use crate::commands::field::FieldArgs;
use crate::commands::observe::ObserveArgs;
use crate::commands::plot::PlotArgs;
use crate::commands::report::ReportArgs;
use crate::commands::roles::{ActorArgs, LearnerArgs, RouterArgs};
use crate::commands::run::RunArgs;
use crate::commands::train::TrainArgs;
use crate::commands::up::UpArgs;

#[derive(Parser, Debug)]
#[command(name = "geonav", version, about = "Geomagnetic navigation with TD3 and multi-teacher policy distillation")]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every subcommand takes.
#[derive(Args, Debug, Clone)]
pub struct GlobalArgs {
    /// A TOML config file (see docs/config.md); unknown keys are errors. Repeatable: each file
    /// is a layer over the ones before (e.g. `--config configs/tuned.toml --config mine.toml`),
    /// before or after the subcommand.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Vec<std::path::PathBuf>,
    /// Override one config key, e.g. `--set reward.alpha=20` (repeatable, before or after the
    /// subcommand: every one counts, in the order given).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Debug logging (or set RUST_LOG).
    #[arg(long, short, global = true)]
    pub verbose: bool,
}

impl GlobalArgs {
    /// Where the config comes from: `--config` and `--set`.
    pub fn source(&self) -> ConfigSource {
        ConfigSource { files: self.config.clone(), overrides: self.overrides.clone() }
    }

    /// Where a command on a run takes its config: `--config` when given, else the run's own
    /// `config.toml`; `--set` on top either way.
    pub fn source_of_run(&self, run_dir: &std::path::Path) -> ConfigSource {
        let mut source = self.source();
        if source.files.is_empty() {
            source.files.push(run_dir.join("config.toml"));
        }
        source
    }

    /// The validated config.
    pub fn config(&self) -> anyhow::Result<Config> {
        Ok(self.source().load()?)
    }

    /// The world of the validated config.
    pub fn world(&self) -> anyhow::Result<World> {
        World::new(self.config()?).context("setting up the world")
    }
}

impl Cli {
    /// Parses the command line as clap does, then keeps every `--config` and `--set` given.
    /// Clap keeps a global option's values from one level only: those after the subcommand
    /// replace those before it, so `geonav --set a=1 eval --set b=2` would lose `a=1` without
    /// a word. Here every occurrence counts, in the order typed: each a layer over the ones
    /// before, the same as when all of them follow the subcommand.
    pub fn parse_keeping_every_layer<I, T>(args: I) -> Self
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
        let mut cli = Self::parse_from(&args);
        let files = occurrences(&args, "--config");
        cli.global.config = keep_every(std::mem::take(&mut cli.global.config), files.into_iter().map(Into::into).collect());
        let overrides: Vec<String> = occurrences(&args, "--set").into_iter().filter_map(|v| v.into_string().ok()).collect();
        cli.global.overrides = keep_every(std::mem::take(&mut cli.global.overrides), overrides);
        cli
    }
}

/// The values of every `NAME VALUE` and `NAME=VALUE` in `args`, in order (none after `--`).
fn occurrences(args: &[std::ffi::OsString], name: &str) -> Vec<std::ffi::OsString> {
    let mut out = Vec::new();
    let mut it = args.iter().skip(1);
    while let Some(arg) = it.next() {
        let Some(text) = arg.to_str() else { continue };
        if text == "--" {
            break;
        }
        if text == name {
            out.extend(it.next().cloned());
        } else if let Some(value) = text.strip_prefix(name).and_then(|rest| rest.strip_prefix('=')) {
            out.push(value.into());
        }
    }
    out
}

/// `typed` (every occurrence on the line) where clap's `parsed` values are the last of them, as
/// when some were given before the subcommand and replaced; else `parsed`.
fn keep_every<T: PartialEq>(parsed: Vec<T>, typed: Vec<T>) -> Vec<T> {
    if typed.len() > parsed.len() && typed.ends_with(&parsed) { typed } else { parsed }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The geomagnetic field at a point, or (`field map`) the field over the map as a figure.
    Field(FieldArgs),
    /// The resolved config (`config show`), or the reference of every key (`config docs`).
    Config(ConfigArgs),
    /// Score a policy on a seeded task suite.
    Eval(EvalArgs),
    /// What a policy sees at the start of a suite's tasks: quantiles of every observation value.
    Observe(ObserveArgs),
    /// Train one agent in one region, in this process: TD3 (the paper's serial loop), or DQN
    /// (`--algo dqn`, the paper's §2.3 study, evaluated trained and untrained).
    Train(TrainArgs),
    /// Figures from logs.
    Plot(PlotArgs),
    /// Benchmarks.
    Bench(BenchArgs),
    /// Run the whole system on this machine: a learner and its actors per region, as separate
    /// processes, supervised (restarts with backoff, clean stop on Ctrl-C), with one progress
    /// display; then the distilled student and the report. Outputs in results/<run>/.
    Run(RunArgs),
    /// Start and supervise this host's processes of a multi-host topology (the same topology
    /// file, config and run name on every host; zenoh between them). The distiller's host
    /// then distils the student and writes the report. Run it again to continue.
    Up(UpArgs),
    /// A seeded random mix of faults (kill -9 actors and learners, pause learners) against a
    /// running run, then one account line: faults injected, batches produced, ingested, lost,
    /// duplicates, longest restart.
    Chaos(ChaosArgs),
    /// An embedded zenoh router (what `geonav up` starts on the host of a topology's
    /// `[router]`): routes between clients until SIGTERM.
    Router(RouterArgs),
    /// Make a test CA, a certificate and key per zenoh user (the router, each teacher's
    /// learner and actors) and a password file, for local use of
    /// `[transport.zenoh.security]`; prints the config table that uses them.
    Credentials(CredentialsArgs),
    /// One actor process: steps envs of its region and streams experience to its learner
    /// (what `geonav run` starts; usable on its own with the same --config).
    Actor(ActorArgs),
    /// One learner process: trains TD3 on its region's experience, publishes weights.
    Learner(LearnerArgs),
    /// Distil the teachers of a run into one student (TD3-STEPD).
    Distill(DistillArgs),
    /// Evaluate every method of a run on the same tasks and write report.md, results.json and
    /// the figures (the last stage of `geonav run`).
    Report(ReportArgs),
    /// The impact assessment: every method (a run's teachers and student too, given the run) at
    /// every world level L0-L4 on the unknown and long suites, and at L2 with each disturbance
    /// alone: assess.md, assess.json and a figure of SR and NE against the level.
    Assess(AssessArgs),
    /// Write a policy in another framework's layout (`--format torch`: PyTorch's `nn.Linear`
    /// names and `[out, in]` weights, with the observation and motion settings of --config).
    Export(ExportArgs),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_config_and_set_counts_before_and_after_the_subcommand_in_the_order_typed() {
        let cli = Cli::parse_keeping_every_layer([
            "geonav",
            "--config",
            "a.toml",
            "--set",
            "world.level=L2",
            "eval",
            "--policy",
            "oracle",
            "--suite",
            "unknown",
            "--config=b.toml",
            "--set",
            "report.tasks=5",
            "--set=train.seed=3",
        ]);
        assert_eq!(cli.global.config, [std::path::PathBuf::from("a.toml"), "b.toml".into()]);
        assert_eq!(cli.global.overrides, ["world.level=L2", "report.tasks=5", "train.seed=3"]);
        // One side only: as clap gives them.
        for args in [
            &["geonav", "--set", "a.b=1", "--set", "c.d=2", "eval", "--policy", "oracle", "--suite", "A"][..],
            &["geonav", "eval", "--policy", "oracle", "--suite", "A", "--set", "a.b=1", "--set", "c.d=2"][..],
        ] {
            let cli = Cli::parse_keeping_every_layer(args.iter().copied());
            assert_eq!(cli.global.overrides, ["a.b=1", "c.d=2"], "{args:?}");
            assert!(cli.global.config.is_empty());
        }
    }

    #[test]
    fn a_nested_subcommands_layers_count_too() {
        let cli = Cli::parse_keeping_every_layer(["geonav", "--set", "a.b=1", "bench", "env", "--set", "world.level=L2"]);
        assert_eq!(cli.global.overrides, ["a.b=1", "world.level=L2"]);
    }
}
