//! TD3 on Candle: the learning core of geonav.
//!
//! # Layout
//! - [`td3`]: the TD3 update (twin critics, target smoothing, delayed actor and targets).
//! - [`replay`]: the replay buffer (structure of arrays, seeded sampling).
//! - [`checkpoint`]: atomic, validated safetensors checkpoints; resume.
//! - [`train`]: the single-process training loop (the paper's serial TD3) and its logs.
//! - [`teacher`]: one teacher of a region as `geonav train` trains it (env, evaluator, loop),
//!   for the CLI and the Python package alike.
//! - [`watch`]: what the serial loop tells a watcher (evaluations, log rows), which may stop it.
//! - [`start`]: a fresh start or the newest usable checkpoint, for both loops.
//! - [`evaluation`]: evaluation on a validation set during training; the best policy kept.
//! - [`dqn`]: DQN for the paper's §2.3 study (candle-nn layers, autograd, the shared Adam).
//! - [`dqn_train`]: DQN's training loop (Stable-Baselines3's order of events).
//! - [`dqn_policy`]: a Q-network as a navigation policy, and its file.
//! - [`error`]: what can go wrong, by name ([`error::LearnerError`]).
//! - [`pendulum`]: gymnasium's Pendulum-v1, ported, as an independent learning check.
//! - [`bench`]: `geonav bench td3` and `geonav bench pendulum`.
//! - [`train_log`]: the CSV logs both loops write.
//! - [`distributed`]: the learner process of the actor-learner system (feature `distributed`,
//!   on by default: the only module that needs `geonav-transport`).
//! - [`rate_limiter`]: samples per insert, Reverb style: which updates and inserts may run.
//! - [`ledger`]: per actor incarnation: sequence numbers (dedup, gaps), credits.
//! - [`status`]: the live `status.json` the supervisor displays.
//!
//! The networks (batched MLP with its backward pass, the policy network, Adam) live in
//! `geonav_common::nn`, shared with the actor processes and the distiller.

pub mod bench;
pub mod checkpoint;
#[cfg(feature = "distributed")]
pub mod distributed;
pub mod dqn;
pub mod dqn_policy;
pub mod dqn_train;
pub mod error;
pub mod evaluation;
pub mod ledger;
pub mod pendulum;
pub mod rate_limiter;
pub mod replay;
pub mod start;
pub mod status;
pub mod td3;
pub mod teacher;
pub mod train;
pub mod train_log;
pub mod watch;

pub use td3::Td3;
pub use train::{TrainOptions, TrainSummary, train, train_watched, train_with};
