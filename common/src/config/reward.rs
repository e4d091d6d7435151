//! `[reward]`: the paper's three reward designs and their parameters.

use serde::{Deserialize, Serialize};

/// The paper's three reward designs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum RewardMode {
    /// TD3-SR: `r_goal` on success, else 0.
    Sparse,
    /// TD3-ER: `r_goal` on success, else `alpha * (F_{t-1} - F_t)`.
    Extrinsic,
    /// TD3-ST: extrinsic plus the intrinsic parallel-approach reward.
    Shaped,
}

impl RewardMode {
    pub fn name(self) -> &'static str {
        match self {
            RewardMode::Sparse => "sparse",
            RewardMode::Extrinsic => "extrinsic",
            RewardMode::Shaped => "shaped",
        }
    }

    /// The paper's name of a TD3 agent trained with this reward.
    pub fn method(self) -> &'static str {
        match self {
            RewardMode::Sparse => "TD3-SR",
            RewardMode::Extrinsic => "TD3-ER",
            RewardMode::Shaped => "TD3-ST",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        [RewardMode::Sparse, RewardMode::Extrinsic, RewardMode::Shaped].into_iter().find(|m| m.name() == s)
    }
}

/// A teacher's id: its region, or `<region>-<reward>` for an ablation teacher trained with a
/// reward other than `reward.mode`. It names the teacher's key-space segment and its directory.
pub fn teacher_id(region: &str, reward: Option<RewardMode>) -> String {
    match reward {
        None => region.to_string(),
        Some(m) => format!("{region}-{}", m.name()),
    }
}

/// How the intrinsic reward is paid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum IntrinsicScale {
    /// The paper: `beta * (pi/4 - |lambda - lambda'|)` every step, whatever the step length.
    PerStep,
    /// Multiplied by `L / max_step_km`, so turning in place earns nothing.
    ByDistance,
}

/// The potential whose change the extrinsic reward pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Potential {
    /// The paper: `alpha * (F_{t-1} - F_t)`. F grows with the square of the distance, so a
    /// vehicle that wanders 500 km off earns about -alpha * 500 per step.
    F,
    /// `alpha * (sqrt(F_{t-1}) - sqrt(F_t))`: sqrt(F) grows like the distance (about sqrt(3)
    /// at the start), so per-step rewards stay bounded by the step length. Not the paper's.
    SqrtF,
}

/// `[reward]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `"sparse"`, `"extrinsic"` or `"shaped"`.
    pub mode: RewardMode,
    /// Reward on success (the paper's reward curves saturate at 200).
    pub r_goal: f64,
    /// Weight of the progress term `alpha * (F_{t-1} - F_t)` (sign: progress is rewarded; the
    /// paper prints the opposite sign).
    pub alpha: f64,
    /// The potential of the progress term: `"f"` (paper) or `"sqrt_f"`.
    pub potential: Potential,
    /// Weight of the intrinsic reward `beta * (pi/4 - |lambda - lambda'|)`.
    pub beta: f64,
    /// How the intrinsic reward is paid: `"per_step"` (paper) or `"by_distance"`.
    pub intrinsic_scale: IntrinsicScale,
    /// Reward for leaving the map (the episode ends, a failure). Not in the paper.
    pub out_of_map_reward: f64,
    /// Added to the reward of every step that does not succeed (a time penalty when negative).
    /// 0 in the paper.
    pub step_reward: f64,
    /// Added per kilometre flown to the reward of every step, the last one too (a path-length
    /// cost when negative, so that the return favours the short paths SPL scores). 0 in the
    /// paper.
    pub km_reward: f64,
    /// Success threshold on the objective F (`F < zeta`). With the default grid and tasks a
    /// straight-line approach crosses it about 1.5 km from the goal (median; see docs/world.md).
    pub zeta: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            mode: RewardMode::Shaped,
            r_goal: 200.0,
            alpha: 50.0,
            potential: Potential::F,
            beta: 10.0,
            intrinsic_scale: IntrinsicScale::PerStep,
            out_of_map_reward: -100.0,
            step_reward: 0.0,
            km_reward: 0.0,
            zeta: 0.005,
        }
    }
}
