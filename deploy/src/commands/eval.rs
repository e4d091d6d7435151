//! `geonav eval`: a policy on a seeded suite, with the same JSON keys for every policy.

use std::path::{Path, PathBuf};

use clap::Args;

use anyhow::{Context, bail};
use geonav_common::env::EnvSpec;
use geonav_common::evaluate::{evaluate, evaluate_traced};
use geonav_common::excess_path::{ExcessMeans, ExcessPath};
use geonav_common::geo::LonLat;
use geonav_common::metrics::{EpisodeMetrics, SuiteSummary};
use geonav_common::policy::Policy;
use geonav_common::task::Task;
use geonav_report::named_policy::{NamedPolicy, policy_by_name};

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The policy: `oracle`, `parallel` (the map-free parallel-approach controller), a bionic
    /// baseline (`pso`, `afsa`, `de`, `ga`), or a checkpoint (a `.safetensors` file, a run
    /// directory or its `checkpoints/` directory: the newest usable checkpoint).
    #[arg(long)]
    pub policy: String,
    /// The suite: a training region (A, B, C, D), `unknown`, `long` or `atlantic`.
    #[arg(long)]
    pub suite: String,
    /// Number of tasks.
    #[arg(long, default_value_t = 1000)]
    pub tasks: usize,
    /// Suite seed: the same seed gives the same tasks for every policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also decompose the paths' length beyond the straight line (heading error, overshoot,
    /// short steps) over the successful episodes (`excess` in the JSON).
    #[arg(long)]
    pub excess: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write every task's episode to FILE, one JSON object a line, in the suite's order:
    /// `task`, `start`, `goal` and `end` (where the vehicle was at the episode's end: `lon`,
    /// `lat`, degrees), `straight_km`, `outcome`, `success`,
    /// `spl`, `tnt_steps`, `ne_km`, `path_km`, `heading_mae_deg`, `heading_rmse_deg`,
    /// `episodic_return`. Replaces FILE atomically.
    #[arg(long, value_name = "FILE")]
    pub episodes: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: EvalArgs) -> anyhow::Result<()> {
    let world = global.world()?;
    let spec = world.env_spec(&args.suite)?;
    if args.tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    let prototype = policy_by_name(&args.policy, spec.obs_dim(), &world.config().baselines, world.config().motion.max_step_km)?;
    let spec = if prototype.decides_motions() { world.env_spec_for(&args.suite, true)? } else { spec };
    let tasks = world.tasks(&spec, args.seed, args.tasks)?;
    if args.excess {
        return eval_with_excess(&args, &spec, &tasks, &prototype);
    }
    let episodes = match &args.episodes {
        Some(path) => {
            let traced = evaluate_traced(&spec, &tasks, || prototype.clone());
            write_episodes(path, &tasks, &traced)?;
            traced.into_iter().map(|(m, _)| m).collect()
        }
        None => evaluate(&spec, &tasks, || prototype.clone()),
    };
    let summary = SuiteSummary::new(&args.suite, &prototype.name(), &episodes);
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_table(&summary);
    }
    Ok(())
}

/// `geonav eval --excess`: the summary plus the excess-path decomposition of the successful
/// episodes (steps under 1 km count as short).
fn eval_with_excess(args: &EvalArgs, spec: &std::sync::Arc<EnvSpec>, tasks: &[Task], prototype: &NamedPolicy) -> anyhow::Result<()> {
    #[derive(serde::Serialize)]
    struct WithExcess {
        #[serde(flatten)]
        summary: SuiteSummary,
        excess: ExcessMeans,
    }
    let traced = evaluate_traced(spec, tasks, || prototype.clone());
    let episodes: Vec<_> = traced.iter().map(|(m, _)| *m).collect();
    if let Some(path) = &args.episodes {
        write_episodes(path, tasks, &traced)?;
    }
    let summary = SuiteSummary::new(&args.suite, &prototype.name(), &episodes);
    let decomposed: Vec<ExcessPath> = traced
        .iter()
        .zip(tasks)
        .filter(|((m, _), _)| m.success)
        .map(|((_, path), t)| ExcessPath::of(path, t.goal, spec.earth_radius_km, 1.0))
        .collect();
    let excess = ExcessPath::mean(&decomposed);
    if args.json {
        println!("{}", serde_json::to_string(&WithExcess { summary, excess })?);
    } else {
        print_table(&summary);
        let e = &excess;
        println!(
            "excess path over {} successes: straight {:.1} km, flown {:.1} km (+{:.1}): heading {:.1}, overshoot {:.1}, minus final gap {:.1}; {:.1} steps, {:.1} under 1 km",
            e.episodes, e.straight_km, e.path_km, e.excess_km, e.heading_km, e.overshoot_km, e.final_gap_km, e.steps, e.short_steps
        );
    }
    Ok(())
}

/// `--episodes FILE`: each task with its episode's metrics and where the vehicle ended, one
/// JSON line each.
fn write_episodes(path: &Path, tasks: &[Task], episodes: &[(EpisodeMetrics, Vec<LonLat>)]) -> anyhow::Result<()> {
    #[derive(serde::Serialize)]
    struct Line<'a> {
        task: usize,
        start: LonLat,
        goal: LonLat,
        end: LonLat,
        #[serde(flatten)]
        metrics: &'a EpisodeMetrics,
    }
    let mut out = Vec::new();
    for (task, (t, (metrics, visited))) in tasks.iter().zip(episodes).enumerate() {
        let end = visited.last().copied().unwrap_or(t.start);
        serde_json::to_writer(&mut out, &Line { task, start: t.start, goal: t.goal, end, metrics })?;
        out.push(b'\n');
    }
    geonav_common::atomic_file::replace_file(path, &out).with_context(|| format!("--episodes {}", path.display()))?;
    Ok(())
}

pub fn print_table(s: &SuiteSummary) {
    let d = &s.distributions;
    println!("policy {} on suite {} ({} tasks)", s.policy, s.suite, s.tasks);
    println!("  SR  {:>7.1} per mille   SPL {:>7.1} per mille", s.sr_permille, s.spl_permille);
    println!("  {:<18} {:>9} {:>9} {:>9} {:>9}", "metric", "mean", "q1", "median", "q3");
    for (name, x) in [
        ("heading MAE (deg)", &d.heading_mae_deg),
        ("heading RMSE (deg)", &d.heading_rmse_deg),
        ("TNT (steps)", &d.tnt_steps),
        ("NE (km)", &d.ne_km),
    ] {
        println!("  {:<18} {:>9.3} {:>9.3} {:>9.3} {:>9.3}", name, x.mean, x.q1, x.median, x.q3);
    }
    println!("  outcomes: {} success, {} out of map, {} time limit", s.outcomes.success, s.outcomes.out_of_map, s.outcomes.time_limit);
}
