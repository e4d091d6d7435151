//! `[dqn]`: the paper's §2.3 study, DQN trained in the Atlantic region. Defaults are
//! Stable-Baselines3's `DQN` (the paper used it), but the replay size and the budget, which the
//! paper gives (50,000 and 10k env steps).

use serde::{Deserialize, Serialize};

use super::ConfigError;

/// `[dqn]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DqnConfig {
    /// Env steps of training (paper: 10k).
    pub total_timesteps: u64,
    /// Replay buffer capacity, transitions (paper: 50,000).
    pub buffer_size: usize,
    /// Adam learning rate (SB3: 1e-4; no weight decay).
    pub learning_rate: f64,
    /// Env steps of uniformly random actions before learning starts (SB3: 100).
    pub learning_starts: u64,
    /// Minibatch size (SB3: 32).
    pub batch_size: usize,
    /// Discount factor (SB3: 0.99).
    pub gamma: f64,
    /// Env steps between gradient steps (SB3: 4).
    pub train_freq: u64,
    /// Gradient steps each time (SB3: 1).
    pub gradient_steps: u64,
    /// Env steps between copies of the network into the target network (SB3: 10,000).
    pub target_update_interval: u64,
    /// Fraction of the budget over which epsilon falls linearly (SB3: 0.1).
    pub exploration_fraction: f64,
    /// Epsilon at the start (SB3: 1.0).
    pub exploration_initial_eps: f64,
    /// Epsilon after the fall (SB3: 0.05).
    pub exploration_final_eps: f64,
    /// Gradients are scaled down to this global L2 norm (SB3: 10).
    pub max_grad_norm: f64,
    /// Hidden layer sizes of the Q-network (SB3: [64, 64]).
    pub hidden: [usize; 2],
    /// The target: `false` is DQN's `r + gamma max_a Q_target(s', a)` (SB3, the paper); `true`
    /// is double DQN's `r + gamma Q_target(s', argmax_a Q(s', a))` (van Hasselt et al. 2016).
    pub double: bool,
    /// The discrete actions are every pair of a turn and a step length: turns as fractions of
    /// the yaw limit (`motion.max_yaw_deg`), in [-1, 1].
    pub turns: Vec<f64>,
    /// Step lengths, km (positive; one beyond `motion.max_step_km` is flown at it, so a
    /// smaller `max_step_km` elsewhere in the config never makes this section invalid).
    pub steps_km: Vec<f64>,
    /// Tasks of each suite the study evaluates on (trained and untrained, in `atlantic` and
    /// `atlantic_unknown`).
    pub eval_tasks: usize,
    /// `geonav run` runs the study (`dqn/` in the run directory, a table in report.md).
    pub study: bool,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self {
            total_timesteps: 10_000,
            buffer_size: 50_000,
            learning_rate: 1e-4,
            learning_starts: 100,
            batch_size: 32,
            gamma: 0.99,
            train_freq: 4,
            gradient_steps: 1,
            target_update_interval: 10_000,
            exploration_fraction: 0.1,
            exploration_initial_eps: 1.0,
            exploration_final_eps: 0.05,
            max_grad_norm: 10.0,
            hidden: [64, 64],
            double: false,
            turns: vec![-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0],
            steps_km: vec![2.0, 5.0, 10.0],
            eval_tasks: 1000,
            study: false,
        }
    }
}

impl DqnConfig {
    /// The number of discrete actions.
    pub fn actions(&self) -> usize {
        self.turns.len() * self.steps_km.len()
    }

    /// Action `index` as (turn fraction, step km): turns vary slowest.
    pub fn action(&self, index: usize) -> Option<(f64, f64)> {
        let n = self.steps_km.len();
        (index < self.actions()).then(|| (self.turns[index / n], self.steps_km[index % n]))
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if self.total_timesteps == 0 || self.buffer_size == 0 || self.batch_size == 0 {
            return bad("dqn.total_timesteps, dqn.buffer_size and dqn.batch_size must be at least 1".into());
        }
        if self.train_freq == 0 || self.gradient_steps == 0 || self.target_update_interval == 0 {
            return bad("dqn.train_freq, dqn.gradient_steps and dqn.target_update_interval must be at least 1".into());
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return bad(format!("dqn.learning_rate must be positive, got {}", self.learning_rate));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad(format!("dqn.gamma must be within 0..=1, got {}", self.gamma));
        }
        let eps = [self.exploration_fraction, self.exploration_initial_eps, self.exploration_final_eps];
        if eps.iter().any(|e| !(0.0..=1.0).contains(e)) {
            return bad(format!(
                "dqn.exploration_fraction, exploration_initial_eps and exploration_final_eps must be within 0..=1, got {eps:?}"
            ));
        }
        if !(self.max_grad_norm > 0.0 && self.max_grad_norm.is_finite()) {
            return bad(format!("dqn.max_grad_norm must be positive, got {}", self.max_grad_norm));
        }
        if self.hidden.contains(&0) {
            return bad(format!("dqn.hidden layers must have at least one unit, got {:?}", self.hidden));
        }
        if self.turns.is_empty() || self.turns.iter().any(|t| !(-1.0..=1.0).contains(t)) {
            return bad(format!("dqn.turns must be a non-empty list within -1..=1, got {:?}", self.turns));
        }
        if self.steps_km.is_empty() || self.steps_km.iter().any(|s| !(*s > 0.0 && s.is_finite())) {
            return bad(format!("dqn.steps_km must be a non-empty list of positive lengths, got {:?}", self.steps_km));
        }
        if self.eval_tasks == 0 {
            return bad("dqn.eval_tasks must be at least 1".into());
        }
        if self.actions() > 1024 {
            return bad(format!("dqn: {} actions (turns x steps_km) is more than 1024", self.actions()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_are_every_turn_and_step_pair() {
        let c = DqnConfig { turns: vec![-1.0, 0.0, 1.0], steps_km: vec![2.0, 5.0], ..DqnConfig::default() };
        assert_eq!(c.actions(), 6);
        assert_eq!(c.action(0), Some((-1.0, 2.0)));
        assert_eq!(c.action(3), Some((0.0, 5.0)));
        assert_eq!(c.action(5), Some((1.0, 5.0)));
        assert_eq!(c.action(6), None);
    }

    #[test]
    fn bad_values_are_named() {
        let cases: [(DqnConfig, &str); 4] = [
            (DqnConfig { turns: vec![2.0], ..DqnConfig::default() }, "dqn.turns"),
            (DqnConfig { steps_km: vec![-1.0], ..DqnConfig::default() }, "dqn.steps_km"),
            (DqnConfig { gamma: 1.5, ..DqnConfig::default() }, "dqn.gamma"),
            (DqnConfig { train_freq: 0, ..DqnConfig::default() }, "dqn.train_freq"),
        ];
        for (c, key) in cases {
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
        DqnConfig::default().validate().unwrap();
    }
}
