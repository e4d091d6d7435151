//! TD3 on Candle: the learning core of geonav.
//!
//! # Layout
//! - [`td3`]: the TD3 update (twin critics, target smoothing, delayed actor and targets).
//! - [`replay`]: the replay buffer (structure of arrays, seeded sampling).
//! - [`checkpoint`]: atomic, validated safetensors checkpoints; resume.
//! - [`train`]: the single-process training loop (the paper's serial TD3) and its logs.
//! - [`train_env`]: what the loop needs from an env; the navigation env's implementation.
//! - [`pendulum`]: gymnasium's Pendulum-v1, ported, as an independent learning check.
//! - [`bench`]: `geonav bench td3` and `geonav bench pendulum`.
//! - [`runtime`]: compute threads and allocator settings for the process.
//!
//! The networks (batched MLP with its backward pass, the policy network, Adam) live in
//! `geonav_common::nn`, shared with the actor processes and the distiller.

pub mod bench;
pub mod checkpoint;
pub mod pendulum;
pub mod replay;
pub mod runtime;
pub mod td3;
pub mod train;
pub mod train_env;

pub use td3::Td3;
pub use train::{train, TrainOptions, TrainSummary};
