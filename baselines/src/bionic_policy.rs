//! A bionic method with map look-ahead as a policy (`baselines.sensing = "map_lookahead"`,
//! labelled `PSO+map` and so on): at each step, the turn its search over F one step ahead on
//! the field map finds best, and the fixed step length. The search is seeded by the method's
//! seed, the task and the step number, so a trajectory depends on nothing else (not on which
//! thread or in which order episodes run).

use geonav_common::config::BaselinesConfig;
use geonav_common::env::NavEnv;
use geonav_common::observation::Observation;
use geonav_common::policy::Policy;
use geonav_common::task::derive_seed;

use crate::afsa::AfsaParams;
use crate::heading_problem::HeadingProblem;
use crate::method::{Method, search, task_seed};

/// A method with its settings.
#[derive(Clone, Debug)]
pub struct BionicPolicy {
    pub method: Method,
    pub cfg: BaselinesConfig,
    /// F evaluations of the last step (for the equal-budget check).
    pub last_evaluations: u64,
}

impl BionicPolicy {
    pub fn new(method: Method, cfg: &BaselinesConfig) -> Self {
        Self { method, cfg: cfg.clone(), last_evaluations: 0 }
    }

    fn step_seed(&self, env: &NavEnv) -> u64 {
        let s = env.state();
        derive_seed(task_seed(self.cfg.seed, &s.task), s.steps as u64 * 4 + self.method as u64)
    }
}

impl Policy for BionicPolicy {
    fn name(&self) -> String {
        format!("{}+map", self.method.name().to_uppercase())
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let c = &self.cfg;
        let problem = HeadingProblem::new(env, c.step_km, c.evaluations_per_step);
        let x = search(self.method, &problem, c.population, AfsaParams::from_config(c), self.step_seed(env));
        self.last_evaluations = problem.evaluations();
        env.action_for(x * env.spec().max_yaw, c.step_km)
    }
}
