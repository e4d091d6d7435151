//! `geonav bench env`: env steps per second on one thread with random actions, and the grid's
//! build and load times. With `--beside-ideal ROUNDS`, the same steps also in the ideal world
//! (the same config with `world.level = "L0"` laid over it), round by round in turn, and the
//! config's rate as a share of the ideal world's in each round: on a machine whose speed
//! drifts within minutes, a ratio measured side by side is the figure to read.

use std::hint::black_box;
use std::time::Instant;

use geonav_common::config::ConfigSource;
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
    /// Seconds for a fresh parallel build of the whole grid (not cached), if timed: the main
    /// field, and the crust's synthesis and interpolation when the world adds one.
    grid_build_s: Option<f64>,
    /// Whether the grid holds the crust (`world.lithosphere` or `world.anomalies` on).
    grid_crust: bool,
    grid_build_threads: usize,
    /// With `--beside-ideal`: the rounds, in turn, and the shares.
    #[serde(skip_serializing_if = "Option::is_none")]
    beside_ideal: Option<BesideIdeal>,
}

/// The config's world and the ideal world timed in turn.
#[derive(Serialize)]
struct BesideIdeal {
    rounds: Vec<Round>,
    /// Per round, the config's steps per second over the ideal world's.
    shares: Vec<f64>,
    share_min: f64,
    share_median: f64,
    share_max: f64,
}

/// One round: the same seeded steps in the config's world and in the ideal world.
#[derive(Serialize)]
struct Round {
    ns_per_step: f64,
    ideal_ns_per_step: f64,
    /// Episodes ended in each: the same random actions end different episodes in a different
    /// world (a disturbed world's dead reckoning moves the vehicle elsewhere).
    episodes: u64,
    ideal_episodes: u64,
}

/// `steps` random actions through `env` (reset on every episode's end): seconds and episodes.
fn time_steps(env: &mut geonav_common::NavEnv, steps: u64) -> anyhow::Result<(f64, u64)> {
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
    Ok((start.elapsed().as_secs_f64(), episodes))
}

/// `rounds` rounds, each `steps` in `env` and then in the ideal world of `source`.
fn beside_ideal(
    source: &ConfigSource,
    suite: &str,
    env: &mut geonav_common::NavEnv,
    steps: u64,
    rounds: u32,
) -> anyhow::Result<BesideIdeal> {
    let mut ideal = source.clone();
    ideal.overrides.push("world.level=\"L0\"".into());
    let ideal_world = geonav_common::World::new(ideal.load()?)?;
    let mut ideal_env = ideal_world.env(suite, 1)?;
    let mut out = Vec::new();
    for _ in 0..rounds {
        let (own, episodes) = time_steps(env, steps)?;
        let (ideal, ideal_episodes) = time_steps(&mut ideal_env, steps)?;
        let per_step = |secs: f64| secs * 1e9 / steps as f64;
        out.push(Round { ns_per_step: per_step(own), ideal_ns_per_step: per_step(ideal), episodes, ideal_episodes });
    }
    let shares: Vec<f64> = out.iter().map(|r| r.ideal_ns_per_step / r.ns_per_step).collect();
    let mut sorted = shares.clone();
    sorted.sort_by(f64::total_cmp);
    let median =
        if sorted.len() % 2 == 1 { sorted[sorted.len() / 2] } else { 0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2]) };
    Ok(BesideIdeal { rounds: out, share_min: sorted[0], share_median: median, share_max: sorted[sorted.len() - 1], shares })
}

/// `geonav bench env`; `beside_ideal`: rounds of the ideal world in turn (at least 1), if any.
pub fn env(
    source: &ConfigSource,
    steps: u64,
    suite: &str,
    no_build: bool,
    beside_ideal_rounds: Option<u32>,
    json: bool,
) -> anyhow::Result<()> {
    if beside_ideal_rounds == Some(0) {
        anyhow::bail!("--beside-ideal must be at least 1 round");
    }
    let world = geonav_common::World::new(source.load()?)?;
    let (map, _) = world.suite_area(suite)?;
    let (grid, origin) = world.grid(map)?;
    let grid_build_s = (!no_build).then(|| {
        let t = Instant::now();
        black_box(world.build_grid(map));
        t.elapsed().as_secs_f64()
    });
    let mut env = world.env(suite, 1)?;
    let (secs, episodes) = time_steps(&mut env, steps)?;
    let beside_ideal = beside_ideal_rounds.map(|rounds| beside_ideal(source, suite, &mut env, steps, rounds)).transpose()?;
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
        grid_crust: grid.spec().crust.is_some(),
        beside_ideal,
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
            let what = if r.grid_crust { "the main field and the crust" } else { "the main field" };
            println!("grid: fresh build of {what} {b:.2} s on {} threads", r.grid_build_threads);
        }
        if let Some(b) = &r.beside_ideal {
            for (k, (round, share)) in b.rounds.iter().zip(&b.shares).enumerate() {
                println!(
                    "round {}: {:.1} ns/step, the ideal world {:.1} ns/step: {:.1}% of its rate",
                    k + 1,
                    round.ns_per_step,
                    round.ideal_ns_per_step,
                    100.0 * share
                );
            }
            println!(
                "beside the ideal world: {:.1}% of its rate (median of {} rounds; {:.1}-{:.1}%)",
                100.0 * b.share_median,
                b.rounds.len(),
                100.0 * b.share_min,
                100.0 * b.share_max
            );
        }
    }
    Ok(())
}
