//! The serial loop's watcher: it sees every validation evaluation, and when it says stop the
//! run checkpoints that step and ends; resumed, the run goes on to its budget.

use geonav_common::train_env::TeacherEnv;
use geonav_common::{Config, World};
use geonav_learner::evaluation::{Evaluation, Evaluator};
use geonav_learner::train::{TrainOptions, train_watched, train_with};
use geonav_learner::watch::Next;

fn config() -> Config {
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let source = geonav_common::config::ConfigSource {
        files: vec![configs.join("tuned.toml"), configs.join("presets/smoke.toml")],
        overrides: vec!["train.total_timesteps=3000".into(), "train.seed=4".into()],
    };
    source.load().unwrap()
}

#[test]
fn a_watcher_that_says_stop_ends_the_run_at_a_checkpoint_and_the_run_resumes_to_its_budget() {
    let config = config();
    let world = World::new(config.clone()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = TrainOptions { out_dir: dir.path().to_path_buf(), resume: false, progress: false };
    let mut seen = Vec::new();
    let mut stop_at_the_second = |e: &Evaluation| {
        seen.push(e.env_steps);
        if seen.len() == 2 { Next::Stop } else { Next::Continue }
    };
    // 750 steps between evaluations, so that the stop at the second is not a checkpoint
    // step of its own (train.checkpoint_every = 1000).
    let config = Config { train: geonav_common::config::TrainConfig { eval_every: 750, ..config.train.clone() }, ..config };
    let mut env = TeacherEnv::new(&world, &config.train, "A", config.train.seed).unwrap();
    let mut evaluator = Evaluator::new(&world, "A", &config.teacher(None), dir.path(), false).unwrap().expect("the smoke preset validates");
    let stopped = train_watched(&mut env, &config.teacher(None), &opts, Some(&mut evaluator), &mut stop_at_the_second).unwrap();
    // Validated at the end of the warm-up (td3.learning_starts = 500), then every 750.
    assert_eq!(seen, vec![500, 750]);
    assert!(stopped.stopped_early, "{stopped:?}");
    assert_eq!((stopped.env_steps, stopped.evaluations.len()), (750, 2), "{stopped:?}");
    assert!(stopped.checkpoint.ends_with("step-000000000750.safetensors"), "{stopped:?}");
    let progress = std::fs::read_to_string(dir.path().join("progress.csv")).unwrap();
    assert_eq!(progress.lines().last().unwrap().split(',').next(), Some("750"), "the stop writes its progress row:\n{progress}");

    let mut env = TeacherEnv::new(&world, &config.train, "A", config.train.seed).unwrap();
    let mut evaluator = Evaluator::new(&world, "A", &config.teacher(None), dir.path(), true).unwrap().unwrap();
    let resumed = train_with(&mut env, &config.teacher(None), &TrainOptions { resume: true, ..opts }, Some(&mut evaluator)).unwrap();
    assert!(!resumed.stopped_early);
    assert_eq!(resumed.env_steps, 3000);
    assert_eq!(resumed.evaluations.iter().map(|e| e.env_steps).collect::<Vec<_>>(), vec![1500, 2250, 3000]);
}
