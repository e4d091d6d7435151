//! Bionic geomagnetic navigation, the paper's baselines: at every step the vehicle searches the
//! heading (within the same yaw limit as the learned agent) that minimises the objective F at
//! the position one fixed step ahead, evaluating F from the field map with the same budget of
//! evaluations for every method, then moves that step. No learning, no map of the goal's
//! position: only F, as in the paper's eq. 2-6.
//!
//! # Layout
//! - [`heading_problem`]: the per-step search problem (one dimension: the turn, in [-1, 1] of
//!   the yaw limit) with its evaluation budget, counted exactly.
//! - [`afsa`]: the artificial fish swarm algorithm, written here (no Rust crate has it).
//! - [`method`]: the four methods (PSO, DE and real-coded GA from `metaheuristics-nature`,
//!   AFSA) behind one `search` call.
//! - [`bionic_policy`]: a method as a [`geonav_common::policy::Policy`], seeded per task and
//!   step, so the same seed gives the same trajectory however episodes are scheduled.
//! - [`parallel_approach`]: the map-free parallel-approach controller, built on
//!   `geonav_common::gradient_estimate` (the field's gradients fitted to its own readings),
//!   `geonav eval --policy parallel`.

pub mod afsa;
pub mod bionic_policy;
pub mod heading_problem;
pub mod method;
pub mod parallel_approach;

pub use bionic_policy::BionicPolicy;
pub use method::Method;
pub use parallel_approach::ParallelApproach;
