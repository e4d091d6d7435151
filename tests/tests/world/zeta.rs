//! The default success threshold zeta, checked against its documented meaning: walking straight
//! from the start toward the goal, F first drops below zeta about 1-2 km from the goal.

use geonav_common::geo::{destination, distance_and_heading};
use geonav_common::metrics::Distribution;
use geonav_tests::world::default_world;

/// Distance from the goal (km) at which F first drops below `zeta` on the straight line from the
/// start, sampled every 0.1 km.
fn arrival_radii(suite: &str, zeta: f64) -> Vec<f64> {
    let world = default_world();
    let spec = world.env_spec(suite).unwrap();
    let r = world.config().motion.earth_radius_km;
    let mut env = geonav_common::NavEnv::new(spec.clone(), 0).unwrap();
    world
        .tasks(&spec, 99, 400)
        .unwrap()
        .iter()
        .map(|t| {
            env.reset_to(*t);
            let (d, h) = distance_and_heading(t.start, t.goal, r);
            let mut s = 0.0;
            while s < d {
                let p = destination(t.start, h, s, r);
                if env.objective_at(p).is_some_and(|f| f < zeta) {
                    return d - s;
                }
                s += 0.1;
            }
            0.0
        })
        .collect()
}

#[test]
fn the_default_zeta_means_arrival_within_about_two_km() {
    let zeta = default_world().config().reward.zeta;
    for suite in ["A", "B", "C", "D", "unknown"] {
        let d = Distribution::of(&arrival_radii(suite, zeta));
        eprintln!("zeta {zeta}: suite {suite}: arrival radius q1 {:.2} median {:.2} q3 {:.2} max {:.2} km", d.q1, d.median, d.q3, d.max);
        assert!(d.median > 1.0 && d.median < 2.0, "suite {suite}: median arrival radius {:.2} km", d.median);
        assert!(d.q3 < 2.5, "suite {suite}: q3 arrival radius {:.2} km", d.q3);
    }
}

#[test]
#[ignore = "prints the arrival radius for a range of zeta; run by hand when choosing the default"]
fn arrival_radius_by_zeta() {
    for zeta in [0.001, 0.003, 0.005, 0.01, 0.02, 0.05] {
        for suite in ["A", "unknown"] {
            let d = Distribution::of(&arrival_radii(suite, zeta));
            eprintln!(
                "zeta {zeta}: suite {suite}: arrival radius q1 {:.2} median {:.2} q3 {:.2} max {:.2} km",
                d.q1, d.median, d.q3, d.max
            );
        }
    }
}
