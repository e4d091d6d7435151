//! The map-free parallel-approach controller: no map, no learning. It estimates the local
//! gradients of D, I and B_H from its own readings along its path
//! ([`geonav_common::gradient_estimate`]), and steers along the paper's parallel-approach heading
//! lambda' computed from that estimate, with a step as long as the linearised remaining
//! distance (the Gauss-Newton step of F, capped at the longest step). A plane fitted to readings
//! a few kilometres apart, each rounded to its grid cell, is not good for 50 km: a step is at
//! most `parallel_trust` times the path flown so far, so the steps can grow geometrically as
//! the fit's base grows.
//!
//! Until its readings span two dimensions it probes: a short step straight ahead, then a short
//! step after the largest turn, which puts three readings on an L. Where lambda' lies beyond
//! the yaw limit it turns in place (a step of length zero), as the straight-line oracle does.
//!
//! It reads only [`geonav_common::env::Measurement`]: the field where it is, its heading, the
//! task's objective. Its position is its own dead reckoning from the headings and step lengths
//! it commanded.

use geonav_common::config::BaselinesConfig;
use geonav_common::env::NavEnv;
use geonav_common::geo::wrap_angle;
use geonav_common::gradient_estimate::GradientEstimate;
use geonav_common::observation::Observation;
use geonav_common::policy::Policy;

/// The controller and its running estimate.
#[derive(Clone, Debug)]
pub struct ParallelApproach {
    probe_km: f64,
    trust: f64,
    estimate: GradientEstimate,
    /// The step length commanded last, km (applied at the next reading).
    commanded_km: f64,
}

impl ParallelApproach {
    pub fn new(cfg: &BaselinesConfig) -> Self {
        Self {
            probe_km: cfg.parallel_probe_km,
            trust: cfg.parallel_trust,
            estimate: GradientEstimate::new(cfg.parallel_memory_km),
            commanded_km: 0.0,
        }
    }

    /// The current gradient estimate (for tests and diagnostics).
    pub fn estimate(&self) -> &GradientEstimate {
        &self.estimate
    }

    /// (yaw, step km) for the current reading.
    fn decide(&self, env: &NavEnv) -> (f64, f64) {
        let m = env.measurement();
        let max_yaw = env.spec().max_yaw;
        let step = self.estimate.gradient().and_then(|g| m.objective.gauss_newton_step(m.values, &g));
        let Some([dx, dy]) = step else {
            // Probe: ahead first, then after the largest turn (an L of readings).
            let yaw = if self.estimate.readings() <= 1 { 0.0 } else { max_yaw };
            return (yaw, self.probe_km);
        };
        let yaw = wrap_angle(dy.atan2(dx) - m.heading);
        if yaw.abs() > max_yaw {
            (yaw.signum() * max_yaw, 0.0)
        } else {
            // A plane fitted over a short path is not trusted far beyond it.
            let trusted_km = (self.trust * self.estimate.path_km()).max(self.probe_km);
            (yaw, dx.hypot(dy).min(trusted_km))
        }
    }
}

impl Policy for ParallelApproach {
    fn name(&self) -> String {
        "parallel".into()
    }

    fn reset(&mut self) {
        self.estimate.clear();
        self.commanded_km = 0.0;
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let m = env.measurement();
        if m.steps == 0 {
            self.reset();
        } else {
            // The heading now is the one the last step was flown along.
            self.estimate.moved(m.heading, self.commanded_km);
        }
        self.estimate.observe(m.values);
        let (yaw, km) = self.decide(env);
        let action = env.action_for(yaw, km);
        self.commanded_km = env.step_km_of(action);
        action
    }
}
