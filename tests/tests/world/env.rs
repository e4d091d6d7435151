//! The env's contract: F = 3 at reset, determinism, every termination reason,
//! the signs of the rewards, and lambda' against the true bearing.

use std::f64::consts::PI;

use geonav_common::World;
use geonav_common::config::{Config, RewardMode};
use geonav_common::env::Outcome;
use geonav_common::geo::wrap_angle;
use geonav_common::task::Task;
use geonav_tests::world::default_world;

fn world_with(mode: RewardMode) -> World {
    let mut config = Config::default();
    config.reward.mode = mode;
    World::new(config).unwrap()
}

#[test]
fn f_is_three_at_reset_on_every_suite() {
    let world = default_world();
    for suite in world.suite_names() {
        let mut env = world.env(&suite, 3).unwrap();
        for k in 0..200 {
            env.reset(if k == 0 { Some(5) } else { None }).unwrap();
            let f = env.state().f;
            assert!((f - 3.0).abs() < 1e-9, "suite {suite}: F = {f} at reset");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_episode() {
    let world = default_world();
    let run = |seed: u64| {
        let mut env = world.env("B", seed).unwrap();
        let mut obs = vec![env.reset(Some(seed)).unwrap().as_slice().to_vec()];
        let mut rewards = Vec::new();
        for k in 0..60 {
            let a = [((k * 37 % 17) as f32 / 8.5) - 1.0, ((k * 11 % 13) as f32 / 6.5) - 1.0];
            let s = env.step(a);
            obs.push(s.obs.as_slice().to_vec());
            rewards.push(s.reward);
            if s.terminated || s.truncated {
                obs.push(env.reset(None).unwrap().as_slice().to_vec());
            }
        }
        (obs, rewards)
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9).0, run(10).0);
}

#[test]
fn success_out_of_map_and_time_limit_are_reported_as_such() {
    let world = default_world();
    let mut env = world.env("A", 1).unwrap();
    // Success: head for the goal with the true bearing.
    env.reset(Some(1)).unwrap();
    let task = env.state().task;
    env.reset_to(Task { heading: env.state().bearing_to_goal, ..task });
    let s = env.step(env.action_for(0.0, env.state().distance_km));
    assert_eq!(s.info.outcome, Outcome::Success);
    assert!(s.terminated && !s.truncated);
    // Out of map: region A touches the map's west edge (lon 90); steer west at full length.
    env.reset_to(Task { start: geonav_common::geo::LonLat::new(90.3, -12.0), heading: PI, ..task });
    let s = env.step([0.0, 1.0]);
    assert_eq!(s.info.outcome, Outcome::OutOfMap);
    assert!(s.terminated && !s.truncated);
    assert_eq!(s.reward, world.config().reward.out_of_map_reward);
    // Time limit: turn in place until truncated.
    env.reset(None).unwrap();
    let max = world.config().task.max_steps;
    for k in 1..=max {
        let s = env.step([1.0, -1.0]);
        assert_eq!(s.info.steps, k);
        if k < max {
            assert!(!s.terminated && !s.truncated, "ended early at step {k}");
        } else {
            assert_eq!(s.info.outcome, Outcome::TimeLimit);
            assert!(s.truncated && !s.terminated);
        }
    }
}

#[test]
fn extrinsic_reward_is_positive_toward_the_goal_and_negative_away() {
    let world = world_with(RewardMode::Extrinsic);
    let mut env = world.env("C", 2).unwrap();
    env.reset(Some(2)).unwrap();
    for _ in 0..100 {
        let task = env.state().task;
        let toward = env.state().bearing_to_goal;
        env.reset_to(Task { heading: toward, ..task });
        let s = env.step(env.action_for(0.0, 10.0));
        assert!(s.reward > 0.0, "toward the goal: {}", s.reward);
        env.reset_to(Task { heading: wrap_angle(toward + PI), ..task });
        let s = env.step(env.action_for(0.0, 10.0));
        assert!(s.reward < 0.0, "away from the goal: {}", s.reward);
        env.reset(None).unwrap();
    }
}

#[test]
fn lambda_prime_points_at_the_goal_on_99_percent_of_tasks() {
    let world = default_world();
    for suite in ["A", "B", "C", "D", "unknown"] {
        let spec = world.env_spec(suite).unwrap();
        let tasks = world.tasks(&spec, 77, 1000).unwrap();
        let mut env = geonav_common::NavEnv::new(spec, 0).unwrap();
        let mut errors: Vec<f64> = tasks
            .iter()
            .map(|t| {
                env.reset_to(*t);
                let lp = env.lambda_prime().expect("lambda' is defined at the start");
                wrap_angle(lp - env.state().bearing_to_goal).abs().to_degrees()
            })
            .collect();
        errors.sort_by(f64::total_cmp);
        let p99 = errors[989];
        assert!(p99 < 10.0, "suite {suite}: p99 error of lambda' is {p99:.2} degrees");
        eprintln!("suite {suite}: lambda' error median {:.2}, p99 {p99:.2} degrees", errors[500]);
    }
}

#[test]
fn the_shaped_reward_is_largest_when_heading_along_lambda_prime() {
    let world = world_with(RewardMode::Shaped);
    let mut env = world.env("D", 4).unwrap();
    env.reset(Some(4)).unwrap();
    let task = env.state().task;
    let lp = env.lambda_prime().unwrap();
    // Same step length, headings around lambda': the intrinsic part peaks at lambda'.
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in -36..=36 {
        let heading = wrap_angle(lp + k as f64 * PI / 36.0);
        env.reset_to(Task { heading, ..task });
        let s = env.step(env.action_for(0.0, 0.0));
        if s.reward > best.0 {
            best = (s.reward, heading);
        }
    }
    assert!(wrap_angle(best.1 - lp).abs() < 1e-9, "best heading {} vs lambda' {}", best.1, lp);
}

/// `train.task_regions`: a teacher's training episodes come from each listed region in turn,
/// and without the key the teacher env is its own region's env, seeded as before.
#[test]
fn a_teacher_env_takes_its_episodes_from_the_task_regions_in_turn() {
    use geonav_common::train_env::{TeacherEnv, TrainEnv};
    let mut config = Config::default();
    config.train.task_regions = vec!["C".into(), "A".into()];
    let world = World::new(config.clone()).unwrap();
    let mut env = TeacherEnv::new(&world, &config.train, "B", 4).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    let (c, a) = (world.env_spec("C").unwrap().sampler.area.clone(), world.env_spec("A").unwrap().sampler.area.clone());
    for episode in 0..6 {
        env.reset(None, &mut obs).unwrap();
        assert_eq!(env.current(), episode % 2);
        let start = env.nav_env().state().task.start;
        let area = if episode % 2 == 0 { &c } else { &a };
        assert!(area.contains(start), "episode {episode} starts at {start:?}, outside its region");
    }

    let own = default_world();
    let mut teacher = TeacherEnv::new(own, &Config::default().train, "B", 4).unwrap();
    let mut plain = own.env("B", 4).unwrap();
    let mut obs = vec![0.0; teacher.obs_dim()];
    for _ in 0..3 {
        teacher.reset(None, &mut obs).unwrap();
        assert_eq!(obs, plain.reset(None).unwrap().as_slice());
    }
}

#[test]
fn the_history_is_the_previous_reading_and_the_step_since() {
    // With `observation.history`, every step's last five values are the previous observation's
    // gap direction and log norm, then the log of the commanded step's share of the longest;
    // at reset they are the start's own reading and the floor of the log. In a disturbed
    // world too, where the readings carry noise.
    for level in ["L0", "L2"] {
        let world = World::new(
            Config::load(
                None,
                &["observation.mode=\"direction_heading\"".into(), "observation.history=true".into(), format!("world.level=\"{level}\"")],
            )
            .unwrap(),
        )
        .unwrap();
        let mut env = world.env("unknown", 4).unwrap();
        assert_eq!(env.obs_dim(), 14);
        let first = env.reset(Some(4)).unwrap().as_slice().to_vec();
        assert_eq!(first[9..13], first[3..7], "{level}: at reset the previous reading is the start's");
        assert!((first[13] - 1e-3f32.ln()).abs() < 1e-6, "{level}: {first:?}");
        let mut before = first;
        let mut moved = 0;
        for k in 0..40 {
            let a = [((k * 37 % 17) as f32 / 8.5) - 1.0, ((k * 11 % 13) as f32 / 6.5) - 1.0];
            let step_km = env.step_km_of(a);
            let s = env.step(a);
            if s.terminated || s.truncated {
                before = env.reset(None).unwrap().as_slice().to_vec();
                continue;
            }
            let now = s.obs.as_slice().to_vec();
            assert_eq!(now[9..13], before[3..7], "{level}, step {k}: the previous reading's gaps");
            let fraction = (step_km / world.config().motion.max_step_km).clamp(1e-3, 1.0);
            assert!((now[13] - fraction.ln() as f32).abs() < 1e-6, "{level}, step {k}: {} vs {fraction}", now[13]);
            moved += usize::from(now[3..7] != now[9..13]);
            before = now;
        }
        assert!(moved > 10, "{level}: the reading changes as the vehicle moves ({moved} of 40 steps)");
    }
}
