//! What every geonav role shares: the geomagnetic world and its navigation task.
//!
//! # Layout
//! - [`config`]: the TOML configuration, its defaults (the paper's setting) and validation.
//! - [`field`]: IGRF-14 at a point (X, Y, Z, H, F, D, I), behind our own interface.
//! - [`grid`]: the field precomputed over the map, with per-cell gradients.
//! - [`grid_cache`]: the grid's on-disk cache (versioned, checksummed, atomic, memory-mapped).
//! - [`atomic_file`]: crash-safe file replacement (temp file, fsync, rename).
//! - [`basin_census`]: the landscape of F around a task's goal (success islands, traps, the
//!   ground a descent succeeds from), for `geonav field basins`.
//! - [`geo`]: positions, great-circle motion and headings on the sphere.
//! - [`region`]: lon/lat rectangles and the areas tasks are drawn from.
//! - [`task`]: navigation tasks and seeded task suites.
//! - [`objective`]: the objective F and the parallel-approach heading lambda'.
//! - [`gradient_estimate`]: the field's local gradients fitted online to the vehicle's own
//!   readings along its dead-reckoned path (no map).
//! - [`parallel_rule`]: the map-free parallel-approach controller's turn and step from that fit.
//! - `linear_field` (tests only): a linear field that those three's tests share.
//! - [`reward`]: the sparse, extrinsic and shaped rewards.
//! - [`observation`]: what the agent observes, normalised by global constants.
//! - [`env`]: the navigation MDP (`reset`, `step`).
//! - [`error_context`]: I/O and JSON errors that name the path or record they concern.
//! - [`resumed_log`]: a CSV log cut back to its checkpoint for a resumed process to append to.
//! - [`world`]: config + shared grids + suites: where envs come from.
//! - [`excess_path`]: where a path's length beyond the straight line goes (heading, overshoot).
//! - [`principal_components`]: the mean and leading principal directions of a set of vectors
//!   (Jacobi's method), for Sq's spatial modes.
//! - [`metrics`]: SR, SPL, heading MAE/RMSE, TNT, NE, first success.
//! - [`policy`]: the `Policy` trait and the straight-line oracle.
//! - [`evaluate`]: scoring a policy on a suite.
//! - [`train_env`]: what a training loop needs from an env (no allocation per step), the
//!   navigation env's implementation with the lost-vehicle guard, and a teacher's env whose
//!   episodes may come from several regions in turn (`train.task_regions`).
//! - [`exploration`]: warm-up random actions and Gaussian exploration noise.
//! - [`wire`]: the messages between processes and their checked codec.
//! - [`tensorboard`]: TensorBoard event files of scalars (the CSV logs' twins).
//! - [`runtime`]: process start-up: compute threads, allocator, denormal flushing.
//! - [`shutdown`]: the one shutdown signal a process shares between its roles and threads.
//! - [`nn`]: the policy network (shared by learner, actors and distiller), the batched MLP
//!   with its backward pass, Adam, and fused kernels (Candle, CPU).

pub mod atomic_file;
pub mod basin_census;
pub mod config;
pub mod disturbance;
pub mod env;
pub mod error_context;
pub mod evaluate;
pub mod excess_path;
pub mod exploration;
pub mod field;
pub mod geo;
pub mod gradient_estimate;
pub mod grid;
pub mod grid_cache;
#[cfg(test)]
mod linear_field;
pub mod metrics;
pub mod nn;
pub mod objective;
pub mod observation;
pub mod parallel_rule;
pub mod policy;
pub mod principal_components;
pub mod region;
pub mod resumed_log;
pub mod reward;
pub mod runtime;
pub mod seed_streams;
pub mod shutdown;
pub mod task;
pub mod tensorboard;
pub mod train_env;
pub mod wire;
pub mod world;

pub use config::Config;
pub use env::{NavEnv, Step, StepInfo};
pub use world::World;
