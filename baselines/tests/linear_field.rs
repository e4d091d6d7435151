//! The four bionic methods on a synthetic linear field (D, I and B_H linear in longitude and
//! latitude, so F is a quadratic bowl around every goal): each reaches the goal on nearly all
//! tasks, spends exactly its evaluation budget at every step, and repeats its trajectory for
//! the same seed.

use std::sync::Arc;

use geonav_baselines::{BionicPolicy, Method};
use geonav_common::config::BaselinesConfig;
use geonav_common::config::EnvConfig;
use geonav_common::env::{EnvSpec, NavEnv};
use geonav_common::evaluate::{evaluate, run_episode};
use geonav_common::field::ModelKind;
use geonav_common::geo::wrap_angle;
use geonav_common::grid::{Cell, Grid, GridSpec};
use geonav_common::metrics::SuiteSummary;
use geonav_common::policy::Policy;
use geonav_common::region::{Area, Bounds};
use geonav_common::task::TaskSampler;

fn linear_spec() -> (EnvConfig, Arc<EnvSpec>) {
    linear_spec_with_cells(0.02)
}

/// The linear field on a grid of `cell_deg` cells (the real grid's are 0.01 degrees).
fn linear_spec_with_cells(cell_deg: f64) -> (EnvConfig, Arc<EnvSpec>) {
    let config = EnvConfig::default();
    let bounds = Bounds { lon: [100.0, 110.0], lat: [-30.0, -20.0] };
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
            let (x, y) = (ix as f64 * cell_deg - 5.0, iy as f64 * cell_deg - 5.0);
            let (d, i, bh) = (1.0 + 0.5 * x + 0.1 * y, -50.0 - 0.2 * x + 1.0 * y, 25_000.0 + 400.0 * x - 300.0 * y);
            cells.push(Cell { d_deg: d as f32, i_deg: i as f32, bh_nt: bh as f32, f_nt: 50_000.0 });
        }
    }
    let grid = Grid::from_cells(spec, cells).unwrap().shared();
    let inner = Bounds { lon: [102.0, 108.0], lat: [-28.0, -22.0] };
    let sampler = TaskSampler {
        area: Area::Inside(inner),
        min_km: 30.0,
        max_km: 50.0,
        min_gap_ratio: config.task.min_gap_ratio,
        earth_radius_km: config.motion.earth_radius_km,
    };
    (config.clone(), Arc::new(EnvSpec::new(&config, "linear", grid, bounds, sampler)))
}

/// The linear field with actions relative to the parallel-approach controller (probes of 3 km),
/// and the plain spec whose grid, map and tasks it flies.
fn controller_referenced_spec() -> (EnvConfig, Arc<EnvSpec>) {
    use geonav_common::config::{ObservationMode, StepReference, YawReference};
    let (mut config, plain) = linear_spec();
    config.baselines.parallel_probe_km = 3.0;
    config.observation.mode = ObservationMode::DirectionHeading;
    config.observation.gradient_estimate = true;
    config.motion.yaw_reference = YawReference::Controller;
    config.motion.step_reference = StepReference::Controller;
    (config, plain)
}

