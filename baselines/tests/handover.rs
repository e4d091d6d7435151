//! One policy, then another from the first's stall on (`Handover`, `--policy 'A>B'`), where it
//! matters: L2's small-scale anomalies, read without any error, make local minima of F that the
//! controller's descent cannot leave. Handed to the oracle there, every stalled task ends at
//! its goal; with a stall test that never fires, the handover is the controller itself.

mod common;

use std::cell::RefCell;
use std::rc::Rc;

use geonav_baselines::{Handover, ParallelApproach};
use geonav_common::config::BaselinesConfig;
use geonav_common::evaluate::evaluate;
use geonav_common::geo::{LonLat, distance_and_heading};
use geonav_common::metrics::SuiteSummary;
use geonav_common::observation::Observation;
use geonav_common::policy::{HandedOver, Oracle, Policy};
use geonav_common::{NavEnv, World};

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
    let b_never = BaselinesConfig { parallel_search_stall_steps: never, ..b.clone() };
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

/// `inner`, writing down F as read and where the vehicle truly was at every action, and the
/// length of the step it commanded.
struct Watched<P> {
    inner: P,
    read: Rc<RefCell<Vec<(f64, LonLat, f64)>>>,
}

impl<P: Policy> Policy for Watched<P> {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let m = env.measurement();
        let action = self.inner.act(obs, env);
        self.read.borrow_mut().push((m.objective.value(m.values), env.state().position, env.step_km_of(action)));
        action
    }
}

/// The oracle, writing down what it is told as it takes over, and where the vehicle truly is.
struct Told {
    handed: Rc<RefCell<Option<HandedOver>>>,
    at: Rc<RefCell<Option<LonLat>>>,
}

impl Policy for Told {
    fn name(&self) -> String {
        "told".into()
    }

    fn take_over(&mut self, handed: HandedOver) {
        *self.handed.borrow_mut() = Some(handed);
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        self.at.borrow_mut().get_or_insert(env.state().position);
        Oracle.act(obs, env)
    }
}

#[test]
fn the_policy_taking_over_is_told_the_lowest_reading_so_far_and_where_it_was() {
    let config = common::l2_read_exactly();
    let world = World::new(config.clone()).unwrap();
    let spec = world.env_spec_for("unknown", true).unwrap();
    let tasks = world.tasks(&spec, 77, 40).unwrap();
    let b = config.baselines.clone();
    let mut env = NavEnv::new(spec.clone(), 77).unwrap();
    let mut handed_over = 0;
    for task in tasks {
        let (read, handed, at) = (Rc::default(), Rc::default(), Rc::default());
        let watched = Watched { inner: ParallelApproach::new(&b), read: Rc::clone(&read) };
        let mut chain = Handover::new(watched, Told { handed: Rc::clone(&handed), at: Rc::clone(&at) }, &b);
        chain.reset();
        let mut obs = env.reset_to(task);
        loop {
            let step = env.step(chain.act(&obs, &env));
            if step.terminated || step.truncated {
                break;
            }
            obs = step.obs;
        }
        let (Some(h), Some(now)) = (*handed.borrow(), *at.borrow()) else { continue };
        handed_over += 1;
        let read = read.borrow();
        let lowest = (0..read.len()).min_by(|&a, &b| read[a].0.total_cmp(&read[b].0)).unwrap();
        let (lowest_f, lowest_at, _) = read[lowest];
        assert_eq!(h.lowest_f, lowest_f, "the lowest F the first policy read");
        // Where: by the vehicle's own dead reckoning, exact here but for the sphere, whose
        // turning of the local north the flat sum of the steps since then misses (some 0.3% of
        // the path on these tasks' zigzags of 50 km steps).
        let since_km: f64 = read[lowest..].iter().map(|r| r.2).sum();
        let (km, heading) = distance_and_heading(now, lowest_at, spec.earth_radius_km);
        let truth = [km * heading.cos(), km * heading.sin()];
        let miss = (h.lowest_at_km[0] - truth[0]).hypot(h.lowest_at_km[1] - truth[1]);
        assert!(miss < 0.1 + 0.01 * since_km, "told {:?} km, truly {truth:?} km away, {since_km:.0} km flown since", h.lowest_at_km);
    }
    assert!(handed_over >= 5, "the descent stalls on some tasks ({handed_over} of 40)");
}

/// The noise gate (`parallel_search_stall_at_once_above_nt`, `..._never_above_nt`) reads the
/// launch calibration's spread: with 60 nT of sensor noise, a gate at 30 nT passes the first
/// policy by (the oracle flies every episode from its first step) or keeps it flying (the
/// controller alone), and one at 240 nT changes nothing.
#[test]
fn a_noisy_launch_passes_the_first_policy_by_or_keeps_it_as_the_gate_says() {
    let mut config = common::l2_read_exactly();
    config.world.sensor.noise_nt = 60.0;
    config.world.calibration.at_start = true;
    let world = World::new(config.clone()).unwrap();
    let spec = world.env_spec_for("unknown", true).unwrap();
    // Development tasks (seed 78), not the report's.
    let tasks = world.tasks(&spec, 78, 100).unwrap();
    let b = config.baselines.clone();
    let gated = |at_once: f64, never: f64| BaselinesConfig {
        parallel_search_stall_at_once_above_nt: at_once,
        parallel_search_stall_never_above_nt: never,
        ..b.clone()
    };
    let score = |name: &str, cfg: &BaselinesConfig| {
        let s = SuiteSummary::new("unknown", name, &evaluate(&spec, &tasks, || Handover::new(ParallelApproach::new(&b), Oracle, cfg)));
        eprintln!("{name}: SR {} SPL {:.0} NE {:.1} km, {:.1} steps", s.sr_permille, s.spl_permille, s.ne_km, s.tnt_steps);
        (s.sr_permille, s.spl_permille, s.tnt_steps)
    };
    let oracle = SuiteSummary::new("unknown", "oracle", &evaluate(&spec, &tasks, || Oracle));
    let plain = SuiteSummary::new("unknown", "parallel", &evaluate(&spec, &tasks, || ParallelApproach::new(&b)));
    let handed = score("parallel>oracle", &b);
    assert!(plain.sr_permille + 50.0 < handed.0, "the handover matters here: {} against {}", plain.sr_permille, handed.0);
    assert_eq!(score("passed by above 30 nT", &gated(30.0, 0.0)), (oracle.sr_permille, oracle.spl_permille, oracle.tnt_steps));
    assert_eq!(score("kept above 30 nT", &gated(0.0, 30.0)), (plain.sr_permille, plain.spl_permille, plain.tnt_steps));
    assert_eq!(score("gates at 240 nT", &gated(240.0, 240.0)), handed, "a quieter launch than either gate");
}
