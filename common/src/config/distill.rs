//! `[distill]`: multi-teacher policy distillation (TD3-STEPD).

use serde::{Deserialize, Serialize};

use super::ConfigError;

/// `[distill]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DistillConfig {
    /// Rounds of collect-then-train at most.
    pub max_rounds: u32,
    /// Stop after this many rounds without a better mean validation SR.
    pub patience: u32,
    /// States the student visits per region and round (each labelled by that region's teacher).
    pub states_per_round: usize,
    /// States kept per region's dataset (the oldest go first).
    pub dataset_capacity: usize,
    /// Minibatch of the MSE training.
    pub batch_size: usize,
    /// Gradient steps per round, interleaved round robin over the regions' datasets.
    pub updates_per_round: u64,
    /// Adam learning rate of the student (no weight decay).
    pub learning_rate: f64,
    /// DAgger mixing: in round r the executed action is the teacher's with probability
    /// `dagger_beta * dagger_decay^r` (the label is always the teacher's); 0 = pure student.
    pub dagger_beta: f64,
    pub dagger_decay: f64,
    /// Validation tasks per region (a seeded set apart from the evaluation suites).
    pub validation_tasks: usize,
    /// Seed of the student's initialisation, sampling and DAgger draws.
    pub seed: u64,
    /// What "better" means for the student kept and for the patience: the mean validation
    /// `"sr"` over the regions, or the mean `"spl"` (which also counts failures, as 0).
    pub select: StudentSelection,
}

/// How the distiller ranks its rounds' students (`distill.select`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StudentSelection {
    /// The mean validation success rate (a tie keeps the earlier round).
    Sr,
    /// The mean validation SPL (a tie keeps the earlier round).
    Spl,
}

impl Default for DistillConfig {
    fn default() -> Self {
        Self {
            max_rounds: 8,
            patience: 2,
            states_per_round: 5_000,
            dataset_capacity: 50_000,
            batch_size: 256,
            updates_per_round: 2_000,
            learning_rate: 1e-3,
            dagger_beta: 0.5,
            dagger_decay: 0.5,
            validation_tasks: 200,
            seed: 7,
            select: StudentSelection::Sr,
        }
    }
}

impl DistillConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.max_rounds == 0
            || self.patience == 0
            || self.states_per_round == 0
            || self.batch_size == 0
            || self.updates_per_round == 0
            || self.validation_tasks == 0
        {
            return Err(ConfigError::Invalid(
                "distill.max_rounds, patience, states_per_round, batch_size, updates_per_round and validation_tasks must be positive"
                    .into(),
            ));
        }
        if self.dataset_capacity < self.states_per_round {
            return Err(ConfigError::Invalid(format!(
                "distill.dataset_capacity ({}) must hold at least one round's states ({})",
                self.dataset_capacity, self.states_per_round
            )));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate < 1.0) {
            return Err(ConfigError::Invalid(format!("distill.learning_rate must be within 0..1, got {}", self.learning_rate)));
        }
        if !(0.0..=1.0).contains(&self.dagger_beta) || !(0.0..=1.0).contains(&self.dagger_decay) {
            return Err(ConfigError::Invalid("distill.dagger_beta and distill.dagger_decay must be within 0..=1".into()));
        }
        Ok(())
    }
}