#[test]
fn every_method_reaches_the_goal_on_a_linear_field_with_an_equal_budget() {
    let (config, spec) = linear_spec();
    let tasks = spec.sampler.suite(&spec.grid, 1, 200).unwrap();
    for m in Method::ALL {
        let s = SuiteSummary::new("linear", m.name(), &evaluate(&spec, &tasks, || BionicPolicy::new(m, &config.baselines)));
        eprintln!("{}: SR {} SPL {:.0} TNT {:.1}", m.name(), s.sr_permille, s.spl_permille, s.tnt_steps);
        assert!(s.sr_permille >= 950.0, "{} reached the goal on {} per mille of the tasks", m.name(), s.sr_permille);

        // Exactly the budget at every step.
        let mut env = NavEnv::new(spec.clone(), 0).unwrap();
        let mut p = BionicPolicy::new(m, &config.baselines);
        let obs = env.reset_to(tasks[0]);
        for _ in 0..5 {
            let a = p.act(&obs, &env);
            assert_eq!(p.last_evaluations, config.baselines.evaluations_per_step, "{}", m.name());
            if env.step(a).terminated {
                break;
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_trajectory() {
    let (config, spec) = linear_spec();
    let tasks = spec.sampler.suite(&spec.grid, 2, 3).unwrap();
    for m in Method::ALL {
        let trace = |seed: u64| {
            let mut cfg = config.baselines.clone();
            cfg.seed = seed;
            let mut env = NavEnv::new(spec.clone(), 0).unwrap();
            let mut p = BionicPolicy::new(m, &cfg);
            tasks.iter().map(|t| run_episode(&mut env, &mut p, *t, true).1).collect::<Vec<_>>()
        };
        let (a, b, c) = (trace(7), trace(7), trace(8));
        assert_eq!(a, b, "{}: same seed, same trajectories", m.name());
        assert_ne!(a, c, "{}: another seed, other searches", m.name());
    }
}

#[test]
fn the_parallel_approach_controller_reaches_the_goal_on_a_linear_field_and_learns_its_gradient() {
    use geonav_baselines::ParallelApproach;
    let (mut config, spec) = linear_spec();
    // This grid's cells are 2 km (0.02 degrees): a probe must cross a cell to see a change,
    // and steps that grow by the whole path flown (trust 1), as chosen for such probes.
    config.baselines.parallel_probe_km = 3.0;
    config.baselines.parallel_trust = 1.0;
    let tasks = spec.sampler.suite(&spec.grid, 1, 200).unwrap();
    let s = SuiteSummary::new("linear", "parallel", &evaluate(&spec, &tasks, || ParallelApproach::new(&config.baselines)));
    eprintln!("parallel: SR {} SPL {:.0} TNT {:.1}", s.sr_permille, s.spl_permille, s.tnt_steps);
    assert!(s.sr_permille >= 990.0, "parallel reached the goal on {} per mille of the tasks", s.sr_permille);
    // Two short probing steps, then (nearly) straight: far straighter than a zigzag.
    assert!(s.spl_permille >= 800.0, "SPL {}", s.spl_permille);

    // By the goal its estimate is the field's gradient (per km; 1 degree = 111.2 km of
    // latitude, 111.2 cos(lat) km of longitude), within the grid's rounding: readings are
    // rounded to 2 km cells, and across the track only the short probes measure the field.
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    let mut p = ParallelApproach::new(&config.baselines);
    let mut obs = env.reset_to(tasks[0]);
    p.reset();
    loop {
        let step = env.step(p.act(&obs, &env));
        obs = step.obs;
        if step.terminated || step.truncated {
            assert!(step.info.success());
            break;
        }
    }
    let g = p.estimate().gradient().expect("an estimate after probing");
    let lat = env.state().position.lat.to_radians();
    let (km_lon, km_lat) = (111.195 * lat.cos(), 111.195);
    let truth = [[0.5 / km_lon, 0.1 / km_lat], [-0.2 / km_lon, 1.0 / km_lat], [400.0 / km_lon, -300.0 / km_lat]];
    for i in 0..3 {
        let norm = truth[i][0].hypot(truth[i][1]);
        let err = (g[i][0] - truth[i][0]).hypot(g[i][1] - truth[i][1]) / norm;
        assert!(err < 0.4, "parameter {i}: estimate {:?}, truth {:?}, relative error {err}", g[i], truth[i]);
    }
}

#[test]
fn with_the_gradient_estimate_the_env_advises_the_way_to_the_goal_after_an_l_of_steps() {
    let (mut config, _) = linear_spec();
    config.observation.mode = geonav_common::config::ObservationMode::DirectionHeading;
    config.observation.gradient_estimate = true;
    let (_, plain) = linear_spec();
    let spec = Arc::new(EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone()));
    assert_eq!(spec.obs_dim(), 14);
    let task = spec.sampler.suite(&spec.grid, 3, 1).unwrap()[0];
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    let obs = env.reset_to(task);
    assert_eq!(obs.as_slice()[9], 0.0, "one reading: no estimate");
    // 6 km ahead, then 6 km after a 90 degree turn (the yaw limit): an L (cells are 2 km).
    let mut last = obs;
    for a in [[0.0, -0.76], [1.0, -0.76]] {
        last = env.step(a).obs;
    }
    let advice = &last.as_slice()[9..];
    assert_eq!(advice[0], 1.0, "an L of readings gives an estimate: {advice:?}");
    let s = env.state();
    let want = wrap_angle(s.bearing_to_goal - s.heading);
    let got = (advice[2] as f64).atan2(advice[1] as f64);
    assert!(wrap_angle(got - want).abs() < 15f64.to_radians(), "advised {:.1} deg, goal at {:.1} deg", got.to_degrees(), want.to_degrees());
}

#[test]
fn with_the_yaw_from_the_advice_a_zero_turn_follows_it_and_the_oracle_is_still_straight() {
    use geonav_common::config::{ObservationMode, YawReference};
    use geonav_common::policy::Oracle;
    let (mut config, plain) = linear_spec();
    config.observation.mode = ObservationMode::DirectionHeading;
    config.observation.gradient_estimate = true;
    config.motion.yaw_reference = YawReference::Advice;
    let spec = Arc::new(EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone()));
    let tasks = spec.sampler.suite(&spec.grid, 4, 100).unwrap();
    let oracle = SuiteSummary::new("linear", "oracle", &evaluate(&spec, &tasks, || Oracle));
    assert!(oracle.sr_permille == 1000.0 && oracle.spl_permille > 990.0, "oracle {} / {}", oracle.sr_permille, oracle.spl_permille);

    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    env.reset_to(tasks[0]);
    let heading0 = env.state().heading;
    // No estimate yet: a0 turns from the heading (straight on for 0), half a circle per unit
    // (a quarter here); 6 km ahead, then 6 km to the left make an L.
    env.step([0.0, -0.76]);
    assert!(wrap_angle(env.state().heading - heading0).abs() < 1e-9);
    env.step([0.5, -0.76]);
    assert!(wrap_angle(env.state().heading - heading0 - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    let advice = env.gradient_advice().step_km.expect("an estimate after an L");
    let advised = advice[1].atan2(advice[0]);
    let before = env.state().heading;
    env.step([0.0, -0.9]);
    let turned = wrap_angle(advised - before);
    let want = before + turned.clamp(-spec.max_yaw, spec.max_yaw);
    assert!(wrap_angle(env.state().heading - want).abs() < 1e-9, "a0 = 0 follows the advice within the yaw limit");

    // The step length relative to the advice too: a1 = 0 flies the advised length, and the
    // oracle still arrives (its longest step is twice the advice).
    config.motion.step_reference = geonav_common::config::StepReference::Advice;
    let spec = Arc::new(EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone()));
    let oracle = SuiteSummary::new("linear", "oracle", &evaluate(&spec, &tasks, || Oracle));
    assert!(oracle.sr_permille == 1000.0 && oracle.spl_permille > 950.0, "oracle {} / {}", oracle.sr_permille, oracle.spl_permille);
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    env.reset_to(tasks[0]);
    env.step([0.0, -0.76]);
    env.step([0.5, -0.76]);
    let advice = env.gradient_advice().step_km.unwrap();
    let length = advice[0].hypot(advice[1]).min(spec.max_step_km);
    assert!((env.step_km_of([0.0, 0.0]) - length).abs() < 1e-9);
    assert!((env.step([0.0, 0.0]).info.step_km - length).abs() < 1e-9, "a1 = 0 flies the advised length");
}

/// The zero action: with the controller references, the controller itself.
struct Zero;

impl Policy for Zero {
    fn name(&self) -> String {
        "zero".into()
    }
    fn act(&mut self, _: &geonav_common::observation::Observation, _: &NavEnv) -> [f32; 2] {
        [0.0, 0.0]
    }
}

#[test]
fn with_probes_scaled_by_the_launch_spread_the_zero_action_still_flies_the_parallel_controller() {
    // A noisy sensor calibrated at launch and `parallel_probe_km_per_nt`: the env's controller
    // reference lengthens its probes as the baseline does, so the zero action and the
    // controller still fly the same path, and its first probe is longer than configured.
    use geonav_baselines::ParallelApproach;
    use geonav_common::config::{CalibrationConfig, SensorConfig, WorldConfig};
    use geonav_common::disturbance::Disturbances;
    let (mut config, plain) = controller_referenced_spec();
    config.baselines.parallel_probe_km_per_nt = 0.5;
    config.world = WorldConfig {
        sensor: SensorConfig { noise_nt: 15.0, ..SensorConfig::default() },
        calibration: CalibrationConfig { at_start: true, readings: 16, reference_station: false, ..Default::default() },
        ..WorldConfig::default()
    };
    config.validate().unwrap();
    let mut spec = EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone());
    spec.disturbances = Disturbances::new(&config.world, &config.field).unwrap().map(Arc::new);
    assert!(spec.disturbances.is_some(), "a noisy sensor is a disturbed world");
    let spec = Arc::new(spec);
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    for task in spec.sampler.suite(&spec.grid, 5, 10).unwrap() {
        let (_, zero_path) = run_episode(&mut env, &mut Zero, task, true);
        let mut controller = ParallelApproach::new(&config.baselines);
        env.reset_to(task);
        let first_probe_km = env.step_km_of(controller.act(&env.observe(), &env));
        let (_, controller_path) = run_episode(&mut env, &mut ParallelApproach::new(&config.baselines), task, true);
        assert!(first_probe_km > 4.0, "15 nT of noise at 0.5 km per nT: a first probe of {first_probe_km} km");
        assert_eq!(zero_path.len(), controller_path.len(), "the same number of steps");
        for (a, b) in zero_path.iter().zip(&controller_path) {
            assert!((a.lon - b.lon).abs() < 1e-9 && (a.lat - b.lat).abs() < 1e-9, "zero action at {a:?}, controller at {b:?}");
        }
    }
}

#[test]
fn with_the_controller_references_the_zero_action_flies_the_parallel_controller_and_the_oracle_still_arrives() {
    use geonav_baselines::ParallelApproach;
    use geonav_common::policy::Oracle;
    let (config, plain) = controller_referenced_spec();
    config.validate().unwrap();
    let spec = Arc::new(EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone()));
    let tasks = spec.sampler.suite(&spec.grid, 5, 50).unwrap();

    // The zero action, step for step, is the controller (which keeps an estimate of its own).
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    let mut successes = 0;
    for task in &tasks {
        let (zero, zero_path) = run_episode(&mut env, &mut Zero, *task, true);
        let (controller, controller_path) = run_episode(&mut env, &mut ParallelApproach::new(&config.baselines), *task, true);
        assert_eq!(zero_path.len(), controller_path.len(), "the same number of steps");
        for (a, b) in zero_path.iter().zip(&controller_path) {
            assert!((a.lon - b.lon).abs() < 1e-9 && (a.lat - b.lat).abs() < 1e-9, "zero action at {a:?}, controller at {b:?}");
        }
        assert_eq!(zero, controller);
        successes += zero.success as usize;
    }
    assert!(successes >= 49, "the zero action reached {successes} of 50 goals");

    // Every heading and length stays reachable: the oracle, through action_for, still arrives.
    let oracle = SuiteSummary::new("linear", "oracle", &evaluate(&spec, &tasks, || Oracle));
    assert!(oracle.sr_permille == 1000.0 && oracle.spl_permille > 990.0, "oracle {} / {}", oracle.sr_permille, oracle.spl_permille);
}

#[test]
fn a_residual_only_while_probing_moves_the_probes_and_then_leaves_the_controller_alone_and_on_the_probe_headings_only_turns_them() {
    use geonav_common::config::ControllerResidual;
    /// Asks `action` on every step, or only on the first `for_steps`, and zero after them.
    struct Fixed {
        action: [f32; 2],
        for_steps: u32,
    }
    impl Policy for Fixed {
        fn name(&self) -> String {
            "fixed".into()
        }
        fn act(&mut self, _: &geonav_common::observation::Observation, env: &NavEnv) -> [f32; 2] {
            if env.measurement().steps < self.for_steps { self.action } else { [0.0, 0.0] }
        }
    }
    let (config, plain) = controller_referenced_spec();
    let paths = |residual: ControllerResidual, action: [f32; 2]| {
        let mut config = config.clone();
        config.motion.controller_residual = residual;
        config.validate().unwrap();
        let spec = Arc::new(EnvSpec::new(&config, "linear", plain.grid.clone(), plain.map, plain.sampler.clone()));
        let task = spec.sampler.suite(&spec.grid, 5, 1).unwrap()[0];
        let mut env = NavEnv::new(spec, 0).unwrap();
        [u32::MAX, 2, 0].map(|for_steps| run_episode(&mut env, &mut Fixed { action, for_steps }, task, true).1)
    };
    let same = |a: &[geonav_common::geo::LonLat], b: &[geonav_common::geo::LonLat]| {
        a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p.lon - q.lon).abs() < 1e-9 && (p.lat - q.lat).abs() < 1e-9)
    };
    let [always, probes_only, zero] = paths(ControllerResidual::WhileProbing, [0.3, -0.05]);
    assert!(same(&always, &probes_only), "after the two probes the action must be ignored");
    assert!(!same(&always, &zero), "the action must move the probes");
    let [always, probes_only, _] = paths(ControllerResidual::Always, [0.3, -0.05]);
    assert!(!same(&always, &probes_only), "with \"always\" the action acts on every step");
    // "probe_headings": the probes turn as asked, their lengths stay the controller's.
    let [headings_always, _, _] = paths(ControllerResidual::ProbeHeadings, [0.3, -0.05]);
    let [_, turns_only, _] = paths(ControllerResidual::WhileProbing, [0.3, 0.0]);
    let [_, turned_and_shortened, _] = paths(ControllerResidual::WhileProbing, [0.3, -0.05]);
    assert!(same(&headings_always, &turns_only), "with \"probe_headings\" only a0 of the probes acts");
    assert!(!same(&headings_always, &turned_and_shortened), "with \"probe_headings\" a1 must not act");
}

