//! TD3 learns to navigate in region A with a shortened budget: the deterministic policy's
//! success rate on 300 tasks is far above the untrained policy's on the same tasks.

use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::train_env::NavTrainEnv;
use geonav_common::{Config, World};
use geonav_learner::Td3;
use geonav_learner::train::{TrainOptions, train};

/// The shipped tuned setting (`configs/tuned.toml`, docs/learning.md) with a shorter budget.
fn config(steps: u64) -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/tuned.toml");
    Config::load(Some(&path), &[format!("train.total_timesteps={steps}"), "train.seed=2".into()]).unwrap()
}

#[test]
fn td3_learns_to_navigate_in_region_a() {
    let config = config(20_000);
    let world = World::new(config.clone()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut env = NavTrainEnv::new(world.env("A", 2).unwrap(), &config.train);
    let summary =
        train(&mut env, &config.teacher(None), &TrainOptions { out_dir: dir.path().to_path_buf(), resume: false, progress: false })
            .unwrap();

    let spec = world.env_spec("A").unwrap();
    let tasks = world.tasks(&spec, 5, 300).unwrap();
    let score = |snapshot| {
        SuiteSummary::new("A", "td3", &evaluate(&spec, &tasks, || NetworkPolicy { name: "td3".into(), snapshot: Clone::clone(&snapshot) }))
    };
    let untrained = Td3::new(&config.td3, spec.obs_dim(), 2, 99).unwrap().actor.snapshot().unwrap();
    let (net, _) = load_policy(dir.path()).unwrap();
    let (before, after) = (score(untrained), score(net.snapshot().unwrap()));
    eprintln!(
        "navigation after {} steps: SR {} -> {} per mille, SPL {:.0}, first success at episode {:?}",
        summary.env_steps, before.sr_permille, after.sr_permille, after.spl_permille, summary.first_success_episode
    );
    assert!(summary.first_success_episode.is_some());
    assert!(after.sr_permille >= before.sr_permille + 150.0, "SR {} after training vs {} before", after.sr_permille, before.sr_permille);
}
