//! A field with a trap: a wall of higher F across the map between start and goal, so that F
//! has a local minimum at the wall's foot, on the start's side. A bionic method without a map
//! keeps only the flights that lowered F (`baselines.trial_return`), so it cannot cross a
//! ridge wider than its longest flight: it stops at the foot, as docs/baselines.md says.

use std::sync::Arc;

use geonav_baselines::{Method, TrialFlight};
use geonav_common::config::EnvConfig;
use geonav_common::env::{EnvSpec, NavEnv};
use geonav_common::evaluate::run_episode;
use geonav_common::field::ModelKind;
use geonav_common::geo::LonLat;
use geonav_common::grid::{Cell, Grid, GridSpec};
use geonav_common::region::{Area, Bounds};
use geonav_common::task::{Task, TaskSampler};

/// The wall's centre (longitude) and half-width (degrees), and the tasks' start and goal.
const WALL_LON: f64 = 105.0;
const WALL_WIDTH: f64 = 0.1;
const START_LON: f64 = WALL_LON - 0.25;
const GOAL_LON: f64 = WALL_LON + 0.15;

/// The along-track profile (degrees): falls towards the goal, with a dip of 0.5 at the wall
/// that makes every parameter's gap larger there. Its local minimum of |profile| on the start's
/// side is at `u = (lon - WALL_LON) / WALL_WIDTH` of about -1.66.
fn profile(lon: f64) -> f64 {
    let u = (lon - WALL_LON) / WALL_WIDTH;
    (lon - GOAL_LON) - 0.5 * (-u * u).exp()
}

fn trap_spec() -> (EnvConfig, Arc<EnvSpec>) {
    let config = EnvConfig::default();
    let bounds = Bounds { lon: [103.0, 107.0], lat: [-27.0, -23.0] };
    let cell_deg = 0.01;
    let spec = GridSpec {
        model: ModelKind::Igrf14,
        date: geonav_common::field::parse_date("2025-01-01").unwrap(),
        altitude_km: 0.0,
        bounds,
        cell_deg,
        crust: None,
    };
    let (nx, ny) = (spec.nx(), spec.ny());
    let mut cells = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let (lon, lat) = (bounds.lon[0] + ix as f64 * cell_deg, bounds.lat[0] + iy as f64 * cell_deg);
            let (p, dy) = (profile(lon), lat + 25.0);
            let (d, i, bh) = (1.0 + p + dy, -50.0 + 0.7 * p - dy, 25_000.0 + 400.0 * (p + 0.5 * dy));
            cells.push(Cell { d_deg: d as f32, i_deg: i as f32, bh_nt: bh as f32, f_nt: 50_000.0 });
        }
    }
    let grid = Grid::from_cells(spec, cells).unwrap().shared();
    let sampler = TaskSampler {
        area: Area::Inside(bounds),
        min_km: 30.0,
        max_km: 50.0,
        min_gap_ratio: config.task.min_gap_ratio,
        earth_radius_km: config.motion.earth_radius_km,
    };
    (config.clone(), Arc::new(EnvSpec::new(&config, "trap", grid, bounds, sampler)))
}

#[test]
fn the_profile_has_a_local_minimum_before_the_wall() {
    let trap = (0..250).map(|k| START_LON + k as f64 * 0.001).min_by(|a, b| profile(*a).abs().total_cmp(&profile(*b).abs())).unwrap();
    let u = (trap - WALL_LON) / WALL_WIDTH;
    assert!((-1.8..-1.5).contains(&u), "the trap at u = {u}");
    assert!(profile(WALL_LON).abs() > profile(START_LON).abs(), "the wall is higher than the start");
    assert!(profile(trap).abs() > 0.3, "F at the trap is far from the goal's");
}

#[test]
fn a_map_free_bionic_method_stops_at_the_foot_of_a_wall_of_f() {
    let (config, spec) = trap_spec();
    let tasks: Vec<Task> = (0..10)
        .map(|k| {
            let lat = -25.5 + 0.1 * k as f64;
            Task { start: LonLat { lon: START_LON, lat }, goal: LonLat { lon: GOAL_LON, lat }, heading: k as f64 * 0.6 }
        })
        .collect();
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    for m in Method::ALL {
        let mut reached = 0;
        let mut beyond = 0;
        let mut near_trap = 0;
        for task in &tasks {
            let (episode, path) = run_episode(&mut env, &mut TrialFlight::new(m, &config.baselines), *task, true);
            reached += episode.success as usize;
            // Every position of the path stays on the start's side of the wall's top.
            beyond += path.iter().any(|p| p.lon > WALL_LON - 0.2 * WALL_WIDTH) as usize;
            let end = path.last().unwrap();
            let u = (end.lon - WALL_LON) / WALL_WIDTH;
            eprintln!("{}: ended at u = {u:.2} ({:?})", m.name(), episode.outcome);
            near_trap += (-2.3..-1.0).contains(&u) as usize;
        }
        assert_eq!(reached, 0, "{}: crossed the wall to the goal {reached} times", m.name());
        assert_eq!(beyond, 0, "{}: passed the wall's top {beyond} times", m.name());
        assert!(near_trap >= 8, "{}: only {near_trap} of 10 episodes ended by the trap (u about -1.66)", m.name());
    }
}
