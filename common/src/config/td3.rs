//! `[td3]`: the TD3 learner's hyperparameters.

use serde::{Deserialize, Serialize};

/// `[td3]`: TD3 (Fujimoto et al. 2018) with cleanrl's names and the paper's values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Td3Config {
    /// Adam learning rate of actor and critics (paper: 3e-4; no weight decay).
    pub learning_rate: f64,
    /// The actor's own Adam learning rate; absent: `learning_rate` (the paper).
    pub actor_learning_rate: Option<f64>,
    /// Replay buffer capacity, transitions (paper: 50,000).
    pub buffer_size: usize,
    /// Discount factor (paper: 0.995).
    pub gamma: f64,
    /// Polyak coefficient of the target networks (0.005).
    pub tau: f64,
    /// Minibatch size (paper: 256).
    pub batch_size: usize,
    /// Std of the target policy smoothing noise (0.2).
    pub policy_noise: f64,
    /// Clip of the target policy smoothing noise (0.5).
    pub noise_clip: f64,
    /// Std of the Gaussian exploration noise added to actions (paper: 0.1).
    pub exploration_noise: f64,
    /// Env steps of uniformly random actions before learning starts.
    pub learning_starts: u64,
    /// Delay of actor and target updates, in critic updates (2).
    pub policy_frequency: u64,
    /// Hidden layer sizes of actor and critics (paper: [400, 300]).
    pub hidden: [usize; 2],
    /// Gradient updates per env step (paper: 1).
    pub updates_per_step: u64,
    /// Weight of `mean(z^2)` added to the actor loss, `z` the actor's pre-tanh output. Keeps the
    /// tanh head out of saturation, where its gradient vanishes and an action (here: the step
    /// length) can stick at a bound for good. 0 in the paper and in cleanrl.
    pub preactivation_l2: f64,
    /// The actor's output layer at the start: `"uniform"` like every other layer (the paper), or
    /// `"zero"`, so the untrained actor outputs the zero action. With the `"controller"` motion
    /// references that is the parallel-approach controller, and the actor learns a residual
    /// on it (Silver et al. 2018, "Residual policy learning").
    pub actor_output_init: OutputInit,
    /// TD3+BC's alpha (Fujimoto and Gu 2021) with the zero action as the behaviour: the actor
    /// minimises `-alpha mean Q1 / mean |Q1| + mean(pi(s)^2)`, so it leaves the zero action (with
    /// the `"controller"` motion references: the parallel-approach controller) only where the
    /// critic says that pays. 0: off, the actor maximises Q1 alone (the paper).
    pub zero_action_alpha: f64,
    /// Updates of the critics alone before the actor's start (the burn-in of Silver et al.
    /// 2018's residual policy learning: the critics first learn the value of the starting
    /// policy, so its first gradients are not noise). 0: none (the paper).
    pub critic_burn_in: u64,
}

/// How the actor's output layer starts (`td3.actor_output_init`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OutputInit {
    /// Uniform in +-1/sqrt(fan_in), like the hidden layers (the paper).
    #[default]
    Uniform,
    /// Weights and bias zero: the untrained actor outputs the zero action. Not the paper's.
    Zero,
}

impl Td3Config {
    /// The actor's learning rate: `actor_learning_rate`, else `learning_rate`.
    pub fn actor_lr(&self) -> f64 {
        self.actor_learning_rate.unwrap_or(self.learning_rate)
    }
}

impl Default for Td3Config {
    fn default() -> Self {
        Self {
            learning_rate: 3e-4,
            actor_learning_rate: None,
            buffer_size: 50_000,
            gamma: 0.995,
            tau: 0.005,
            batch_size: 256,
            policy_noise: 0.2,
            noise_clip: 0.5,
            exploration_noise: 0.1,
            learning_starts: 10_000,
            policy_frequency: 2,
            hidden: [400, 300],
            updates_per_step: 1,
            preactivation_l2: 0.0,
            actor_output_init: OutputInit::Uniform,
            zero_action_alpha: 0.0,
            critic_burn_in: 0,
        }
    }
}
