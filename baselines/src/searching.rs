//! Any policy with the stall search of [`crate::stall_search`] around it (`geonav eval
//! --policy P+search`): the policy flies until F, as read, stops falling near its best reading;
//! then the search's outward spiral around that reading flies until a reading falls below half
//! that best (`baselines.parallel_search_found`), and the policy starts afresh from there. This
//! gives a policy without a memory of its best reading (a learned student) what
//! `baselines.parallel_search` gives the controller, where the field's small-scale anomalies
//! make local minima of F (docs/baselines.md).
//!
//! The search reads only what the vehicle does: F of its readings against the goal it was
//! told, its compass heading, and its own dead reckoning of the steps it commanded.

use geonav_common::NavEnv;
use geonav_common::config::BaselinesConfig;
use geonav_common::observation::Observation;
use geonav_common::policy::{HandedOver, Policy};

use crate::stall_search::{SearchAdvice, StallSearch};

/// `inner`, searching once its descent stalls (`baselines.parallel_search_stall_steps`,
/// `baselines.parallel_search_spacing_km`).
#[derive(Clone, Debug)]
pub struct Searching<P> {
    inner: P,
    search: StallSearch,
    /// The step length the last action commanded, km.
    commanded_km: f64,
}

impl<P> Searching<P> {
    pub fn new(inner: P, cfg: &BaselinesConfig) -> Self {
        Self { inner, search: StallSearch::from_config(cfg), commanded_km: 0.0 }
    }

    /// The policy inside.
    pub fn inner(&self) -> &P {
        &self.inner
    }
}

impl<P: Policy> Policy for Searching<P> {
    fn name(&self) -> String {
        format!("{}+search", self.inner.name())
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.search.reset();
        self.commanded_km = 0.0;
    }

    fn take_over(&mut self, handed: HandedOver) {
        self.search.take_over(handed);
        self.search.jump_at_once();
        self.inner.take_over(handed);
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let action = match self.search.watch(env, self.commanded_km) {
            SearchAdvice::Fly { yaw, step_km } => env.action_for(yaw, step_km),
            SearchAdvice::Descend => self.inner.act(obs, env),
            SearchAdvice::Restart => {
                // What the policy remembers of its flight before the spiral no longer holds.
                self.inner.reset();
                self.inner.act(obs, env)
            }
        };
        self.commanded_km = env.step_km_of(action);
        action
    }
}
