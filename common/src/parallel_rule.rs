//! The decision rule of the map-free parallel-approach controller: from a gradient estimate
//! fitted to the vehicle's own readings ([`crate::gradient_estimate`]) and what it measures
//! now, the turn and the step length to fly. The controller baseline
//! (`geonav_baselines::parallel_approach`) flies it as it is; the env's `"controller"` motion
//! references (`motion.yaw_reference`, `motion.step_reference`) make a policy's action a
//! residual on it.
//!
//! Until the readings span two dimensions it probes: a short step straight ahead, then a short
//! step after the largest turn, which puts three readings on an L. Then it steers along the
//! Gauss-Newton step of F on the estimated gradients (the paper's parallel-approach heading
//! lambda'), as long as that step, capped at `trust` times the path the fit rests on (a plane
//! fitted over a few kilometres is not good for 50); where the direction lies beyond the yaw
//! limit it turns in place (a step of length zero), as the straight-line oracle does.

use crate::config::BaselinesConfig;
use crate::geo::wrap_angle;
use crate::gradient_estimate::GradientEstimate;
use crate::objective::Objective;

/// The rule's two parameters (`baselines.parallel_probe_km`, `baselines.parallel_trust`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelRule {
    /// Each of the two probing steps, km.
    pub probe_km: f64,
    /// A step is at most this many times the path flown so far (and at least `probe_km`).
    pub trust: f64,
}

/// One decision: the turn from the heading (radians, within the yaw limit) and the step, km.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelDecision {
    pub yaw: f64,
    pub step_km: f64,
    /// Whether this is a probing step (the readings do not span two dimensions yet).
    pub probing: bool,
}

impl ParallelRule {
    pub fn new(cfg: &BaselinesConfig) -> Self {
        Self { probe_km: cfg.parallel_probe_km, trust: cfg.parallel_trust }
    }

    /// The decision at the reading `values` with `heading`, for `objective`, given the estimate
    /// over the readings so far (including `values`) and the largest turn `max_yaw`.
    pub fn decide(
        &self,
        estimate: &GradientEstimate,
        objective: &Objective,
        values: [f64; 3],
        heading: f64,
        max_yaw: f64,
    ) -> ParallelDecision {
        let step = estimate.gradient().and_then(|g| objective.gauss_newton_step(values, &g));
        let Some([dx, dy]) = step else {
            // Probe: ahead first, then after the largest turn (an L of readings).
            let yaw = if estimate.readings() <= 1 { 0.0 } else { max_yaw };
            return ParallelDecision { yaw, step_km: self.probe_km, probing: true };
        };
        let yaw = wrap_angle(dy.atan2(dx) - heading);
        if yaw.abs() > max_yaw {
            ParallelDecision { yaw: yaw.signum() * max_yaw, step_km: 0.0, probing: false }
        } else {
            // A plane fitted over a short path is not trusted far beyond it.
            let trusted_km = (self.trust * estimate.path_km()).max(self.probe_km);
            ParallelDecision { yaw, step_km: dx.hypot(dy).min(trusted_km), probing: false }
        }
    }
}
