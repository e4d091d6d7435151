//! The paper's §2.3 study: DQN trained in one region (the Atlantic, lon -43..-33, lat 10..20),
//! then its greedy policy, trained and untrained (the same seed's network before any update),
//! evaluated in the training region and in an area it never saw (`map.atlantic_unknown` for
//! the Atlantic, the `unknown` suite for a training region). `geonav train --algo dqn` runs it
//! alone; `geonav run` with `dqn.study = true` (preset `full`) runs it into `<run>/dqn/` and
//! puts its table in report.md.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use geonav_common::Config;
use geonav_common::World;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::train_env::TeacherEnv;
use geonav_learner::dqn_policy::{self, DqnPolicy};
use geonav_learner::dqn_train::{DiscreteNav, DqnSummary, train_dqn};
use serde::{Deserialize, Serialize};

/// The study's outcome, `study.json` in its directory.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DqnStudy {
    pub region: String,
    pub unknown_suite: String,
    pub seed: u64,
    pub training: serde_json::Value,
    /// Trained and untrained, in the region and in the unknown area.
    pub evaluations: Vec<SuiteSummary>,
}

/// The suite a policy trained on `region` has never seen.
pub fn unknown_suite_of(region: &str) -> &'static str {
    if region == "atlantic" { "atlantic_unknown" } else { "unknown" }
}

/// Trains DQN on `region` into `out_dir`, evaluates it, writes `study.json` and returns it.
pub fn run(config: &Config, region: &str, out_dir: &Path) -> anyhow::Result<DqnStudy> {
    let world = World::new(config.clone())?;
    let cfg = &config.dqn;
    let seed = config.train.seed;
    let mut env = DiscreteNav::new(TeacherEnv::new(&world, &config.train, region, seed)?, cfg);
    let (dqn, summary): (_, DqnSummary) = train_dqn(&mut env, cfg, seed, out_dir, config.train.tensorboard)?;
    let untrained = dqn_policy::load(&out_dir.join("dqn_untrained.safetensors"), cfg, dqn.q.obs_dim())?;
    let unknown = unknown_suite_of(region);
    let mut evaluations = Vec::new();
    for suite in [region, unknown] {
        let spec = world.env_spec(suite)?;
        let tasks = world.tasks(&spec, config.report.seed, cfg.eval_tasks)?;
        for (label, q) in [("DQN trained", &dqn.q), ("DQN untrained", &untrained)] {
            let policy = DqnPolicy::new(q.clone(), cfg, label);
            evaluations.push(SuiteSummary::new(suite, label, &evaluate(&spec, &tasks, || policy.clone())));
        }
    }
    let study = DqnStudy {
        region: region.to_string(),
        unknown_suite: unknown.to_string(),
        seed,
        training: serde_json::to_value(&summary)?,
        evaluations,
    };
    let path = out_dir.join("study.json");
    geonav_common::atomic_file::write_atomic(&path, &[serde_json::to_string_pretty(&study)?.as_bytes()])
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(study)
}

/// The study of `dir`: read from its `study.json` when a finished one is there, else run.
pub fn run_or_read(config: &Config, region: &str, dir: &Path) -> anyhow::Result<DqnStudy> {
    let path = dir.join("study.json");
    match std::fs::read(&path) {
        Ok(bytes) => serde_json::from_slice(&bytes).with_context(|| format!("reading {}", path.display())),
        Err(_) => run(config, region, dir),
    }
}

/// The study as a markdown table: SR / SPL per mille, heading MAE, TNT and the outcomes of
/// each policy in each suite.
pub fn markdown(study: &DqnStudy, config: &Config) -> String {
    let c = &config.dqn;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "DQN (`[dqn]`: replay {}, {} env steps, learning rate {}, an update every {} env steps, the target copied every {}, \
         {} target; seed {}; {} actions: turns {:?} of the yaw limit x steps {:?} km) trained in `{}`, evaluated on {} tasks \
         of `{}` and of `{}`, which it never saw. Untrained: the same seed's network before any update.\n",
        c.buffer_size,
        c.total_timesteps,
        c.learning_rate,
        c.train_freq,
        c.target_update_interval,
        if c.double { "double-DQN" } else { "DQN" },
        study.seed,
        c.actions(),
        c.turns,
        c.steps_km,
        study.region,
        c.eval_tasks,
        study.region,
        study.unknown_suite
    );
    let _ = writeln!(s, "| policy | suite | SR ‰ | SPL ‰ | heading MAE ° | TNT | success / off the map / time limit |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for e in &study.evaluations {
        let o = &e.outcomes;
        let _ = writeln!(
            s,
            "| {} | {} | {:.0} | {:.0} | {:.1} | {:.1} | {} / {} / {} |",
            e.policy, e.suite, e.sr_permille, e.spl_permille, e.heading_mae_deg, e.tnt_steps, o.success, o.out_of_map, o.time_limit
        );
    }
    s
}
