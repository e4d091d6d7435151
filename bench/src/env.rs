//! `geonav bench env`: env steps per second on one thread with random actions, and the grid's
//! build and load times.

use std::hint::black_box;
use std::time::Instant;

use geonav_common::config::ConfigSource;
use geonav_common::field::FieldModel;
use geonav_common::grid::{Grid, GridSpec};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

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

pub fn env(source: &ConfigSource, steps: u64, suite: &str, no_build: bool, json: bool) -> anyhow::Result<()> {
    let world = geonav_common::World::new(source.load()?)?;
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
