//! geonav's figures: real charts (axes, units, legends) as PNG.
//!
//! # Layout
//! - [`font`]: finds a TrueType font on the system and registers it with plotters.
//! - [`field_map`]: the paper's Fig. 3-2, total intensity over the map with the training regions.
//! - [`curves`]: reward curves (the paper's Fig. 5.1 panels) from training logs.
//! - [`box_plots`]: the paper's Fig. 5.2, box plots of heading MAE/RMSE, NE and TNT per method.
//! - [`trajectories`]: the paper's Fig. 5.3, trajectories of several tasks for every method.
//! - [`time_series`]: measurements over time (a benchmark's resident memory per minute).
//! - `png_file`: every figure is drawn beside its name and renamed into place (never torn).

pub mod box_plots;
pub mod curves;
pub mod field_map;
pub mod font;
mod png_file;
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
