//! Runs a geonav system: what `geonav run`, `geonav up` and `geonav chaos` do, as a library
//! that tests and a user's own program can call.
//!
//! # Layout
//! - [`run`]: a whole run on this machine (teachers, student, report), one seed or several.
//! - [`up`]: one host's share of a multi-host run.
//! - [`topology`]: which processes run where, and what each is told.
//! - [`supervisor`]: starts, watches and restarts processes, with backoff.
//! - [`chaos`]: faults against a running run, and the account of what survived.
//! - [`roles`]: the role processes the supervisor starts (actor, learner, router).
//! - [`signals`]: SIGTERM and SIGINT as a flag, and the exit code of an interrupted role.
//! - [`presets`]: the built-in presets, compiled in.

pub mod chaos;
pub mod presets;
pub mod roles;
pub mod run;
pub mod signals;
pub mod supervisor;
pub mod topology;
pub mod up;
