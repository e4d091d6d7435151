//! `[observation]`: what the agent observes.

use serde::{Deserialize, Serialize};

/// What the agent observes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObservationMode {
    /// The paper's six values only: [D, I, B_H] here and at the goal, standardised.
    Strict,
    /// The six values plus (cos phi, sin phi) of the heading (default: the action is a relative
    /// yaw, so the agent needs its heading; a compass gives it).
    Heading,
    /// The same information re-coded: current values standardised, goal-minus-current gaps
    /// divided by their typical 40 km size, plus the heading. Not the paper's.
    GapsHeading,
    /// Scale-free re-coding: current values standardised, the unit vector of the scaled gaps,
    /// the log of their norm, plus the heading (9 values). Near the goal the gaps shrink to
    /// nothing; their direction does not. Not the paper's.
    DirectionHeading,
}

/// `[observation]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// `"strict"`, `"heading"`, `"gaps_heading"` or `"direction_heading"`.
    pub mode: ObservationMode,
    /// Global centres of [D deg, I deg, B_H nT] subtracted before scaling (never per region).
    pub center: [f64; 3],
    /// Global scales of [D deg, I deg, B_H nT].
    pub scale: [f64; 3],
    /// Typical start-goal gaps of [D deg, I deg, B_H nT] over 40 km, for `gaps_heading`.
    pub gap_scale: [f64; 3],
    /// `direction_heading` only: the log of the gaps' norm is capped at this value, so a goal
    /// farther than any training task looks like the farthest one (absent: no cap).
    pub log_gap_max: Option<f64>,
    /// `direction_heading` only: append the map-free gradient estimate's advice (five values:
    /// whether there is an estimate, the direction of its Gauss-Newton step relative to the
    /// heading as cos and sin, the log of its length and of the path the fit rests on), from
    /// the field's gradients fitted to the vehicle's own readings along its dead-reckoned path
    /// (docs/learning.md#the-gradient-estimate-as-input). Not the paper's.
    pub gradient_estimate: bool,
    /// `direction_heading` only, and not with `gradient_estimate`: append the previous
    /// reading (five values: the unit vector of its scaled gaps and the log of their norm, as
    /// the first nine encode the current one, and the log of the step flown since, as commanded,
    /// as a fraction of the longest step). With the heading, along which that step was flown,
    /// it is a finite difference of the field along the track: a one-step memory. Not the
    /// paper's.
    pub history: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            mode: ObservationMode::Heading,
            center: [0.0, -50.0, 32_000.0],
            scale: [5.0, 10.0, 5_000.0],
            gap_scale: [0.21, 0.48, 232.0],
            log_gap_max: None,
            gradient_estimate: false,
            history: false,
        }
    }
}
