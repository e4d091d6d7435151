//! A distributed run (one learner, one actor, the default rate limit) learns like the serial
//! loop: the same setting, budget and criterion as `tests/tests/learning/navigation.rs`
//! (the tuned setting, region A, 20k env steps, 300 evaluation tasks, SR at least 150 per
//! mille above the untrained policy's).

use std::process::Command;

use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::{Config, World};
use geonav_learner::Td3;

#[test]
fn a_distributed_run_learns_to_navigate_like_the_serial_loop() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().to_str().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_geonav"))
        .args(["run", "--preset", "quick", "--results", results, "--name", "eq", "--json"])
        .args(["--set", "system.regions=[\"A\"]", "--set", "train.total_timesteps=20000", "--set", "train.seed=2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run_dir = dir.path().join("eq");
    let config = Config::load(Some(&run_dir.join("config.toml")), &[]).unwrap();
    let world = World::new(config.clone()).unwrap();
    let spec = world.env_spec("A").unwrap();
    let tasks = world.tasks(&spec, 5, 300).unwrap();
    let score = |snapshot| {
        SuiteSummary::new("A", "td3", &evaluate(&spec, &tasks, || NetworkPolicy { name: "td3".into(), snapshot: Clone::clone(&snapshot) }))
    };
    let untrained = Td3::new(&config.td3, spec.obs_dim(), 2, 99).unwrap().actor.snapshot().unwrap();
    let (net, _) = load_policy(&run_dir.join("A")).unwrap();
    let (before, after) = (score(untrained), score(net.snapshot().unwrap()));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(run_dir.join("A/summary.json")).unwrap()).unwrap();
    eprintln!(
        "distributed navigation after {} steps: SR {} -> {} per mille, SPL {:.0}; mean policy lag {}",
        summary["env_steps"], before.sr_permille, after.sr_permille, after.spl_permille, summary["mean_policy_lag"]
    );
    assert_eq!(summary["env_steps"], 20000);
    assert!(after.sr_permille >= before.sr_permille + 150.0, "SR {} after training vs {} before", after.sr_permille, before.sr_permille);
}
