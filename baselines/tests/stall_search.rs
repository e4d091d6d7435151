//! The controller's search once its descent stalls (`baselines.parallel_search`), where it is
//! needed: L2's small-scale anomalies, read without any error, make local minima of F that the
//! plain descent cannot leave (docs/experiments/2026-12-20-calibration.md, section 4); and the
//! same search around a policy that has none (`Searching`, `--policy P+search`).

mod common;

use geonav_baselines::{ParallelApproach, Searching};
use geonav_common::World;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;

#[test]
fn searching_once_the_descent_stalls_reaches_goals_that_the_anomalies_hide_from_the_descent() {
    let config = common::l2_read_exactly();
    let world = World::new(config.clone()).unwrap();
    let spec = world.env_spec("unknown").unwrap();
    // Development tasks (seed 77), not the report's.
    let tasks = world.tasks(&spec, 77, 200).unwrap();
    let sr = |search: bool, wrapped: bool| {
        let mut b = config.baselines.clone();
        b.parallel_search = search;
        let s = if wrapped {
            // The search around a policy that has none of its own (`--policy parallel+search`).
            SuiteSummary::new("unknown", "parallel+search", &evaluate(&spec, &tasks, || Searching::new(ParallelApproach::new(&b), &b)))
        } else {
            SuiteSummary::new("unknown", "parallel", &evaluate(&spec, &tasks, || ParallelApproach::new(&b)))
        };
        eprintln!("parallel, search {search}, wrapped {wrapped}: SR {} SPL {:.0} NE {:.1} km", s.sr_permille, s.spl_permille, s.ne_km);
        s.sr_permille
    };
    let (plain, searching, wrapped) = (sr(false, false), sr(true, false), sr(false, true));
    assert!(plain < 850.0, "the anomalies stop the plain descent on some tasks (SR {plain})");
    assert!(searching >= plain + 40.0, "the search reaches more goals: SR {searching} against {plain}");
    assert!(wrapped >= plain + 40.0, "the search around the plain controller reaches more goals too: SR {wrapped} against {plain}");
}
