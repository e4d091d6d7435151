//! The cached grid against direct model evaluation, and its gradients against finite
//! differences of the model.

use geonav_common::geo::{EARTH_RADIUS_KM, LonLat};
use geonav_tests::world::default_world;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

#[test]
fn cells_hold_the_model_values_at_their_nodes() {
    let world = default_world();
    let (grid, _) = world.grid(world.config().map.bounds).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for _ in 0..500 {
        let p = LonLat::new(rng.random_range(90.0..135.0), rng.random_range(-35.0..-10.0));
        let c = grid.locate(p).unwrap();
        let node = grid.position(c);
        assert!((node.lon - p.lon).abs() <= 0.005 + 1e-9 && (node.lat - p.lat).abs() <= 0.005 + 1e-9);
        let v = world.model().at(node.lon, node.lat).unwrap();
        let cell = grid.cell(c);
        assert!((cell.d_deg as f64 - v.d_deg).abs() < 1e-4, "D at {node:?}");
        assert!((cell.i_deg as f64 - v.i_deg).abs() < 1e-4, "I at {node:?}");
        assert!((cell.bh_nt as f64 - v.h_nt).abs() < 0.01, "B_H at {node:?}");
        assert!((cell.f_nt as f64 - v.f_nt).abs() < 0.01, "F at {node:?}");
    }
}

#[test]
fn gradients_match_finite_differences_of_the_model() {
    let world = default_world();
    let (grid, _) = world.grid(world.config().map.bounds).unwrap();
    let model = world.model();
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let h_km = 0.5;
    for _ in 0..300 {
        let p = LonLat::new(rng.random_range(90.5..134.5), rng.random_range(-34.5..-10.5));
        let c = grid.locate(p).unwrap();
        let node = grid.position(c);
        let g = grid.gradient(c);
        // Independent finite differences of the model itself, +-0.5 km around the node.
        let dlat = (h_km / EARTH_RADIUS_KM).to_degrees();
        let dlon = dlat / node.lat.to_radians().cos();
        let at = |lon: f64, lat: f64| {
            let v = model.at(lon, lat).unwrap();
            [v.d_deg, v.i_deg, v.h_nt]
        };
        let (e, w) = (at(node.lon + dlon, node.lat), at(node.lon - dlon, node.lat));
        let (n, s) = (at(node.lon, node.lat + dlat), at(node.lon, node.lat - dlat));
        for k in 0..3 {
            let east = (e[k] - w[k]) / (2.0 * h_km);
            let north = (n[k] - s[k]) / (2.0 * h_km);
            let scale = east.hypot(north).max(1e-12);
            let err = (g[k][0] - east).hypot(g[k][1] - north);
            // f32 storage and the 1.1 km stencil leave well under 1% of the gradient.
            assert!(err / scale < 0.01, "param {k} at {node:?}: grid {:?} model ({east}, {north})", g[k]);
        }
    }
}
