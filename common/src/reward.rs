//! The paper's three reward designs (sparse, extrinsic, shaped), computed from one transition.

use std::f64::consts::FRAC_PI_4;

use crate::config::{IntrinsicScale, Potential, RewardConfig, RewardMode};
use crate::geo::wrap_angle;

/// What happened in one step, as the reward sees it.
#[derive(Clone, Copy, Debug)]
pub struct Transition {
    /// F before the step.
    pub f_before: f64,
    /// F after the step (unchanged when the vehicle left the map).
    pub f_after: f64,
    /// The heading taken (lambda), radians.
    pub heading: f64,
    /// The parallel-approach heading lambda' before the step, if defined.
    pub lambda_prime: Option<f64>,
    /// Step length over the longest step, in [0, 1].
    pub step_fraction: f64,
    /// Step length, km.
    pub step_km: f64,
    pub success: bool,
    pub out_of_map: bool,
}

/// The reward of a transition under `cfg`.
#[inline]
pub fn reward(cfg: &RewardConfig, t: &Transition) -> f64 {
    if t.out_of_map {
        return cfg.out_of_map_reward;
    }
    let extrinsic = match (cfg.mode, t.success) {
        (_, true) => cfg.r_goal,
        (RewardMode::Sparse, false) => 0.0,
        (_, false) => match cfg.potential {
            Potential::F => cfg.alpha * (t.f_before - t.f_after),
            Potential::SqrtF => cfg.alpha * (t.f_before.sqrt() - t.f_after.sqrt()),
        },
    };
    let time = if t.success { 0.0 } else { cfg.step_reward };
    time + cfg.km_reward * t.step_km
        + match cfg.mode {
            RewardMode::Shaped => extrinsic + intrinsic(cfg, t),
            _ => extrinsic,
        }
}

/// The intrinsic reward `beta * (pi/4 - |lambda - lambda'|)`, optionally scaled by the step
/// length; 0 where lambda' is undefined.
#[inline]
pub fn intrinsic(cfg: &RewardConfig, t: &Transition) -> f64 {
    let Some(lp) = t.lambda_prime else { return 0.0 };
    let r = cfg.beta * (FRAC_PI_4 - wrap_angle(t.heading - lp).abs());
    match cfg.intrinsic_scale {
        IntrinsicScale::PerStep => r,
        IntrinsicScale::ByDistance => r * t.step_fraction,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(f_before: f64, f_after: f64, heading: f64) -> Transition {
        Transition {
            f_before,
            f_after,
            heading,
            lambda_prime: Some(0.3),
            step_fraction: 0.5,
            step_km: 25.0,
            success: false,
            out_of_map: false,
        }
    }

    #[test]
    fn extrinsic_rewards_progress_and_punishes_retreat() {
        let cfg = RewardConfig { mode: RewardMode::Extrinsic, ..Default::default() };
        assert!(reward(&cfg, &t(3.0, 2.0, 0.0)) > 0.0);
        assert!(reward(&cfg, &t(2.0, 3.0, 0.0)) < 0.0);
        assert_eq!(reward(&cfg, &Transition { success: true, ..t(1.0, 0.0, 0.0) }), cfg.r_goal);
    }

    #[test]
    fn the_sqrt_potential_pays_the_change_of_sqrt_f() {
        let cfg = RewardConfig { mode: RewardMode::Extrinsic, potential: Potential::SqrtF, alpha: 2.0, ..Default::default() };
        assert!((reward(&cfg, &t(4.0, 1.0, 0.0)) - 2.0).abs() < 1e-12);
        assert!((reward(&cfg, &t(1.0, 9.0, 0.0)) + 4.0).abs() < 1e-12);
    }

    #[test]
    fn sparse_pays_only_on_success() {
        let cfg = RewardConfig { mode: RewardMode::Sparse, ..Default::default() };
        assert_eq!(reward(&cfg, &t(3.0, 1.0, 0.0)), 0.0);
        assert_eq!(reward(&cfg, &Transition { success: true, ..t(1.0, 0.0, 0.0) }), 200.0);
    }

    #[test]
    fn intrinsic_is_largest_at_lambda_prime_and_symmetric() {
        let cfg = RewardConfig::default();
        let best = intrinsic(&cfg, &t(3.0, 3.0, 0.3));
        assert!((best - cfg.beta * FRAC_PI_4).abs() < 1e-12);
        for k in 1..12 {
            let off = k as f64 * 0.25;
            let left = intrinsic(&cfg, &t(3.0, 3.0, 0.3 + off));
            let right = intrinsic(&cfg, &t(3.0, 3.0, 0.3 - off));
            assert!(left < best && (left - right).abs() < 1e-9);
        }
        // Beyond pi/4 off it is a penalty; at the opposite heading it is the largest penalty.
        assert!(intrinsic(&cfg, &t(3.0, 3.0, 0.3 + 1.0)) < 0.0);
        let cfg = RewardConfig { intrinsic_scale: IntrinsicScale::ByDistance, ..cfg };
        assert!((intrinsic(&cfg, &t(3.0, 3.0, 0.3)) - best * 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_step_reward_applies_to_every_step_but_success() {
        let cfg = RewardConfig { mode: RewardMode::Sparse, step_reward: -1.0, ..Default::default() };
        assert_eq!(reward(&cfg, &t(3.0, 2.0, 0.0)), -1.0);
        assert_eq!(reward(&cfg, &Transition { success: true, ..t(1.0, 0.0, 0.0) }), 200.0);
    }

    #[test]
    fn the_km_reward_is_paid_per_kilometre_on_every_step_success_too() {
        let cfg = RewardConfig { mode: RewardMode::Sparse, km_reward: -0.5, ..Default::default() };
        assert_eq!(reward(&cfg, &t(3.0, 2.0, 0.0)), -12.5);
        assert_eq!(reward(&cfg, &Transition { success: true, ..t(1.0, 0.0, 0.0) }), 200.0 - 12.5);
        assert_eq!(reward(&cfg, &Transition { step_km: 0.0, ..t(3.0, 2.0, 0.0) }), 0.0, "turning in place is free");
    }

    #[test]
    fn leaving_the_map_costs_the_configured_reward() {
        let cfg = RewardConfig::default();
        assert_eq!(reward(&cfg, &Transition { out_of_map: true, ..t(3.0, 3.0, 0.0) }), cfg.out_of_map_reward);
    }
}
