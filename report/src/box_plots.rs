//! The paper's Fig. 5.2: box plots of heading MAE, heading RMSE, NE and TNT per method (four
//! panels), from each method's distribution over a suite (whiskers at min and max, box from
//! the first to the third quartile, a line at the median, a dot at the mean).

use std::path::Path;

use geonav_common::metrics::{Distribution, SuiteSummary};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// A panel's title and the distribution it draws from a summary.
type Pick = fn(&SuiteSummary) -> Distribution;

/// Pixels under each panel for the method names, written downwards.
const LABEL_AREA: u32 = 110;

/// Draws the four panels for `methods` (label, summary) to a PNG.
pub fn draw_box_plots(out: &Path, methods: &[(String, SuiteSummary)], title: &str) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    draw_png(out, (1400, 1100), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (top, body) = root.split_vertically(40);
        top.draw(&Text::new(title.to_string(), (14, 8), (FAMILY, 24).into_font())).map_err(&err)?;
        let panels = body.split_evenly((2, 2));
        let pick: [(&str, Pick); 4] = [
            ("Heading MAE (degrees)", |s| s.distributions.heading_mae_deg),
            ("Heading RMSE (degrees)", |s| s.distributions.heading_rmse_deg),
            ("NE: final distance to the goal (km)", |s| s.distributions.ne_km),
            ("TNT: steps per episode", |s| s.distributions.tnt_steps),
        ];
        for (panel, (label, get)) in panels.iter().zip(pick) {
            let ds: Vec<Distribution> = methods.iter().map(|(_, s)| get(s)).collect();
            let hi = ds.iter().map(|d| d.max).fold(1e-9, f64::max) * 1.05;
            let n = methods.len();
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                // Method names written downwards under their boxes, so that long ones never overlap.
                .x_label_area_size(LABEL_AREA)
                .y_label_area_size(60)
                .caption(label, (FAMILY, 18))
                .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..hi)
                .map_err(&err)?;
            chart.configure_mesh().disable_x_mesh().x_labels(0).y_label_style((FAMILY, 13)).draw().map_err(&err)?;
            // Each method's name under its box, written downwards from just below the axis.
            let down = TextStyle::from((FAMILY, 13).into_font()).transform(FontTransform::Rotate90).pos(Pos::new(HPos::Left, VPos::Center));
            for (i, (name, _)) in methods.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64, 0.0));
                root.draw(&Text::new(name.clone(), (px, py + 6), down.clone())).map_err(&err)?;
            }
            for (i, d) in ds.iter().enumerate() {
                let x = i as f64;
                let c = Palette99::pick(i).to_rgba();
                chart.draw_series(std::iter::once(PathElement::new(vec![(x, d.min), (x, d.q1)], BLACK.stroke_width(1)))).map_err(&err)?;
                chart.draw_series(std::iter::once(PathElement::new(vec![(x, d.q3), (x, d.max)], BLACK.stroke_width(1)))).map_err(&err)?;
                chart
                    .draw_series(std::iter::once(Rectangle::new([(x - 0.3, d.q1), (x + 0.3, d.q3)], c.mix(0.6).filled())))
                    .map_err(&err)?;
                chart
                    .draw_series(std::iter::once(Rectangle::new([(x - 0.3, d.q1), (x + 0.3, d.q3)], BLACK.stroke_width(1))))
                    .map_err(&err)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![(x - 0.3, d.median), (x + 0.3, d.median)], BLACK.stroke_width(3))))
                    .map_err(&err)?;
                chart.draw_series(std::iter::once(Circle::new((x, d.mean), 4, BLACK.filled()))).map_err(&err)?;
            }
        }
        Ok(())
    })
}
