//! `geonav eval`: a policy on a seeded suite, with the same JSON keys for every policy.

use anyhow::bail;
use geonav_baselines::{BionicPolicy, Method, ParallelApproach, TrialFlight};
use geonav_common::config::{BaselinesConfig, Sensing};
use geonav_common::env::EnvSpec;
use geonav_common::evaluate::{evaluate, evaluate_traced};
use geonav_common::excess_path::{ExcessMeans, ExcessPath};
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::policy::{Oracle, Policy};
use geonav_common::task::Task;
use std::path::Path;

use crate::cli::{EvalArgs, GlobalArgs};

pub fn run(global: &GlobalArgs, args: EvalArgs) -> anyhow::Result<()> {
    let world = global.world()?;
    let spec = world.env_spec(&args.suite)?;
    if args.tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    let prototype = policy_by_name(&args.policy, spec.obs_dim(), &world.config().baselines)?;
    let spec = if prototype.decides_motions() { world.env_spec_for(&args.suite, true)? } else { spec };
    let tasks = world.tasks(&spec, args.seed, args.tasks)?;
    if args.excess {
        return eval_with_excess(&args, &spec, &tasks, &prototype);
    }
    let episodes = evaluate(&spec, &tasks, || prototype.clone());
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

/// A policy every evaluation command understands: `oracle`, a bionic method (`pso`, `afsa`,
/// `de`, `ga`, sensing as `baselines.sensing` says; `pso+map` and so on always with map
/// look-ahead), the map-free parallel-approach controller (`parallel`), or a checkpoint path.
#[derive(Clone)]
pub enum NamedPolicy {
    Oracle(Oracle),
    Bionic(BionicPolicy),
    TrialFlight(TrialFlight),
    Parallel(ParallelApproach),
    Network(NetworkPolicy),
}

impl NamedPolicy {
    /// A method that decides a heading and a step length (everything but a network): it is
    /// evaluated with actions that name the motion itself ([`geonav_common::World::env_spec_for`]).
    pub fn decides_motions(&self) -> bool {
        !matches!(self, NamedPolicy::Network(_))
    }
}

impl Policy for NamedPolicy {
    fn name(&self) -> String {
        match self {
            NamedPolicy::Oracle(p) => p.name(),
            NamedPolicy::Bionic(p) => p.name(),
            NamedPolicy::TrialFlight(p) => p.name(),
            NamedPolicy::Parallel(p) => p.name(),
            NamedPolicy::Network(p) => p.name(),
        }
    }

    fn reset(&mut self) {
        match self {
            NamedPolicy::Oracle(p) => p.reset(),
            NamedPolicy::Bionic(p) => p.reset(),
            NamedPolicy::TrialFlight(p) => p.reset(),
            NamedPolicy::Parallel(p) => p.reset(),
            NamedPolicy::Network(p) => p.reset(),
        }
    }

    fn act(&mut self, obs: &geonav_common::observation::Observation, env: &geonav_common::NavEnv) -> [f32; 2] {
        match self {
            NamedPolicy::Oracle(p) => p.act(obs, env),
            NamedPolicy::Bionic(p) => p.act(obs, env),
            NamedPolicy::TrialFlight(p) => p.act(obs, env),
            NamedPolicy::Parallel(p) => p.act(obs, env),
            NamedPolicy::Network(p) => p.act(obs, env),
        }
    }
}

/// Resolves `--policy`: a built-in name or a checkpoint whose observation size must be `obs_dim`.
pub fn policy_by_name(name: &str, obs_dim: usize, baselines: &BaselinesConfig) -> anyhow::Result<NamedPolicy> {
    if name == "oracle" {
        return Ok(NamedPolicy::Oracle(Oracle));
    }
    if let Some(m) = name.strip_suffix("+map").and_then(Method::from_name) {
        return Ok(NamedPolicy::Bionic(BionicPolicy::new(m, baselines)));
    }
    if let Some(m) = Method::from_name(name) {
        return Ok(match baselines.sensing {
            Sensing::MapFree => NamedPolicy::TrialFlight(TrialFlight::new(m, baselines)),
            Sensing::MapLookahead => NamedPolicy::Bionic(BionicPolicy::new(m, baselines)),
        });
    }
    if name == "parallel" {
        return Ok(NamedPolicy::Parallel(ParallelApproach::new(baselines)));
    }
    let path = Path::new(name);
    if !path.exists() {
        bail!(
            "unknown policy {name:?}: not a built-in policy (oracle, parallel, pso, afsa, de, ga, pso+map, afsa+map, de+map, ga+map) and no such checkpoint file or directory"
        );
    }
    let (net, file) = load_policy(path)?;
    if net.shape.obs_dim != obs_dim {
        bail!(
            "checkpoint {} observes {} values, the configured observation has {obs_dim} (check observation.mode)",
            file.display(),
            net.shape.obs_dim
        );
    }
    Ok(NamedPolicy::Network(NetworkPolicy { name: name.to_string(), snapshot: net.snapshot()? }))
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
