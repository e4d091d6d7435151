//! `geonav eval`: a policy on a seeded suite, with the same JSON keys for every policy.

use anyhow::bail;
use geonav_baselines::{BionicPolicy, Method};
use geonav_common::config::BaselinesConfig;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::policy::{Oracle, Policy};
use geonav_learner::checkpoint::load_policy;
use std::path::Path;

use crate::cli::{EvalArgs, GlobalArgs};

pub fn run(global: &GlobalArgs, args: EvalArgs) -> anyhow::Result<()> {
    let world = global.world()?;
    let spec = world.env_spec(&args.suite)?;
    if args.tasks == 0 {
        bail!("--tasks must be at least 1");
    }
    let prototype = policy_by_name(&args.policy, spec.obs_dim(), &world.config().baselines)?;
    let tasks = world.tasks(&spec, args.seed, args.tasks)?;
    let episodes = evaluate(&spec, &tasks, || prototype.clone());
    let summary = SuiteSummary::new(&args.suite, &prototype.name(), &episodes);
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_table(&summary);
    }
    Ok(())
}

/// A policy every evaluation command understands: `oracle`, a bionic method
/// (`pso`, `afsa`, `de`, `ga`), or a checkpoint path.
#[derive(Clone)]
pub enum NamedPolicy {
    Oracle(Oracle),
    Bionic(BionicPolicy),
    Network(NetworkPolicy),
}

impl Policy for NamedPolicy {
    fn name(&self) -> String {
        match self {
            NamedPolicy::Oracle(p) => p.name(),
            NamedPolicy::Bionic(p) => p.name(),
            NamedPolicy::Network(p) => p.name(),
        }
    }

    fn act(&mut self, obs: &geonav_common::observation::Observation, env: &geonav_common::NavEnv) -> [f32; 2] {
        match self {
            NamedPolicy::Oracle(p) => p.act(obs, env),
            NamedPolicy::Bionic(p) => p.act(obs, env),
            NamedPolicy::Network(p) => p.act(obs, env),
        }
    }
}

/// Resolves `--policy`: a built-in name or a checkpoint whose observation size must be `obs_dim`.
pub fn policy_by_name(name: &str, obs_dim: usize, baselines: &BaselinesConfig) -> anyhow::Result<NamedPolicy> {
    if name == "oracle" {
        return Ok(NamedPolicy::Oracle(Oracle));
    }
    if let Some(m) = Method::from_name(name) {
        return Ok(NamedPolicy::Bionic(BionicPolicy::new(m, baselines)));
    }
    let path = Path::new(name);
    if !path.exists() {
        bail!("unknown policy {name:?}: not a built-in policy (oracle, pso, afsa, de, ga) and no such checkpoint file or directory");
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
