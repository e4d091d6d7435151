//! `geonav train`: one TD3 agent in one region, in this process; then its reward curve and an
//! evaluation on the region's suite of the policy `train.teacher` picks (the best on the
//! validation set, when `train.eval_every` evaluated it, else the final one).

use clap::Args;

use std::path::PathBuf;

use anyhow::Context;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::{RewardMode, override_arg};
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_learner::evaluation::teacher_policy;
use geonav_learner::teacher::{default_run_dir, train_teacher};
use geonav_learner::train::TrainOptions;
use geonav_learner::watch::Unwatched;
use geonav_report::curves::{Curve, draw_reward_curves, read_episodes_csv};
use serde::Serialize;

use crate::cli::GlobalArgs;
use geonav_report::named_policy::policy_by_name;

use crate::commands::eval::print_table;

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Training region (a suite name: A, B, C, D, or any other suite, e.g. `atlantic`).
    #[arg(long)]
    pub region: String,
    /// The algorithm: td3 (the paper's, `[td3]`) or dqn (the §2.3 study, `[dqn]`).
    #[arg(long, value_enum, default_value_t = Algo::Td3)]
    pub algo: Algo,
    /// Reward design: sparse (TD3-SR), extrinsic (TD3-ER), shaped (TD3-ST). Default: reward.mode.
    #[arg(long)]
    pub reward: Option<String>,
    /// Env steps (default: train.total_timesteps).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Run seed (default: train.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default: results/train-<region>-<reward>-s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue from the newest usable checkpoint in --out.
    #[arg(long)]
    pub resume: bool,
    /// Tasks of the region's suite to evaluate the final policy on (0: skip; default 1000;
    /// with --algo dqn, per suite of the study, default dqn.eval_tasks).
    #[arg(long)]
    pub eval_tasks: Option<usize>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The learning algorithm of `geonav train`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algo {
    Td3,
    Dqn,
}

#[derive(Serialize)]
struct Report {
    out_dir: PathBuf,
    region: String,
    reward: RewardMode,
    train: geonav_learner::TrainSummary,
    eval: Option<SuiteSummary>,
}

pub fn run(global: &GlobalArgs, args: TrainArgs) -> anyhow::Result<()> {
    if args.algo == Algo::Dqn {
        return run_dqn(global, args);
    }
    let mut overrides = Vec::new();
    if let Some(r) = &args.reward {
        overrides.push(override_arg("reward.mode", r));
    }
    if let Some(s) = args.steps {
        overrides.push(override_arg("train.total_timesteps", &s));
    }
    if let Some(s) = args.seed {
        overrides.push(override_arg("train.seed", &s));
    }
    let config = global.source().with_overrides(overrides).load()?;
    geonav_common::runtime::configure(config.train.threads, config.train.flush_denormals);
    let world = geonav_common::World::new(config.clone())?;
    let mode = config.reward.mode;
    let mode_name = mode.name();
    let out_dir = args.out.clone().unwrap_or_else(|| default_run_dir(&config.teacher(None), &args.region));
    let opts = TrainOptions { out_dir: out_dir.clone(), resume: args.resume, progress: !args.json };
    let summary = train_teacher(&config.teacher(None), &world, &args.region, &opts, &mut Unwatched)?;

    let episodes = read_episodes_csv(&out_dir.join("episodes.csv"))?;
    let curve = Curve { label: format!("TD3 {mode_name}, region {}", args.region), points: episodes };
    draw_reward_curves(&out_dir.join("reward_curve.png"), &[curve], &format!("Region {}: reward curve", args.region), 100)?;

    let eval_tasks = args.eval_tasks.unwrap_or(1000);
    let eval = if eval_tasks > 0 {
        let spec = world.env_spec(&args.region)?;
        let chosen = teacher_policy(&out_dir, config.train.teacher);
        let policy = policy_by_name(
            chosen.to_str().context("output path is not UTF-8")?,
            spec.obs_dim(),
            &config.baselines,
            config.motion.max_step_km,
        )?;
        let tasks = world.tasks(&spec, 0, eval_tasks)?;
        Some(SuiteSummary::new(&args.region, &format!("TD3 {mode_name}"), &evaluate(&spec, &tasks, || policy.clone())))
    } else {
        None
    };
    let report = Report { out_dir: out_dir.clone(), region: args.region.clone(), reward: mode, train: summary, eval };
    replace_file(&out_dir.join("train_report.json"), serde_json::to_string_pretty(&report)?.as_bytes())?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        let t = &report.train;
        println!(
            "trained {} steps ({} updates, {} episodes) in {:.0} s ({:.0} steps/s); first success at episode {} (under the policy: {}); SR over the last {} episodes {:.0} per mille",
            t.env_steps,
            t.updates,
            t.episodes,
            t.wall_s,
            t.steps_per_s,
            t.first_success_episode.map_or("never".into(), |e| e.to_string()),
            t.first_policy_success_episode.map_or("never".into(), |e| e.to_string()),
            config.train.success_window,
            1000.0 * t.recent_success_rate
        );
        if let Some(e) = &report.eval {
            print_table(e);
        }
        println!("outputs in {}", out_dir.display());
    }
    Ok(())
}

/// `geonav train --algo dqn`: the §2.3 study (crate::dqn_study) on `--region`.
fn run_dqn(global: &GlobalArgs, args: TrainArgs) -> anyhow::Result<()> {
    anyhow::ensure!(!args.resume, "--resume: a DQN run (seconds long) has no checkpoints to resume from; run it again");
    anyhow::ensure!(args.reward.is_none(), "--reward: DQN trains with reward.mode; set it with --set reward.mode=...");
    let mut overrides = Vec::new();
    if let Some(s) = args.steps {
        overrides.push(override_arg("dqn.total_timesteps", &s));
    }
    if let Some(s) = args.seed {
        overrides.push(override_arg("train.seed", &s));
    }
    let mut config = global.source().with_overrides(overrides).load()?;
    if let Some(n) = args.eval_tasks {
        anyhow::ensure!(n > 0, "--eval-tasks 0: the DQN study is its evaluation; give at least 1");
        config.dqn.eval_tasks = n;
    }
    geonav_common::runtime::configure(config.train.threads, config.train.flush_denormals);
    let out_dir = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("results/train-{}-dqn-s{}", args.region, config.train.seed)));
    let study = geonav_report::dqn_study::run(&config, &args.region, &out_dir)?;
    if args.json {
        println!("{}", serde_json::to_string(&study)?);
    } else {
        print!("{}", geonav_report::dqn_study::markdown(&study, &config));
        println!("outputs in {}", out_dir.display());
    }
    Ok(())
}
