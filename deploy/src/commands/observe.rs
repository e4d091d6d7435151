//! `geonav observe`: what a policy sees at the start of a suite's tasks, as quantiles of every
//! observation value. It shows where a suite leaves the training range of an observation (for
//! example the log gap norm of `direction_heading` on long tasks, docs/learning.md#long-distances).

use clap::Args;

use anyhow::bail;
use geonav_common::env::NavEnv;
use serde::Serialize;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct ObserveArgs {
    /// The suite: a training region (A, B, C, D), `unknown`, `long` or `atlantic`.
    #[arg(long)]
    pub suite: String,
    /// Number of tasks.
    #[arg(long, default_value_t = 2000)]
    pub tasks: usize,
    /// Suite seed (pick one no evaluation uses when the numbers choose a setting).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The quantiles printed for each observation value.
const QUANTILES: [(&str, f64); 6] = [("min", 0.0), ("p5", 0.05), ("p50", 0.5), ("p95", 0.95), ("p99", 0.99), ("max", 1.0)];

#[derive(Serialize)]
struct ValueQuantiles {
    index: usize,
    quantiles: Vec<(&'static str, f32)>,
}

#[derive(Serialize)]
struct StartObservations {
    suite: String,
    mode: geonav_common::config::ObservationMode,
    tasks: usize,
    seed: u64,
    values: Vec<ValueQuantiles>,
}

pub fn run(global: &GlobalArgs, args: ObserveArgs) -> anyhow::Result<()> {
    if args.tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    let world = global.world()?;
    let spec = world.env_spec(&args.suite)?;
    let tasks = world.tasks(&spec, args.seed, args.tasks)?;
    let mut env = NavEnv::new(spec.clone(), args.seed)?;
    let starts: Vec<Vec<f32>> = tasks.iter().map(|t| env.reset_to(*t).as_slice().to_vec()).collect();
    let values = (0..spec.obs_dim())
        .map(|index| {
            let mut column: Vec<f32> = starts.iter().map(|o| o[index]).collect();
            column.sort_by(f32::total_cmp);
            let at = |q: f64| column[((column.len() - 1) as f64 * q).round() as usize];
            ValueQuantiles { index, quantiles: QUANTILES.iter().map(|&(name, q)| (name, at(q))).collect() }
        })
        .collect();
    let out = StartObservations { suite: args.suite, mode: world.config().observation.mode, tasks: args.tasks, seed: args.seed, values };
    if args.json {
        println!("{}", serde_json::to_string(&out)?);
        return Ok(());
    }
    println!("suite {}, observation {:?}, {} task starts (seed {})", out.suite, out.mode, out.tasks, out.seed);
    println!("{:>5} {}", "value", QUANTILES.iter().map(|(n, _)| format!("{n:>8}")).collect::<String>());
    for v in &out.values {
        println!("{:>5} {}", v.index, v.quantiles.iter().map(|(_, x)| format!("{x:>8.2}")).collect::<String>());
    }
    Ok(())
}
