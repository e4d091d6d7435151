//! `[motion]`: how an action moves the vehicle.

use serde::{Deserialize, Serialize};

/// `[motion]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Longest step, km: the action's step length is `(a1 + 1) / 2 * max_step_km` (paper: 50).
    pub max_step_km: f64,
    /// Largest yaw change per step, degrees: `psi = a0 * max_yaw_deg` (the paper's ±pi/2).
    pub max_yaw_deg: f64,
    /// Radius of the spherical Earth used for motion and distances, km.
    pub earth_radius_km: f64,
    /// What the yaw `a0` turns from: the vehicle's `"heading"` (the paper), or the gradient
    /// estimate's `"advice"` (the direction of its Gauss-Newton step; needs
    /// `observation.gradient_estimate`), falling back to the heading while there is no estimate.
    /// `"controller"` turns from the heading the map-free parallel-approach controller would
    /// fly (probing while it has no estimate). Either way the turn from the heading is at most
    /// `max_yaw_deg`.
    pub yaw_reference: YawReference,
    /// What the step length `a1` scales: `"absolute"`, `(a1 + 1) / 2 * max_step_km` (the
    /// paper), or the gradient estimate's `"advice"`, `(a1 + 1)` times the length of its
    /// Gauss-Newton step (so `a1 = 0` flies the advised length; at most `max_step_km`; needs
    /// `observation.gradient_estimate`), absolute while there is no estimate. `"controller"`
    /// adds `a1` times half the longest step to the map-free parallel-approach controller's
    /// step (`[baselines]`'s `parallel_*` keys), within [0, `max_step_km`].
    pub step_reference: StepReference,
    /// With both references `"controller"`, when the action acts on the motion: `"always"`, or
    /// only `"while_probing"`, the controller's blind first steps before its readings span two
    /// dimensions (after them the controller flies alone and the action is ignored), or only on
    /// the `"probe_headings"`, the turns of those steps (`a1` ignored throughout). Not the
    /// paper's.
    pub controller_residual: ControllerResidual,
}

/// When a residual on the controller acts (`motion.controller_residual`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControllerResidual {
    /// On every step.
    #[default]
    Always,
    /// Only while the controller probes; afterwards the zero action is flown whatever the
    /// policy asks.
    WhileProbing,
    /// Only the headings of the probing steps: their lengths and every later step are the
    /// controller's.
    ProbeHeadings,
}

/// What the action's step length scales (`motion.step_reference`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum StepReference {
    /// A fraction of the longest step (the paper).
    #[default]
    Absolute,
    /// A multiple (0 to 2) of the advised step's length. Not the paper's.
    Advice,
    /// The map-free parallel-approach controller's step length plus `a1` times half the
    /// longest step (so `a1 = 0` flies the controller's step). Not the paper's.
    Controller,
}

/// What the action's yaw is relative to (`motion.yaw_reference`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum YawReference {
    /// The vehicle's heading: `a0 = 0` flies straight on (the paper).
    #[default]
    Heading,
    /// The gradient estimate's advised direction: `a0 = 0` follows it. Not the paper's.
    Advice,
    /// The map-free parallel-approach controller's heading (probing while it has no estimate):
    /// `a0 = 0` turns as it would. Not the paper's.
    Controller,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            max_step_km: 50.0,
            max_yaw_deg: 90.0,
            earth_radius_km: crate::geo::EARTH_RADIUS_KM,
            yaw_reference: YawReference::Heading,
            step_reference: StepReference::Absolute,
            controller_residual: ControllerResidual::Always,
        }
    }
}
