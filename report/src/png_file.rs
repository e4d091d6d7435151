//! A figure is written whole or not at all: it is drawn into a temp file beside its final name
//! (keeping the `.png` extension, by which plotters picks the encoder), then fsynced and
//! renamed into place. A full disk or a crash mid-write leaves the previous figure, or none,
//! never a torn PNG under the figure's name.

use std::path::Path;

use geonav_common::atomic_file::PendingFile;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{FigureError, draw_err};

/// Draws a `size` PNG for `out` with `draw`, then moves it into place.
pub(crate) fn draw_png(
    out: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), FigureError>,
) -> Result<(), FigureError> {
    let pending = PendingFile::new(out.with_extension(format!("tmp.{}.png", std::process::id())), out);
    {
        let root = BitMapBackend::new(pending.path(), size).into_drawing_area();
        draw(root.clone())?;
        root.present().map_err(draw_err(out))?;
    }
    pending.commit().map_err(|source| FigureError::Write { path: out.display().to_string(), source })
}
