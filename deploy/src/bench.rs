//! `geonav bench ...`: measured speeds, printed (or as JSON) for notes and docs.

use std::hint::black_box;
use std::time::Instant;

use geonav_common::field::FieldModel;
use geonav_common::grid::{Grid, GridSpec};
use geonav_learner::bench::{BenchState, Td3Bench};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::cli::{BenchArgs, BenchCommand, GlobalArgs};

pub fn run(global: &GlobalArgs, args: BenchArgs) -> anyhow::Result<()> {
    match args.what {
        BenchCommand::Env { steps, suite, no_build, json } => bench_env(global, steps, &suite, no_build, json),
        BenchCommand::Python { python, steps, num_envs, suite, json } => bench_python(&python, steps, num_envs, &suite, json),
        BenchCommand::Td3 { threads, updates, from, json } => bench_td3(global, threads, updates, from.as_deref(), json),
        BenchCommand::Pendulum { steps, seed, out, json } => bench_pendulum(steps, seed, out, json),
        BenchCommand::Transport { backend, batches, batch, secured, json } => {
            crate::bench_transport::run(&backend, batches, batch, secured, json)
        }
        BenchCommand::TransportPeer { backend, run, batches, endpoint, credentials } => {
            crate::bench_transport::peer(&backend, &run, batches, endpoint, credentials)
        }
        BenchCommand::Leaks { minutes, every_s, warmup_minutes, backend, buffer, out, json } => crate::bench_leaks::run(
            global,
            crate::bench_leaks::LeaksArgs { minutes, every_s, warmup_minutes, backend: &backend, buffer, out: &out, json },
        ),
        BenchCommand::Hostile { seconds, json } => crate::bench_hostile::run(seconds, json),
        BenchCommand::HostilePeer { run, endpoint, seconds } => crate::bench_hostile::peer(&run, &endpoint, seconds),
        BenchCommand::System { actors, teachers, updates, steps, backend, json } => {
            crate::bench_system::run(global, actors, teachers, updates, steps, &backend, json)
        }
    }
}

