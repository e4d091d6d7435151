//! The paper's Fig. 5.2: box plots of heading MAE, heading RMSE, NE and TNT per method (four
//! panels), from each method's distribution over a suite (whiskers at min and max, box from
//! the first to the third quartile, a line at the median, a dot at the mean).

use std::path::Path;

use geonav_common::metrics::{Distribution, SuiteSummary};
use plotters::prelude::*;

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// Draws the four panels for `methods` (label, summary) to a PNG.
/// A panel's title and the distribution it draws from a summary.
type Pick = fn(&SuiteSummary) -> Distribution;

pub fn draw_box_plots(out: &Path, methods: &[(String, SuiteSummary)], title: &str) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    draw_png(out, (1400, 900), |root| {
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
                .x_label_area_size(40)
                .y_label_area_size(60)
                .caption(label, (FAMILY, 18))
                .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..hi)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|x| {
                    let i = x.round() as usize;
                    if (x - x.round()).abs() < 1e-6 && i < n { methods[i].0.clone() } else { String::new() }
                })
                .label_style((FAMILY, 13))
                .draw()
                .map_err(&err)?;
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
