//! Bionic geomagnetic navigation, the paper's baselines, and a map-free parallel-approach
//! controller. The bionic methods (PSO, DE, GA, AFSA) search the heading by F alone, as in the
//! paper's eq. 2-6: by default without a map, each fitness evaluation a real move of the
//! vehicle ([`trial_flight`]); or, as an upper bound of what a map buys, by reading F from the
//! field map at candidate positions one fixed step ahead with the same budget of evaluations
//! per step for every method ([`bionic_policy`]). No learning, no knowledge of the goal's
//! position.
//!
//! # Layout
//! - [`heading_problem`]: the map look-ahead's per-step search problem (one dimension: the
//!   turn, in [-1, 1] of the yaw limit) with its evaluation budget, counted exactly.
//! - [`afsa`]: the artificial fish swarm algorithm, written here (no Rust crate has it).
//! - [`method`]: the four methods (PSO, DE and real-coded GA from `metaheuristics-nature`,
//!   AFSA) behind one `search` call.
//! - [`bionic_policy`]: a method with map look-ahead as a [`geonav_common::policy::Policy`]
//!   (`PSO+map`, ...), seeded per task and step, so the same seed gives the same trajectory
//!   however episodes are scheduled.
//! - [`trial_flight`]: a method without a map as a policy (`PSO`, ...): each evaluation flown,
//!   the crate's solver driven from a thread of its own (ask and tell over two channels).
//! - [`map_matching`]: a particle filter over the field map with dead reckoning that steers to
//!   the goal it localised on the map (`geonav eval --policy map_matching`; reads the map).
//! - [`parallel_approach`]: the map-free parallel-approach controller, built on
//!   `geonav_common::gradient_estimate` (the field's gradients fitted to its own readings),
//!   `geonav eval --policy parallel`.
//! - [`stall_search`]: the controller's search once its descent stalls (an outward spiral
//!   around its best reading; `baselines.parallel_search`).
//! - [`searching`]: any policy with that search around it (`geonav eval --policy P+search`).
//! - [`handover`]: one policy, then another from the first's stall on (`--policy 'A>B'`).

pub mod afsa;
pub mod bionic_policy;
pub mod handover;
pub mod heading_problem;
pub mod map_matching;
pub mod method;
pub mod parallel_approach;
pub mod searching;
pub mod stall_search;
pub mod trial_flight;

pub use bionic_policy::BionicPolicy;
pub use handover::Handover;
pub use map_matching::MapMatching;
pub use method::Method;
pub use parallel_approach::ParallelApproach;
pub use searching::Searching;
pub use trial_flight::TrialFlight;
