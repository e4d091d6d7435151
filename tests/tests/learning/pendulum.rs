//! TD3 learns Pendulum-v1: after 10,000 steps (5,000 updates) the mean return of 10
//! deterministic episodes is far above a random policy's (about -1200 per episode).

use geonav_learner::bench::bench_pendulum;

#[test]
fn td3_learns_pendulum() {
    let dir = tempfile::tempdir().unwrap();
    let r = bench_pendulum(10_000, 3, dir.path(), false).unwrap();
    eprintln!("pendulum after {} steps: mean return {:.1} ({:?})", r.steps, r.mean_return, r.eval_returns);
    assert!(r.mean_return > -800.0, "mean return {:.1} is not clearly better than random (about -1200)", r.mean_return);
}
