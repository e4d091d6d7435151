//! The four search methods behind one call. PSO, DE and the real-coded GA are
//! `metaheuristics-nature`'s, with its default parameters (PSO: cognition 2.05, social 2.05,
//! velocity 1.3; DE: strategy C1F1, F 0.6, CR 0.9; RGA: crossover 0.95, mutation 0.05,
//! win 0.95, delta 5), run on a one-dimensional [`SearchProblem`] until it is done: the map
//! look-ahead's heading problem (until its evaluation budget is spent) or the map-free trial
//! flights (until the episode ends). AFSA is [`crate::afsa`].

use geonav_common::task::{Task, derive_seed};
use metaheuristics_nature as mh;
use mh::{Bounded, ObjFunc};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::afsa::{AfsaParams, School};

/// A bionic navigation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Pso,
    Afsa,
    De,
    Ga,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Afsa, Method::De, Method::Ga, Method::Pso];

    pub fn name(self) -> &'static str {
        match self {
            Method::Pso => "pso",
            Method::Afsa => "afsa",
            Method::De => "de",
            Method::Ga => "ga",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// A search seed for `task` from `base` (`baselines.seed`): the same task gets the same seed
/// however episodes are scheduled.
pub fn task_seed(base: u64, task: &Task) -> u64 {
    let t = task;
    [t.start.lon, t.start.lat, t.goal.lon, t.goal.lat, t.heading].iter().fold(base, |h, v| derive_seed(h, v.to_bits()))
}

/// The search interval: the turn, as a fraction of the yaw limit (map look-ahead), or the
/// heading, as a fraction of half a circle (map-free).
const BOUND: [[f64; 2]; 1] = [[-1.0, 1.0]];

/// What a search minimises: F of a candidate in [-1, 1], until the problem says it is done.
pub trait SearchProblem {
    fn evaluate(&self, x: f64) -> f64;
    fn done(&self) -> bool;
}

struct Objective<'p, P>(&'p P);

impl<P: SearchProblem> Bounded for Objective<'_, P> {
    fn bound(&self) -> &[[f64; 2]] {
        &BOUND
    }
}

impl<P: SearchProblem> ObjFunc for Objective<'_, P> {
    type Ys = f64;
    fn fitness(&self, xs: &[f64]) -> f64 {
        self.0.evaluate(xs[0])
    }
}

fn crate_search<C: mh::AlgCfg, P: SearchProblem>(cfg: C, problem: &P, population: usize, seed: u64) -> f64 {
    let s = mh::Solver::build(cfg, Objective(problem)).seed(seed).pop_num(population).task(|ctx| ctx.func.0.done()).solve();
    s.as_best_xs()[0]
}

/// The best `x` `method` finds for `problem`, searching until the problem is done.
pub fn search<P: SearchProblem>(method: Method, problem: &P, population: usize, afsa: AfsaParams, seed: u64) -> f64 {
    match method {
        Method::Pso => crate_search(mh::Pso::default(), problem, population, seed),
        Method::De => crate_search(mh::De::default(), problem, population, seed),
        Method::Ga => crate_search(mh::Rga::default(), problem, population, seed),
        Method::Afsa => {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let mut f = |x: f64| problem.evaluate(x);
            let mut school = School::new(AfsaParams { fish: population, ..afsa }, -1.0, 1.0, &mut rng, &mut f);
            while !problem.done() {
                school.iterate(&mut rng, &mut f);
            }
            school.best.0
        }
    }
}
