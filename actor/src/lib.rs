//! The actor role: one process per (region, index). It steps envs of its region with the newest
//! policy it has received (plus exploration noise; uniformly random during the learner's
//! warm-up), writes transitions in place into experience blocks, sends them as the learner's
//! credits allow, and reports finished episodes.
//!
//! # Layout
//! - [`actor`]: the role's loop ([`run`]: a config, its options, a connected transport and the
//!   process's shutdown signal) and its summary.
//! - [`error`]: what can go wrong, by name ([`error::ActorError`]).
//! - [`credits`]: the actor's side of the rate limit (grants per learner incarnation).
//! - [`newest_policy`]: the weights in use, replaced as newer ones arrive.

pub mod actor;
pub mod credits;
pub mod error;
pub mod newest_policy;

pub use actor::{ActorOptions, ActorSummary, identity, run};