/// `geonav bench python`: the Python package's own benchmark, run by the given interpreter.
fn bench_python(python: &std::path::Path, steps: u64, num_envs: usize, suite: &str, json: bool) -> anyhow::Result<()> {
    use anyhow::Context;
    let out = std::process::Command::new(python)
        .args(["-m", "geonav.bench", "--region", suite, "--steps", &steps.to_string(), "--num-envs", &num_envs.to_string()])
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        anyhow::bail!(
            "{} -m geonav.bench failed (is the geonav package installed? pip install ./python): {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let result: serde_json::Value = serde_json::from_str(text.trim()).context("geonav.bench printed no JSON")?;
    if json {
        println!("{result}");
    } else {
        println!(
            "Python, suite {suite}: NavEnv {} steps/s (one step call per step); NavVectorEnv of {} envs {} steps/s",
            result["single_steps_per_s"], result["vector_num_envs"], result["vector_steps_per_s"]
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct Td3BenchReport {
    #[serde(flatten)]
    fresh: Td3Bench,
    /// The same from `--from`'s checkpoint.
    trained: Option<Td3Bench>,
}

fn bench_td3(global: &GlobalArgs, threads: usize, updates: u64, from: Option<&std::path::Path>, json: bool) -> anyhow::Result<()> {
    let config = global.config()?;
    geonav_common::runtime::configure(threads.max(1), config.train.flush_denormals);
    let fresh = geonav_learner::bench::bench_td3(BenchState::Fresh(&config.td3), updates.max(1))?;
    let trained = from.map(|path| geonav_learner::bench::bench_td3(BenchState::Checkpoint(path), updates.max(1))).transpose()?;
    if json {
        println!("{}", serde_json::to_string(&Td3BenchReport { fresh, trained })?);
        return Ok(());
    }
    for r in std::iter::once(&fresh).chain(&trained) {
        let p = &r.profile;
        println!(
            "td3 ({}, {} updates in): {:.1} updates/s on {} thread(s), {:.3} GFLOP/update, {:.1} GFLOP/s",
            r.state, r.start_updates, r.updates_per_s, r.threads, r.gflop_per_update, r.gflop_per_s
        );
        println!(
            "  time: target {:.0}%, critic fwd+bwd {:.0}%, critic adam {:.0}%, actor fwd+bwd {:.0}%, actor adam {:.0}%, polyak {:.0}%, rest (sampling, batches) {:.0}%",
            100.0 * p.target_s,
            100.0 * p.critic_forward_backward_s,
            100.0 * p.critic_adam_s,
            100.0 * p.actor_forward_backward_s,
            100.0 * p.actor_adam_s,
            100.0 * p.polyak_s,
            100.0
                * (1.0
                    - p.target_s
                    - p.critic_forward_backward_s
                    - p.critic_adam_s
                    - p.actor_forward_backward_s
                    - p.actor_adam_s
                    - p.polyak_s)
        );
        let (b, a) = (&r.denormals_before, &r.denormals_after);
        println!(
            "  denormals in Adam's moments (flush {}): critic {:.1}% -> {:.1}%, actor {:.1}% -> {:.1}%",
            if r.flush_denormals { "on" } else { "off" },
            100.0 * b.critic_adam,
            100.0 * a.critic_adam,
            100.0 * b.actor_adam,
            100.0 * a.actor_adam
        );
    }
    Ok(())
}

fn bench_pendulum(steps: u64, seed: u64, out: Option<std::path::PathBuf>, json: bool) -> anyhow::Result<()> {
    geonav_common::runtime::configure(1, geonav_common::config::TrainConfig::default().flush_denormals);
    let temporary = out.is_none();
    let dir = out.unwrap_or_else(|| std::env::temp_dir().join(format!("geonav-pendulum-{}", std::process::id())));
    let result = geonav_learner::bench::bench_pendulum(steps, seed, &dir, !json);
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let r = result?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "pendulum: mean_return {:.1} over 10 episodes after {} steps ({:.0} s); returns {:?}",
            r.mean_return,
            r.steps,
            r.train_s,
            r.eval_returns.iter().map(|x| x.round()).collect::<Vec<_>>()
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct EnvBench {
    env_steps_per_s: f64,
    ns_per_step: f64,
    steps: u64,
    episodes: u64,
    suite: String,
    grid_cells: usize,
    grid_bytes: usize,
    grid_load_s: f64,
    /// Seconds for a fresh parallel build of the whole grid (not cached), if timed.
    grid_build_s: Option<f64>,
    grid_build_threads: usize,
}

fn bench_env(global: &GlobalArgs, steps: u64, suite: &str, no_build: bool, json: bool) -> anyhow::Result<()> {
    let world = global.world()?;
    let (map, _) = world.suite_area(suite)?;
    let (grid, origin) = world.grid(map)?;
    let grid_build_s = (!no_build).then(|| {
        let spec = GridSpec::new(world.model(), map, world.config().grid.cell_deg);
        let model: &FieldModel = world.model();
        let t = Instant::now();
        black_box(Grid::build(spec, model));
        t.elapsed().as_secs_f64()
    });
    let mut env = world.env(suite, 1)?;
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    env.reset(Some(1))?;
    let mut episodes = 0u64;
    let start = Instant::now();
    for _ in 0..steps {
        let a = [rng.random_range(-1.0f32..=1.0), rng.random_range(-1.0f32..=1.0)];
        let s = env.step(a);
        black_box(&s);
        if s.terminated || s.truncated {
            episodes += 1;
            env.reset(None)?;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let r = EnvBench {
        env_steps_per_s: steps as f64 / secs,
        ns_per_step: secs * 1e9 / steps as f64,
        steps,
        episodes,
        suite: suite.to_string(),
        grid_cells: grid.nx() * grid.ny(),
        grid_bytes: grid.data_bytes(),
        grid_load_s: if origin.rebuilt_because.is_none() { origin.seconds } else { f64::NAN },
        grid_build_s,
        grid_build_threads: rayon::current_num_threads(),
    };
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "env: {:.0} steps/s on one thread ({:.1} ns/step, {} steps, {} episodes, suite {})",
            r.env_steps_per_s, r.ns_per_step, steps, episodes, suite
        );
        println!("grid: {} cells, {:.1} MiB, cache load {:.3} s", r.grid_cells, r.grid_bytes as f64 / 1048576.0, r.grid_load_s);
        if let Some(b) = grid_build_s {
            println!("grid: fresh build {b:.2} s on {} threads", r.grid_build_threads);
        }
    }
    Ok(())
}
