//! The straight-line oracle on 1000 tasks of every suite: the upper bound of every table and the
//! check on the metrics (SR >= 990, SPL >= 950 per mille, median NE < 2 km).

use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::policy::Oracle;
use geonav_tests::world::default_world;

#[test]
fn the_oracle_solves_every_suite() {
    let world = default_world();
    for suite in world.suite_names() {
        let spec = world.env_spec(&suite).unwrap();
        let tasks = world.tasks(&spec, 2024, 1000).unwrap();
        let s = SuiteSummary::new(&suite, "oracle", &evaluate(&spec, &tasks, || Oracle));
        eprintln!("oracle {suite}: SR {} SPL {:.1} median NE {:.3} km", s.sr_permille, s.spl_permille, s.distributions.ne_km.median);
        assert!(s.sr_permille >= 990.0, "{suite}: SR {}", s.sr_permille);
        assert!(s.spl_permille >= 950.0, "{suite}: SPL {}", s.spl_permille);
        assert!(s.distributions.ne_km.median < 2.0, "{suite}: median NE {}", s.distributions.ne_km.median);
    }
}
