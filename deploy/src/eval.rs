//! `geonav eval`: a policy on a seeded suite, with the same JSON keys for every policy.

use anyhow::bail;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::policy::{Oracle, Policy};

use crate::cli::{EvalArgs, GlobalArgs};

pub fn run(global: &GlobalArgs, args: EvalArgs) -> anyhow::Result<()> {
    let world = global.world()?;
    let spec = world.env_spec(&args.suite)?;
    let make: fn() -> Box<dyn Policy> = match args.policy.as_str() {
        "oracle" => || Box::new(Oracle),
        other => bail!("unknown policy {other:?}; known policies: oracle"),
    };
    if args.tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    let tasks = world.tasks(&spec, args.seed, args.tasks)?;
    let episodes = evaluate(&spec, &tasks, make);
    let summary = SuiteSummary::new(&args.suite, &make().name(), &episodes);
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_table(&summary);
    }
    Ok(())
}

fn print_table(s: &SuiteSummary) {
    let d = &s.distributions;
    println!("policy {} on suite {} ({} tasks)", s.policy, s.suite, s.tasks);
    println!("  SR  {:>7.1} per mille   SPL {:>7.1} per mille", s.sr_permille, s.spl_permille);
    println!("  {:<18} {:>9} {:>9} {:>9} {:>9}", "metric", "mean", "q1", "median", "q3");
    for (name, x) in [("heading MAE (deg)", &d.heading_mae_deg), ("heading RMSE (deg)", &d.heading_rmse_deg), ("TNT (steps)", &d.tnt_steps), ("NE (km)", &d.ne_km)] {
        println!("  {:<18} {:>9.3} {:>9.3} {:>9.3} {:>9.3}", name, x.mean, x.q1, x.median, x.q3);
    }
    println!("  outcomes: {} success, {} out of map, {} time limit", s.outcomes.success, s.outcomes.out_of_map, s.outcomes.time_limit);
}
