//! One file per subcommand: its arguments (clap) and what it does, calling the libraries
//! with their own typed options.

pub mod assess;
pub mod bench;
pub mod chaos;
pub mod config;
pub mod credentials;
pub mod distill;
pub mod eval;
pub mod export;
pub mod field;
pub mod observe;
pub mod plot;
pub mod report;
pub mod roles;
pub mod run;
pub mod train;
pub mod up;
