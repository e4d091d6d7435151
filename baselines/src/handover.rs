//! One policy, then another once the first's descent stalls (`geonav eval --policy 'A>B'`): `A`
//! flies until F, as read, stops falling near its best reading (the stall test of
//! [`crate::stall_search`], with its keys), and from that step to the episode's end `B` flies,
//! starting afresh. The stall is where a descent of F meets one of the small-scale anomalies'
//! local minima; there a policy that steers by another rule than the descent (a learned
//! student) can leave it, where a search around it or the descent itself would not.
//!
//! As it hands over it tells `B` the lowest F read so far, and where ([`Policy::take_over`]):
//! a search with `baselines.parallel_search_jump_from = "episode"` starts its jumps there.
//!
//! Like the search, the handover reads only what the vehicle does: F of its readings against
//! the goal it was told, its compass heading, and its own dead reckoning of the steps it
//! commanded.

use geonav_common::NavEnv;
use geonav_common::config::BaselinesConfig;
use geonav_common::observation::Observation;
use geonav_common::policy::{HandedOver, Policy};

use crate::stall_search::{SearchAdvice, StallSearch};

/// `first`, and `then` from its first stall on.
#[derive(Clone, Debug)]
pub struct Handover<A, B> {
    first: A,
    then: B,
    stall: StallSearch,
    /// The step length the last action commanded, km.
    commanded_km: f64,
    /// Whether `then` has taken over this episode.
    handed_over: bool,
}

impl<A, B> Handover<A, B> {
    /// `first` until the stall test of `baselines.parallel_search_stall_steps`,
    /// `parallel_search_spacing_km` and `parallel_search_window` finds it stalled, then `then`.
    pub fn new(first: A, then: B, cfg: &BaselinesConfig) -> Self {
        Self { first, then, stall: StallSearch::from_config(cfg), commanded_km: 0.0, handed_over: false }
    }

    /// The policy that flies first.
    pub fn first(&self) -> &A {
        &self.first
    }

    /// The policy that takes over.
    pub fn then(&self) -> &B {
        &self.then
    }
}

impl<A: Policy, B: Policy> Policy for Handover<A, B> {
    fn name(&self) -> String {
        format!("{}>{}", self.first.name(), self.then.name())
    }

    fn reset(&mut self) {
        self.first.reset();
        self.then.reset();
        self.stall.reset();
        self.commanded_km = 0.0;
        self.handed_over = false;
    }

    /// A chain within a chain: the stall test and the policy flying first learn what was read
    /// before, and hand it on with their own readings.
    fn take_over(&mut self, handed: HandedOver) {
        self.stall.take_over(handed);
        self.first.take_over(handed);
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        if self.handed_over {
            return self.then.act(obs, env);
        }
        match self.stall.watch(env, self.commanded_km) {
            SearchAdvice::Descend | SearchAdvice::Restart => {
                let action = self.first.act(obs, env);
                self.commanded_km = env.step_km_of(action);
                action
            }
            // The stall test would start its spiral here: the second policy takes over instead.
            SearchAdvice::Fly { .. } => {
                self.handed_over = true;
                self.then.reset();
                self.then.take_over(self.stall.handed_on());
                self.then.act(obs, env)
            }
        }
    }
}
