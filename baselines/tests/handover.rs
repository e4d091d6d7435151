//! One policy, then another from the first's stall on (`Handover`, `--policy 'A>B'`), where it
//! matters: L2's small-scale anomalies, read without any error, make local minima of F that the
//! controller's descent cannot leave. Handed to the oracle there, every stalled task ends at
//! its goal; with a stall test that never fires, the handover is the controller itself.

mod common;

use geonav_baselines::{Handover, ParallelApproach};
use geonav_common::World;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::policy::Oracle;

#[test]
fn the_second_policy_takes_over_where_the_first_stalls_and_only_there() {
    let config = common::l2_read_exactly();
    let world = World::new(config.clone()).unwrap();
    let spec = world.env_spec_for("unknown", true).unwrap();
    // Development tasks (seed 77), not the report's.
    let tasks = world.tasks(&spec, 77, 200).unwrap();
    let b = config.baselines.clone();
    let plain = SuiteSummary::new("unknown", "parallel", &evaluate(&spec, &tasks, || ParallelApproach::new(&b)));
    let handed =
        SuiteSummary::new("unknown", "parallel>oracle", &evaluate(&spec, &tasks, || Handover::new(ParallelApproach::new(&b), Oracle, &b)));
    // A stall needs more steps than an episode has: the oracle never flies.
    let never = config.task.max_steps + 1;
    let b_never = geonav_common::config::BaselinesConfig { parallel_search_stall_steps: never, ..b.clone() };
    let kept = SuiteSummary::new(
        "unknown",
        "parallel>oracle",
        &evaluate(&spec, &tasks, || Handover::new(ParallelApproach::new(&b), Oracle, &b_never)),
    );
    for (name, s) in [("parallel", &plain), ("parallel>oracle", &handed), ("never handed over", &kept)] {
        eprintln!("{name}: SR {} SPL {:.0} NE {:.1} km, {:.1} steps", s.sr_permille, s.spl_permille, s.ne_km, s.tnt_steps);
    }
    assert!(plain.sr_permille < 850.0, "the anomalies stop the plain descent on some tasks (SR {})", plain.sr_permille);
    assert!(
        handed.sr_permille >= plain.sr_permille + 100.0,
        "the oracle ends the tasks the descent stalled on: SR {} against {}",
        handed.sr_permille,
        plain.sr_permille
    );
    assert!(handed.tnt_steps < plain.tnt_steps, "a stalled descent no longer flies to the time limit");
    assert_eq!((kept.sr_permille, kept.spl_permille, kept.tnt_steps), (plain.sr_permille, plain.spl_permille, plain.tnt_steps));
}
