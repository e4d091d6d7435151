//! The disturbed world end to end, through the env: draws that depend on the task alone, a
//! clock that runs with the distance flown, stops judged by the true field, and a crust that
//! differs by world seed.

use geonav_common::env::Outcome;
use geonav_common::evaluate::run_episode;
use geonav_common::policy::Oracle;
use geonav_common::{Config, NavEnv, World};

fn world(sets: &[&str]) -> World {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    World::new(Config::load(None, &sets).unwrap()).unwrap()
}

#[test]
fn the_same_task_and_actions_read_the_same_disturbances() {
    let w = world(&["world.level=\"L3\"", "world.lithosphere.enabled=false", "world.anomalies.amplitude_nt=0"]);
    let spec = w.env_spec("unknown").unwrap();
    let task = w.tasks(&spec, 5, 1).unwrap()[0];
    let run = || {
        let mut env = NavEnv::new(spec.clone(), 0).unwrap();
        let mut obs = vec![env.reset_to(task)];
        for a in [[0.2, 0.1], [-0.4, -0.5], [0.0, 0.3]] {
            obs.push(env.step(a).obs);
        }
        obs.iter().map(|o| o.as_slice().to_vec()).collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
    // The ideal world reads something else on the same task.
    let ideal = World::new(Config::default()).unwrap();
    let mut env = NavEnv::new(ideal.env_spec("unknown").unwrap(), 0).unwrap();
    assert_ne!(env.reset_to(task).as_slice(), run()[0].as_slice());
}

#[test]
fn the_clock_runs_with_the_distance_flown() {
    let w = world(&["world.storm.enabled=true", "world.speed_kmh=10.0"]);
    let spec = w.env_spec("unknown").unwrap();
    let task = w.tasks(&spec, 6, 1).unwrap()[0];
    let mut env = NavEnv::new(spec, 0).unwrap();
    env.reset_to(task);
    let step = env.step([0.0, 0.0]);
    let ep = env.state().disturbance.as_ref().expect("a disturbed world draws per episode");
    assert!((ep.elapsed_h - step.info.step_km / 10.0).abs() < 1e-12, "{} h after {} km", ep.elapsed_h, step.info.step_km);
}

#[test]
fn the_referee_judges_by_the_truth_so_the_oracle_still_arrives() {
    // An uncalibrated sensor reads hundreds of nT off; success is still the true field's F at
    // the true cell, so the oracle, which steers by true positions, succeeds on every task.
    let w = world(&["world.sensor.bias_nt=400", "world.sensor.noise_nt=50"]);
    let spec = w.env_spec("unknown").unwrap();
    let mut successes = 0;
    for task in w.tasks(&spec, 8, 100).unwrap() {
        let mut env = NavEnv::new(spec.clone(), 0).unwrap();
        run_episode(&mut env, &mut Oracle, task, false);
        let s = env.state();
        assert_ne!(s.values, s.true_values, "the reading is off");
        if s.outcome == Outcome::Success {
            successes += 1;
            assert!(s.f < spec.reward.zeta && s.truth.value(s.true_values) == s.f);
        }
    }
    assert_eq!(successes, 100);
}

#[test]
fn the_crust_is_in_the_grid_and_differs_by_world_seed() {
    let main = World::new(Config::default()).unwrap();
    let (a, b) = (world(&["world.anomalies.amplitude_nt=80", "world.seed=1"]), world(&["world.anomalies.amplitude_nt=80", "world.seed=2"]));
    let bounds = main.config().map.regions["A"];
    let (g0, ga, gb) = (main.grid(bounds).unwrap().0, a.grid(bounds).unwrap().0, b.grid(bounds).unwrap().0);
    let rms = |g: &geonav_common::grid::Grid| {
        let n = g.cells().len();
        (g.cells().iter().zip(g0.cells()).map(|(c, m)| ((c.f_nt - m.f_nt) as f64).powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let (ra, rb) = (rms(&ga), rms(&gb));
    assert!(ra > 10.0 && rb > 10.0, "anomaly RMS in F {ra} and {rb} nT");
    assert_ne!(ga.cells()[1000], gb.cells()[1000]);
}

#[test]
fn training_episodes_cycle_through_the_world_levels() {
    use geonav_common::train_env::{TeacherEnv, TrainEnv};
    let config = Config::load(None, &["train.world_levels=[\"L0\", \"L2\"]".to_string()]).unwrap();
    let w = World::new(config.clone()).unwrap();
    let mut env = TeacherEnv::new(&w, &config.train, "A", 3).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    let disturbed: Vec<bool> = (0..4)
        .map(|_| {
            env.reset(None, &mut obs).unwrap();
            env.nav_env().spec().disturbances.is_some()
        })
        .collect();
    assert_eq!(disturbed, [false, true, false, true]);
    let err = Config::load(None, &["train.world_levels=[\"L1\", \"L1\"]".into()]).unwrap_err();
    assert!(err.to_string().contains("train.world_levels"), "{err}");
}

/// Where the vehicle's own readings put the goal: the oracle flies 500 tasks of the unknown
/// suite to the true goal, and at its arrival the vehicle's F (its reading against the told goal)
/// is turned into km (F is 3 at the start and about quadratic in the remaining distance, so
/// `D sqrt(F / 3)` for a task of length D). A map-free method steers by that reading: where it
/// is far above the goal region's radius (about 1.5 km), it cannot see the goal.
/// `GEONAV_CALIBRATED=1` calibrates at the launch point (`world.calibration.at_start`);
/// `GEONAV_SETS="key=value;..."` sets more keys over each level.
#[test]
#[ignore = "prints the apparent goal offset per world level; run by hand (docs/experiments/2026-12-19-robust-preset.md)"]
fn apparent_goal_offset_by_level() {
    let calibrated = std::env::var("GEONAV_CALIBRATED").is_ok_and(|v| v == "1");
    let extra = std::env::var("GEONAV_SETS").unwrap_or_default();
    for level in ["L0", "L1", "L2", "L3", "L4"] {
        let mut sets = vec![format!("world.level=\"{level}\""), format!("world.calibration.at_start={calibrated}")];
        sets.extend(extra.split(';').filter(|s| !s.is_empty()).map(String::from));
        let w = world(&sets.iter().map(String::as_str).collect::<Vec<_>>());
        let spec = w.env_spec("unknown").unwrap();
        let mut km = Vec::new();
        for task in w.tasks(&spec, 4242, 500).unwrap() {
            let mut env = NavEnv::new(spec.clone(), 0).unwrap();
            let (episode, _) = run_episode(&mut env, &mut Oracle, task, false);
            let s = env.state();
            if episode.success {
                km.push(episode.straight_km * (s.objective.value(s.values) / 3.0).sqrt());
            }
        }
        km.sort_by(f64::total_cmp);
        let q = |p: f64| km[((km.len() - 1) as f64 * p) as usize];
        let within = km.iter().filter(|k| **k < 1.5).count() as f64 / km.len() as f64;
        eprintln!(
            "{level}{}: apparent goal offset km p10 {:.1} p50 {:.1} p90 {:.1}; within 1.5 km {:.0} per mille",
            if calibrated { " (calibrated at the start)" } else { "" },
            q(0.1),
            q(0.5),
            q(0.9),
            1000.0 * within
        );
    }
}
