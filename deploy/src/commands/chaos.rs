//! `geonav chaos`: faults against a running run (`geonav_system::chaos`).

use std::path::PathBuf;

use clap::Args;
use geonav_system::chaos::{ChaosOptions, FaultPlan};

#[derive(Args, Debug)]
pub struct ChaosArgs {
    /// The running run's directory (`results/<run>`, with its `processes.json`).
    #[arg(long)]
    pub run: PathBuf,
    /// How long to inject faults (it stops earlier when the run ends).
    #[arg(long, default_value_t = 1.0)]
    pub minutes: f64,
    /// Seed of the fault sequence.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Mean seconds between faults.
    #[arg(long, default_value_t = 5.0)]
    pub every_s: f64,
    /// Keep going until the run ends (its `run_summary.json`), through every stage, instead of
    /// stopping after --minutes; then check each teacher's budget.
    #[arg(long)]
    pub until_done: bool,
    /// A fault plan instead of the random mix: this many kill -9 of actors (with the other
    /// plan options; kinds not named are not injected).
    #[arg(long, value_name = "N")]
    pub actor_kills: Option<u64>,
    /// Planned kill -9 of learners.
    #[arg(long, value_name = "N")]
    pub learner_kills: Option<u64>,
    /// Planned SIGSTOP of learners (1-10 s each, then SIGCONT).
    #[arg(long, value_name = "N")]
    pub learner_pauses: Option<u64>,
    /// Planned kill -9 of the distiller (during distillation; only the random mix leaves it
    /// alone).
    #[arg(long, value_name = "N")]
    pub distiller_kills: Option<u64>,
    /// Least seconds between two distiller kills (so that it checkpoints in between).
    #[arg(long, default_value_t = 15.0)]
    pub distiller_every_s: f64,
    /// The run directory whose learners' progress paces a plan (default: --run): the teacher
    /// stage's faults are spread over its budget, never ahead of the learners' mean share of
    /// env steps done. A rollout host of a multi-host run names the learners' host's directory
    /// (or a copy of it); without any learner status the plan is not paced.
    #[arg(long, value_name = "RUN_DIR")]
    pub progress_from: Option<PathBuf>,
    /// Print the account as one JSON object.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: ChaosArgs) -> anyhow::Result<()> {
    geonav_system::chaos::run(ChaosOptions {
        run: args.run,
        minutes: args.minutes,
        seed: args.seed,
        every_s: args.every_s,
        until_done: args.until_done,
        plan: FaultPlan {
            actor_kills: args.actor_kills,
            learner_kills: args.learner_kills,
            learner_pauses: args.learner_pauses,
            distiller_kills: args.distiller_kills,
        },
        distiller_every_s: args.distiller_every_s,
        progress_from: args.progress_from,
        json: args.json,
    })
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use crate::cli::{Cli, Command};

    #[test]
    fn plan_options_parse_into_the_plan_and_none_means_the_random_mix() {
        let cli = Cli::parse_from(["geonav", "chaos", "--run", "r", "--actor-kills", "3", "--distiller-kills", "1"]);
        let Command::Chaos(args) = cli.command else { panic!("not chaos") };
        assert_eq!((args.actor_kills, args.learner_kills, args.distiller_kills), (Some(3), None, Some(1)));
        let cli = Cli::parse_from(["geonav", "chaos", "--run", "r"]);
        let Command::Chaos(args) = cli.command else { panic!("not chaos") };
        assert_eq!((args.actor_kills, args.learner_kills, args.learner_pauses, args.distiller_kills), (None, None, None, None));
    }
}
