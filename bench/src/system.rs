//! `geonav bench system`: the actor-learner loop as real processes under the supervisor.
//!
//! - One teacher (the default, region A): twice, with updates on (the rate-limited TD3 run;
//!   compare its updates per second with `geonav bench td3`) and with updates off (the learner
//!   only ingests; env steps per second then show how the actors scale).
//! - `--teachers N` (2-4): N teachers of the `quick` preset at once, as `geonav run` trains
//!   them, then N concurrent `geonav bench td3` processes on the same machine: the sum of the
//!   learners' updates per second over the sum of the benches' is the system's efficiency at
//!   full load.

use geonav_common::Config;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::override_arg;
use geonav_learner::distributed::LearnerSummary;
use serde::Serialize;

use geonav_common::config::ConfigSource;
use geonav_system::presets::Preset;
use geonav_system::run::supervise_run;
use geonav_system::supervisor::Ending;
use geonav_system::topology::Topology;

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

#[derive(Serialize)]
struct TeachersBench {
    backend: String,
    teachers: usize,
    /// Each learner's updates per second (after its warm-up), in region order.
    learner_updates_per_s: Vec<f64>,
    learners_total_updates_per_s: f64,
    /// Each concurrent `bench td3` process's updates per second.
    bench_updates_per_s: Vec<f64>,
    benches_total_updates_per_s: f64,
    /// learners_total / benches_total.
    efficiency: f64,
}

/// The regions of a `--teachers N` run.
const REGIONS: [&str; 4] = ["A", "B", "C", "D"];

/// Runs the teachers of `regions` under the supervisor in a temporary run and returns their
/// learners' summaries.
fn supervised(config: &Config, label: &str, regions: &[&str]) -> anyhow::Result<Vec<LearnerSummary>> {
    let dir = tempfile::tempdir()?;
    let name = format!("bench-system-{}-{label}", std::process::id());
    let run_dir = dir.path().join(&name);
    std::fs::create_dir_all(&run_dir)?;
    replace_file(&run_dir.join("config.toml"), config.to_toml().as_bytes())?;
    let topology = Topology::from_config(config);
    let (ending, _) = supervise_run(config, &name, &run_dir, &topology, "localhost", false, false)?;
    anyhow::ensure!(ending == Ending::Finished, "the benchmark run did not finish ({ending:?})");
    regions.iter().map(|r| Ok(serde_json::from_slice(&std::fs::read(run_dir.join(r).join("summary.json"))?)?)).collect()
}

/// `source` with the overrides that make a run of `total` env steps with a 1,000-step warm-up
/// and no checkpoint.
fn budgeted(source: &ConfigSource, backend: &str, total: u64) -> ConfigSource {
    source.with_overrides([
        override_arg("transport.backend", &backend),
        override_arg("td3.learning_starts", &1000),
        override_arg("train.total_timesteps", &total),
        override_arg("train.log_every", &1000),
        override_arg("train.checkpoint_every", &(total + 1)),
    ])
}

fn phase(source: &ConfigSource, actors: u32, backend: &str, updates: bool, total: u64) -> anyhow::Result<Phase> {
    let config = budgeted(source, backend, total)
        .with_overrides([
            override_arg("system.regions", &["A"]),
            override_arg("system.actors_per_region", &actors),
            override_arg("system.updates", &updates),
        ])
        .load()?;
    let s = supervised(&config, if updates { "on" } else { "off" }, &["A"])?.remove(0);
    // With updates on, the rate after the warm-up is the one that matters (the warm-up runs
    // unthrottled).
    let env_steps_per_s = if updates { s.env_steps_per_s_training } else { s.env_steps_per_s };
    Ok(Phase { updates, env_steps: s.env_steps, env_steps_per_s, updates_per_s: s.updates_per_s, mean_policy_lag: s.mean_policy_lag })
}

/// `teachers` learners of the quick preset at once, then as many concurrent `bench td3`s.
fn teachers(source: &ConfigSource, teachers: usize, updates: u64, backend: &str) -> anyhow::Result<TeachersBench> {
    let regions = &REGIONS[..teachers];
    let config = budgeted(source, backend, 1000 + updates)
        .with_overrides([override_arg("system.regions", regions)])
        .load_over(&Preset::Quick.layers())?;
    let learner_updates_per_s: Vec<f64> = supervised(&config, "teachers", regions)?.iter().map(|s| s.updates_per_s).collect();
    let exe = geonav_system::run::this_executable()?;
    let children = (0..teachers)
        .map(|_| {
            let mut cmd = std::process::Command::new(&exe);
            for c in &source.files {
                cmd.arg("--config").arg(c);
            }
            for o in &source.overrides {
                cmd.arg("--set").arg(o);
            }
            cmd.args(["bench", "td3", "--json", "--updates", &updates.min(2000).to_string()]).stdout(std::process::Stdio::piped()).spawn()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut bench_updates_per_s = Vec::new();
    for child in children {
        let out = child.wait_with_output()?;
        anyhow::ensure!(out.status.success(), "a concurrent bench td3 failed ({})", out.status);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
        bench_updates_per_s.push(v["updates_per_s"].as_f64().ok_or_else(|| anyhow::anyhow!("bench td3 printed no updates_per_s"))?);
    }
    let learners_total: f64 = learner_updates_per_s.iter().sum();
    let benches_total: f64 = bench_updates_per_s.iter().sum();
    Ok(TeachersBench {
        backend: backend.into(),
        teachers,
        learner_updates_per_s,
        learners_total_updates_per_s: learners_total,
        bench_updates_per_s,
        benches_total_updates_per_s: benches_total,
        efficiency: learners_total / benches_total.max(1e-9),
    })
}

pub fn run(
    source: &ConfigSource,
    actors: u32,
    n_teachers: usize,
    updates: u64,
    steps: u64,
    backend: &str,
    json: bool,
) -> anyhow::Result<()> {
    geonav_system::run::this_executable()?;
    let _: geonav_common::config::Backend = backend.parse().map_err(anyhow::Error::msg)?;
    anyhow::ensure!((1..=64).contains(&actors), "--actors must be 1..=64");
    anyhow::ensure!((1..=4).contains(&n_teachers), "--teachers must be 1..=4 (regions A-D)");
    if n_teachers > 1 {
        let r = teachers(source, n_teachers, updates, backend)?;
        if json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            let list = |v: &[f64]| v.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(", ");
            println!("system ({backend}, {n_teachers} teachers of the quick preset at once):");
            println!("  learners:        {:.1} updates/s in all ({})", r.learners_total_updates_per_s, list(&r.learner_updates_per_s));
            println!(
                "  bench td3 x{n_teachers}:    {:.1} updates/s in all ({})",
                r.benches_total_updates_per_s,
                list(&r.bench_updates_per_s)
            );
            println!("  efficiency:      {:.1}% (learners / concurrent benches)", 100.0 * r.efficiency);
        }
        return Ok(());
    }
    let with_updates = phase(source, actors, backend, true, 1000 + updates)?;
    let without_updates = phase(source, actors, backend, false, steps)?;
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
