//! `geonav bench system`: the whole actor-learner loop of one region (region A), as real
//! processes under the supervisor, twice: with updates on (the rate-limited TD3 run; compare
//! its updates per second with `geonav bench td3`) and with updates off (the learner only
//! ingests; env steps per second then show how the actors scale).

use geonav_common::Config;
use geonav_learner::distributed::LearnerSummary;
use serde::Serialize;

use crate::cli::GlobalArgs;
use crate::run::supervise_run;
use crate::topology::Topology;

#[derive(Serialize)]
struct Phase {
    updates: bool,
    env_steps: u64,
    env_steps_per_s: f64,
    updates_per_s: f64,
    mean_policy_lag: f64,
}

#[derive(Serialize)]
struct SystemBench {
    backend: String,
    actors: u32,
    with_updates: Phase,
    without_updates: Phase,
}

fn phase(global: &GlobalArgs, actors: u32, backend: &str, updates: bool, total: u64) -> anyhow::Result<Phase> {
    let mut overrides = global.overrides.clone();
    overrides.extend([
        "system.regions=[\"A\"]".to_string(),
        format!("system.actors_per_region={actors}"),
        format!("system.updates={updates}"),
        format!("transport.backend=\"{backend}\""),
        "td3.learning_starts=1000".into(),
        format!("train.total_timesteps={total}"),
        "train.log_every=1000".into(),
        format!("train.checkpoint_every={}", total + 1),
    ]);
    let config = Config::load(global.config.as_deref(), &overrides)?;
    let dir = tempfile::tempdir()?;
    let name = format!("bench-system-{}-{}", std::process::id(), if updates { "on" } else { "off" });
    let run_dir = dir.path().join(&name);
    std::fs::create_dir_all(&run_dir)?;
    std::fs::write(run_dir.join("config.toml"), config.to_toml())?;
    let topology = Topology::from_config(&config);
    supervise_run(&config, &name, &run_dir, &topology, "localhost", false, false)?;
    let s: LearnerSummary = serde_json::from_slice(&std::fs::read(run_dir.join("A/summary.json"))?)?;
    // With updates on, the rate after the warm-up is the one that matters (the warm-up runs
    // unthrottled).
    let env_steps_per_s = if updates { s.env_steps_per_s_training } else { s.env_steps_per_s };
    Ok(Phase { updates, env_steps: s.env_steps, env_steps_per_s, updates_per_s: s.updates_per_s, mean_policy_lag: s.mean_policy_lag })
}

pub fn run(global: &GlobalArgs, actors: u32, updates: u64, steps: u64, backend: &str, json: bool) -> anyhow::Result<()> {
    crate::run::this_executable()?;
    let _: geonav_common::config::Backend = backend.parse().map_err(anyhow::Error::msg)?;
    anyhow::ensure!((1..=64).contains(&actors), "--actors must be 1..=64");
    let with_updates = phase(global, actors, backend, true, 1000 + updates)?;
    let without_updates = phase(global, actors, backend, false, steps)?;
    let r = SystemBench { backend: backend.into(), actors, with_updates, without_updates };
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        let (a, b) = (&r.with_updates, &r.without_updates);
        println!("system ({backend}, 1 learner, {actors} actor(s)):");
        println!(
            "  updates on:  {:.1} env steps/s after the warm-up, {:.1} updates/s, mean policy lag {:.1} updates",
            a.env_steps_per_s, a.updates_per_s, a.mean_policy_lag
        );
        println!("  updates off: {:.0} env steps/s", b.env_steps_per_s);
    }
    Ok(())
}
