//! Multi-teacher policy distillation (the paper's TD3-STEPD): one student, with the teachers'
//! actor architecture, learns from the teacher of every training region.
//!
//! # Layout
//! - [`dataset`]: a region's bounded dataset of visited states and teacher actions.
//! - [`student`]: the student network and its MSE step (for Gaussians of equal fixed sigma the
//!   KL divergence of the paper is this MSE up to a constant).
//! - [`interleave`]: round-robin batches over the datasets.
//! - [`collect`]: the student acting in a region (DAgger-mixed with the teacher early on),
//!   each visited state labelled with the teacher's deterministic action.
//! - [`error`]: what can go wrong, by name ([`error::DistillError`]).
//! - [`distill`]: rounds of collect-then-train until the validation SR stops improving,
//!   logs, atomic checkpoints of student and datasets, resume.

pub mod collect;
pub mod dataset;
pub mod distill;
pub mod error;
pub mod interleave;
pub mod student;

pub use distill::{DistillOptions, DistillSummary, distill};
