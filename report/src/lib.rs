//! geonav's evaluation and report: every method scored on the same seeded tasks, the paper's
//! tables and figures (real charts: axes, units, legends, as PNG), the report over several
//! runs, and the paper's §2.3 DQN study.
//!
//! # Layout
//! - [`named_policy`]: the policies every evaluation knows by name (oracle, bionic methods,
//!   the parallel controller, trained networks).
//! - [`report`]: one run's report (`report.md`, `results.json`, the figures).
//! - [`results`]: what a report holds, shared by [`report`] and [`aggregate`].
//! - [`aggregate`]: the report over several runs (seeds): ranges, IQM, bootstrap intervals.
//! - [`assess`]: the impact assessment, every method at every world level (`geonav assess`).
//! - [`targets`]: the disturbed world's targets, for a report with a chain and a map-free bar.
//! - [`dqn_study`]: the paper's §2.3 study, DQN trained and untrained.
//! - Figures: [`field_map`] (Fig. 3-2), [`curves`] (Fig. 5.1), [`box_plots`] (Fig. 5.2),
//!   [`trajectories`] (Fig. 5.3), [`level_curves`] (the assessment's SR and NE against the
//!   world level), [`time_series`] (a benchmark's memory over time), with
//!   [`font`] (a TrueType font found on the system) and `png_file` (drawn beside its name and
//!   renamed into place, never torn).

pub mod aggregate;
pub mod assess;
pub mod box_plots;
pub mod curves;
pub mod dqn_study;
pub mod field_map;
pub mod font;
pub mod level_curves;
pub mod named_policy;
mod png_file;
pub mod report;
pub mod results;
pub mod targets;
pub mod time_series;
pub mod trajectories;

/// Errors from drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("no usable font: {0}")]
    Font(#[from] font::FontError),
    #[error("cannot draw {path}: {message}")]
    Draw { path: String, message: String },
    #[error("writing {path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

pub(crate) fn draw_err<E: std::fmt::Display>(path: &std::path::Path) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError::Draw { path: path.display().to_string(), message: e.to_string() }
}
