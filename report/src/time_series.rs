//! Measurements over time (a benchmark's samples, as resident memory per minute): one line per
//! series, with points, on shared axes that start at zero.

use std::path::Path;

use plotters::prelude::*;

use crate::curves::{Curve, draw_axes, draw_legend};
use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// Draws `series` (`(x, y)` points each) to a PNG with the given axis descriptions.
pub fn draw_time_series(out: &Path, series: &[Curve], title: &str, x_desc: &str, y_desc: &str) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    let all = || series.iter().flat_map(|c| c.points.iter());
    let x_max = all().map(|p| p.0).fold(1.0, f64::max);
    let y_max = all().map(|p| p.1).fold(1.0, f64::max) * 1.15;
    draw_png(out, (1000, 560), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, 0.0..y_max)
            .map_err(&err)?;
        draw_axes(&mut chart, out, x_desc, y_desc)?;
        for (i, c) in series.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(c.points.iter().copied(), colour.stroke_width(2)).point_size(3))
                .map_err(&err)?
                .label(c.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        draw_legend(&mut chart, out)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_time_series_is_drawn_to_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("rss.png");
        let series = vec![Curve { label: "learner".into(), points: vec![(0.0, 100.0), (1.0, 120.0), (2.0, 121.0)] }];
        draw_time_series(&out, &series, "Resident memory", "Minutes", "MiB").unwrap();
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(bytes.len() > 5_000, "an empty image: {} bytes", bytes.len());
    }
}
