//! geonav's benchmarks (`geonav bench ...`): measured speeds and resources, printed or as JSON,
//! for the notes and docs. They measure; tests never assert wall-clock time.
//!
//! # Layout
//! - [`env`]: env steps per second, grid build and load.
//! - [`reading`]: one disturbed reading's cost, part by part.
//! - [`python`]: env steps per second from Python.
//! - [`td3`]: TD3 updates per second, fresh and from a trained learner's checkpoint.
//! - [`pendulum`]: TD3 on Pendulum-v1.
//! - [`transport`]: transitions per second and latency between two processes.
//! - [`hostile`]: a learner's memory under a flood of hostile traffic.
//! - [`system`]: the whole actor-learner loop, one teacher or several at once.
//! - [`leaks`]: a learner and an actor for an hour: memory, descriptors, files.

pub mod env;
pub mod hostile;
pub mod leaks;
pub mod pendulum;
pub mod python;
pub mod reading;
pub mod system;
pub mod td3;
pub mod transport;
