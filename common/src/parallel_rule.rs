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
//! limit it turns in place (a step of length zero), as the straight-line oracle does, or with
//! `baselines.parallel_wide_turn = "flying"` turns by the limit and flies the step's projection
//! on the new heading.

use crate::config::{BaselinesConfig, WideTurn};
use crate::geo::wrap_angle;
use crate::gradient_estimate::GradientEstimate;
use crate::objective::Objective;

/// The rule's parameters (`baselines.parallel_probe_km`, `baselines.parallel_trust`,
/// `baselines.parallel_wide_turn`, `baselines.parallel_probe_km_per_nt`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelRule {
    /// Each of the two probing steps, km.
    pub probe_km: f64,
    /// If positive, [`Self::for_launch_spread`] lengthens the probes to this many km per nT of
    /// the spread of B_H the vehicle read at its launch point.
    pub probe_km_per_nt: f64,
    /// A step is at most this many times the path flown so far (and at least `probe_km`).
    pub trust: f64,
    /// A turn beyond the yaw limit: in place, or flying the step's projection.
    pub wide_turn: WideTurn,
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
        Self {
            probe_km: cfg.parallel_probe_km,
            probe_km_per_nt: cfg.parallel_probe_km_per_nt,
            trust: cfg.parallel_trust,
            wide_turn: cfg.parallel_wide_turn,
        }
    }

    /// The rule for an episode whose launch calibration read the standard deviations `spread`
    /// of [D deg, I deg, B_H nT] ([`crate::env::Measurement::launch_spread`]): with
    /// `probe_km_per_nt`, probes of at least that many km per nT of B_H's, so that a noisier
    /// sensor's first plane spans more field change than noise. Unchanged without a spread or
    /// without the setting.
    pub fn for_launch_spread(&self, spread: Option<[f64; 3]>) -> Self {
        match spread {
            Some([_, _, bh_nt]) if self.probe_km_per_nt > 0.0 => {
                Self { probe_km: self.probe_km.max(self.probe_km_per_nt * bh_nt), ..*self }
            }
            _ => *self,
        }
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
        // A plane fitted over a short path is not trusted far beyond it.
        let trusted_km = (self.trust * estimate.path_km()).max(self.probe_km);
        let step_km = dx.hypot(dy).min(trusted_km);
        if yaw.abs() <= max_yaw {
            return ParallelDecision { yaw, step_km, probing: false };
        }
        let step_km = match self.wide_turn {
            WideTurn::InPlace => 0.0,
            // The step's projection on the heading the largest turn gives.
            WideTurn::Flying => step_km * (yaw.abs() - max_yaw).cos().max(0.0),
        };
        ParallelDecision { yaw: yaw.signum() * max_yaw, step_km, probing: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradient_estimate::Memory;
    use crate::linear_field::at as field;

    #[test]
    fn probes_lengthen_with_the_launch_spread_only_when_asked() {
        let rule = ParallelRule { probe_km: 1.0, probe_km_per_nt: 0.0, trust: 0.2, wide_turn: WideTurn::InPlace };
        let spread = Some([0.03, 0.03, 15.0]);
        assert_eq!(rule.for_launch_spread(spread), rule, "off by default");
        let scaled = ParallelRule { probe_km_per_nt: 0.3, ..rule };
        assert!((scaled.for_launch_spread(spread).probe_km - 4.5).abs() < 1e-12);
        assert_eq!(scaled.for_launch_spread(Some([0.0, 0.0, 1.0])).probe_km, 1.0, "never shorter than configured");
        assert_eq!(scaled.for_launch_spread(None), scaled, "no calibration, no change");
    }

    /// The rule's decision at the end of an L of readings (10 km east, then 10 km north) for a
    /// goal at `goal`, heading north, with a yaw limit of 90 degrees.
    fn decide(wide_turn: WideTurn, goal: [f64; 2]) -> ParallelDecision {
        let rule = ParallelRule { probe_km: 1.0, probe_km_per_nt: 0.0, trust: 10.0, wide_turn };
        let mut e = GradientEstimate::new(Memory::km(1e9));
        e.observe(field([0.0, 0.0]));
        e.moved(0.0, 10.0);
        e.observe(field([10.0, 0.0]));
        e.moved(std::f64::consts::FRAC_PI_2, 10.0);
        let at = field([10.0, 10.0]);
        e.observe(at);
        let objective = Objective::or_unit_gaps(field([0.0, 0.0]), field(goal));
        rule.decide(&e, &objective, at, std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2)
    }

    #[test]
    fn a_turn_beyond_the_limit_is_flown_in_place_or_along_the_steps_projection() {
        // The goal 10 km south-west of the vehicle, heading north: 135 degrees to the left.
        let goal = [10.0 - 10.0 * 0.5f64.sqrt(), 10.0 - 10.0 * 0.5f64.sqrt()];
        let in_place = decide(WideTurn::InPlace, goal);
        assert!((in_place.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9 && in_place.step_km == 0.0, "{in_place:?}");
        let flying = decide(WideTurn::Flying, goal);
        assert!((flying.yaw - in_place.yaw).abs() < 1e-9, "{flying:?}");
        let projection = 10.0 * std::f64::consts::FRAC_PI_4.cos();
        assert!((flying.step_km - projection).abs() < 1e-6, "{} km, want {projection}", flying.step_km);
        // Within the limit both fly the whole step; straight behind, both turn in place.
        for wide_turn in [WideTurn::InPlace, WideTurn::Flying] {
            let ahead = decide(wide_turn, [10.0, 20.0]);
            assert!(ahead.yaw.abs() < 1e-9 && (ahead.step_km - 10.0).abs() < 1e-6, "{ahead:?}");
            let behind = decide(wide_turn, [10.0, 0.0]);
            assert!(behind.step_km.abs() < 1e-6, "{behind:?}");
        }
    }
}
