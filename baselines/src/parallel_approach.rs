//! The map-free parallel-approach controller: no map, no learning. It estimates the local
//! gradients of D, I and B_H from its own readings along its path
//! ([`geonav_common::gradient_estimate`]) and flies [`geonav_common::parallel_rule`]: it probes
//! until its readings span two dimensions, then steers along the paper's parallel-approach
//! heading lambda' computed from that estimate, with a step as long as the linearised remaining
//! distance (the Gauss-Newton step of F), at most `parallel_trust` times the path flown so far,
//! so the steps can grow geometrically as the fit's base grows.
//!
//! With `baselines.parallel_search` it also searches once its descent stalls
//! ([`crate::stall_search`]): an outward spiral around its best reading, until F falls well
//! below it.
//!
//! It reads only [`geonav_common::env::Measurement`]: the field where it is, its heading, the
//! task's objective, and the spread of the readings it took at its launch point to calibrate,
//! by which `baselines.parallel_probe_km_per_nt` lengthens a noisy sensor's probes
//! ([`ParallelRule::for_launch_spread`]). Its position is its own dead reckoning from the
//! headings and step lengths it commanded.

use geonav_common::config::BaselinesConfig;
use geonav_common::env::NavEnv;
use geonav_common::gradient_estimate::{GradientEstimate, Memory};
use geonav_common::observation::Observation;
use geonav_common::parallel_rule::ParallelRule;
use geonav_common::policy::Policy;

use crate::stall_search::{SearchAdvice, StallSearch};

/// The controller and its running estimate.
#[derive(Clone, Debug)]
pub struct ParallelApproach {
    /// The rule as configured, and as this episode flies it ([`ParallelRule::for_launch_spread`]).
    configured: ParallelRule,
    rule: ParallelRule,
    estimate: GradientEstimate,
    /// The step length commanded last, km (applied at the next reading).
    commanded_km: f64,
    /// The search once the descent stalls (`baselines.parallel_search`).
    search: Option<StallSearch>,
}

impl ParallelApproach {
    pub fn new(cfg: &BaselinesConfig) -> Self {
        let search = cfg.parallel_search.then(|| StallSearch::from_config(cfg));
        let rule = ParallelRule::new(cfg);
        Self { configured: rule, rule, estimate: GradientEstimate::new(Memory::of(cfg)), commanded_km: 0.0, search }
    }

    /// The current gradient estimate (for tests and diagnostics).
    pub fn estimate(&self) -> &GradientEstimate {
        &self.estimate
    }
}

impl Policy for ParallelApproach {
    fn name(&self) -> String {
        "parallel".into()
    }

    fn reset(&mut self) {
        self.estimate.clear();
        self.commanded_km = 0.0;
        if let Some(s) = &mut self.search {
            s.reset();
        }
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let m = env.measurement();
        if m.steps == 0 {
            self.reset();
            self.rule = self.configured.for_launch_spread(m.launch_spread);
        } else {
            // The heading now is the one the last step was flown along.
            self.estimate.moved(m.heading, self.commanded_km);
        }
        self.estimate.observe(m.values);
        let max_yaw = env.spec().max_yaw;
        let advice = match &mut self.search {
            Some(s) => s.watch(env, self.commanded_km),
            None => SearchAdvice::Descend,
        };
        if advice == SearchAdvice::Restart {
            // A fresh fit from the reading the search found.
            self.estimate.clear();
            self.estimate.observe(m.values);
        }
        self.estimate.scale_memory_to_goal(&m.objective, m.values);
        let (yaw, step_km) = match advice {
            SearchAdvice::Fly { yaw, step_km } => (yaw, step_km),
            SearchAdvice::Restart | SearchAdvice::Descend => {
                let d = self.rule.decide(&self.estimate, &m.objective, m.values, m.heading, max_yaw);
                (d.yaw, d.step_km)
            }
        };
        let action = env.action_for(yaw, step_km);
        self.commanded_km = env.step_km_of(action);
        action
    }
}