#[test]
fn without_a_map_every_method_reaches_most_goals_every_evaluation_is_one_flown_step_and_the_same_seed_flies_the_same_path() {
    use geonav_baselines::TrialFlight;
    use geonav_common::config::TrialStep;
    // The real grid's cells (0.01 degrees), for which the shortest flight is chosen.
    let (config, spec) = linear_spec_with_cells(0.01);
    let tasks = spec.sampler.suite(&spec.grid, 6, 100).unwrap();
    let mut env = NavEnv::new(spec.clone(), 0).unwrap();
    let by_f = BaselinesConfig { trial_step: TrialStep::ByF, ..config.baselines.clone() };
    for m in Method::ALL {
        // The default, the paper's fixed 5 km flights: the goal's neighbourhood on every task,
        // landing within the arrival radius on some.
        let s = SuiteSummary::new("linear", m.name(), &evaluate(&spec, &tasks, || TrialFlight::new(m, &config.baselines)));
        eprintln!("{} without a map: SR {} SPL {:.0} TNT {:.1} NE {:.1}", m.name(), s.sr_permille, s.spl_permille, s.tnt_steps, s.ne_km);
        assert!(s.sr_permille >= 250.0 && s.ne_km < 5.0, "{} without a map: SR {} NE {} km", m.name(), s.sr_permille, s.ne_km);
        // Trial and error: far from a straight path.
        assert!(s.spl_permille < 700.0, "{}: SPL {}", m.name(), s.spl_permille);
        // Flights that shorten with sqrt(F): most goals within the 250 steps; AFSA fewer (410
        // per mille): its prey behaviour flies up to `afsa_try_number` tries per fish and
        // iteration (docs/baselines.md).
        let s = SuiteSummary::new("linear", m.name(), &evaluate(&spec, &tasks, || TrialFlight::new(m, &by_f)));
        eprintln!(
            "{} without a map, by_f: SR {} SPL {:.0} TNT {:.1} NE {:.1}",
            m.name(),
            s.sr_permille,
            s.spl_permille,
            s.tnt_steps,
            s.ne_km
        );
        let most = if m == Method::Afsa { 350.0 } else { 500.0 };
        assert!(s.sr_permille >= most, "{} without a map (by_f) reached {} per mille of the goals", m.name(), s.sr_permille);

        // With the fixed step every flight is that long; the other steps turn in place (to a
        // heading beyond the yaw limit).
        let fixed = &config.baselines;
        let mut p = TrialFlight::new(m, fixed);
        let mut obs = env.reset_to(tasks[0]);
        p.reset();
        let mut headings = Vec::new();
        loop {
            let step = env.step(p.act(&obs, &env));
            let km = step.info.step_km;
            assert!((km - fixed.step_km).abs() < 1e-4 || km == 0.0, "{}: a step of {km} km", m.name());
            headings.push(step.info.heading);
            obs = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }
        assert!(headings.len() > config.baselines.population, "{}: the first population alone takes a step per member", m.name());
        let (_, a) = run_episode(&mut env, &mut TrialFlight::new(m, &config.baselines), tasks[1], true);
        let (_, b) = run_episode(&mut env, &mut TrialFlight::new(m, &config.baselines), tasks[1], true);
        assert_eq!(a, b, "{}: the same seed flies the same path", m.name());
        let other = BaselinesConfig { seed: 1, ..config.baselines.clone() };
        let (_, c) = run_episode(&mut env, &mut TrialFlight::new(m, &other), tasks[1], true);
        assert_ne!(a, c, "{}: another seed searches differently", m.name());
    }
}

