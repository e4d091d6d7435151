//! What can act in an env, and the straight-line oracle.

use crate::env::NavEnv;
use crate::geo::wrap_angle;
use crate::observation::Observation;

/// Anything that picks actions. Learned policies read only `obs`; privileged ones (the oracle,
/// the baselines' field-map search) may read the env's true state.
pub trait Policy {
    /// The name reported in tables and JSON.
    fn name(&self) -> String;
    /// Called at the start of each episode.
    fn reset(&mut self) {}
    /// The action for the current step, in [-1, 1]^2.
    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2];
    /// Called when this policy takes over in a chain (`A>B`), after [`Self::reset`] and before
    /// its first action, with what the stages before it read. Most policies ignore it.
    fn take_over(&mut self, _handed: HandedOver) {}
}

/// What a policy taking over in a chain is told of the episode so far: the lowest F read, and
/// where, km east and north of the vehicle now by its dead reckoning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandedOver {
    pub lowest_f: f64,
    pub lowest_at_km: [f64; 2],
}

/// Steers straight at the goal using the true positions: the upper bound in every table and the
/// check on the metrics. When the goal lies beyond the yaw limit it first turns in place.
#[derive(Clone, Copy, Debug, Default)]
pub struct Oracle;

impl Policy for Oracle {
    fn name(&self) -> String {
        "oracle".into()
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let s = env.state();
        let yaw = wrap_angle(s.bearing_to_goal - s.heading);
        let max_yaw = env.spec().max_yaw;
        let step = if yaw.abs() > max_yaw { 0.0 } else { s.distance_km.min(env.spec().max_step_km) };
        env.action_for(yaw, step)
    }
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn name(&self) -> String {
        (**self).name()
    }

    fn reset(&mut self) {
        (**self).reset()
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        (**self).act(obs, env)
    }

    fn take_over(&mut self, handed: HandedOver) {
        (**self).take_over(handed)
    }
}