/// The linear field's grid with every node outside `keep` replaced by another field (the
/// same shape, other gradients).
fn grid_kept_only_at(plain: &Arc<EnvSpec>, keep: &std::collections::HashSet<(u32, u32)>) -> Arc<Grid> {
    let grid = &plain.grid;
    let spec = grid.spec().clone();
    let (nx, ny) = (spec.nx(), spec.ny());
    let mut cells = Vec::with_capacity(nx * ny);
    for iy in 0..ny as u32 {
        for ix in 0..nx as u32 {
            let c = geonav_common::grid::CellIndex { ix, iy };
            cells.push(if keep.contains(&(ix, iy)) {
                grid.cell(c)
            } else {
                let (x, y) = (ix as f64 * 0.02 - 5.0, iy as f64 * 0.02 - 5.0);
                let (d, i, bh) = (3.0 - 0.7 * x + 0.4 * y, -45.0 + 0.6 * x - 0.3 * y, 27_000.0 - 250.0 * x + 500.0 * y);
                Cell { d_deg: d as f32, i_deg: i as f32, bh_nt: bh as f32, f_nt: 50_000.0 }
            });
        }
    }
    Grid::from_cells(spec, cells).unwrap().shared()
}

#[test]
fn without_a_map_no_method_reads_the_field_off_its_path() {
    use geonav_baselines::{ParallelApproach, TrialFlight};
    // Fly each task, then fly it again on a grid that keeps the field only at the nodes the
    // first flight visited (and at the goal): a method that read the field anywhere else would
    // see other values there and fly differently.
    let (mut config, plain) = linear_spec();
    config.baselines.parallel_probe_km = 3.0;
    let tasks = plain.sampler.suite(&plain.grid, 7, 20).unwrap();
    type MakePolicy = Box<dyn Fn() -> Box<dyn Policy>>;
    let methods: Vec<(String, MakePolicy)> = Method::ALL
        .into_iter()
        .map(|m| {
            let b = config.baselines.clone();
            (m.name().to_string(), Box::new(move || Box::new(TrialFlight::new(m, &b)) as Box<dyn Policy>) as MakePolicy)
        })
        .chain(std::iter::once({
            let b = config.baselines.clone();
            ("parallel".to_string(), Box::new(move || Box::new(ParallelApproach::new(&b)) as Box<dyn Policy>) as MakePolicy)
        }))
        .collect();
    for (name, make) in &methods {
        for task in &tasks {
            let mut env = NavEnv::new(plain.clone(), 0).unwrap();
            let (_, path) = run_episode(&mut env, make().as_mut(), *task, true);
            let mut keep: std::collections::HashSet<(u32, u32)> =
                path.iter().filter_map(|p| plain.grid.locate(*p)).map(|c| (c.ix, c.iy)).collect();
            let goal = plain.grid.locate_clamped(task.goal);
            keep.insert((goal.ix, goal.iy));
            let elsewhere = Arc::new(EnvSpec::new(&config, "linear", grid_kept_only_at(&plain, &keep), plain.map, plain.sampler.clone()));
            let mut env = NavEnv::new(elsewhere, 0).unwrap();
            let (_, again) = run_episode(&mut env, make().as_mut(), *task, true);
            assert_eq!(path, again, "{name}: the path changed with the field off it");
        }
    }
}
