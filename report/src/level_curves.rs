//! The impact assessment's figure: SR and NE of every method against the world level, a
//! column per suite, and one legend for every panel in a column of its own at the right, so
//! that no label hides a curve.

use std::path::Path;

use plotters::prelude::*;

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// One method's values at each level, `None` where it was not scored.
pub struct LevelSeries {
    pub method: String,
    pub values: Vec<Option<f64>>,
}

/// A panel: its title, y axis, and a series per method.
pub struct LevelPanel {
    pub title: String,
    pub y_desc: String,
    pub series: Vec<LevelSeries>,
}

/// The legend's column, pixels.
const LEGEND_WIDTH: u32 = 300;

/// Series colours, well apart for the dozen methods a report has (matplotlib's `tab10`, then
/// black, a light blue, an indigo and a light green, so that the thirteenth method, the oracle
/// in an assessment, is not a lighter orange beside the second); more methods than these take
/// Palette99's.
const COLOURS: [(u8, u8, u8); 14] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (0, 0, 0),
    (174, 199, 232),
    (40, 30, 170),
    (152, 223, 138),
];

/// The colour of the `i`-th method.
fn colour(i: usize) -> RGBAColor {
    COLOURS.get(i).map_or_else(|| Palette99::pick(i).to_rgba(), |&(r, g, b)| RGBColor(r, g, b).to_rgba())
}

/// Draws `panels` (a row of SR panels over a row of NE panels, `columns` wide) against the
/// levels named `levels`, each method in the same colour in every panel.
pub fn draw_level_curves(out: &Path, title: &str, levels: &[String], panels: &[LevelPanel], columns: usize) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    let rows = panels.len().div_ceil(columns.max(1));
    let plots_width = 800 * columns as u32;
    draw_png(out, (plots_width + LEGEND_WIDTH, 560 * rows as u32 + 50), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (top, body) = root.split_vertically(50);
        top.draw(&Text::new(title.to_string(), (14, 12), (FAMILY, 24).into_font())).map_err(&err)?;
        let (plots, legend) = body.split_horizontally(plots_width);
        // Every panel has the same methods in the same order, so one legend serves them all.
        let methods: Vec<&str> = panels.first().map(|p| p.series.iter().map(|s| s.method.as_str()).collect()).unwrap_or_default();
        for (i, method) in methods.iter().enumerate() {
            let (colour, y) = (colour(i), 60 + 26 * i as i32);
            legend.draw(&PathElement::new(vec![(10, y), (40, y)], colour.stroke_width(3))).map_err(&err)?;
            legend.draw(&Circle::new((25, y), 4, colour.filled())).map_err(&err)?;
            legend.draw(&Text::new(method.to_string(), (48, y - 9), (FAMILY, 16).into_font())).map_err(&err)?;
        }
        for (area, panel) in plots.split_evenly((rows, columns)).iter().zip(panels) {
            let y_max = panel.series.iter().flat_map(|s| s.values.iter().flatten()).fold(1.0f64, |a, b| a.max(*b)) * 1.05;
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FAMILY, 20))
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(-0.2..(levels.len() as f64 - 0.8), 0.0..y_max)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .x_labels(levels.len())
                .x_label_formatter(&|x| levels.get(x.round() as usize).cloned().unwrap_or_default())
                .y_label_formatter(&|y| format!("{y:.0}"))
                .x_desc("World level")
                .y_desc(panel.y_desc.as_str())
                .label_style((FAMILY, 15))
                .axis_desc_style((FAMILY, 17))
                .draw()
                .map_err(&err)?;
            for (i, s) in panel.series.iter().enumerate() {
                let colour = colour(i);
                let points: Vec<(f64, f64)> = s.values.iter().enumerate().filter_map(|(k, v)| v.map(|v| (k as f64, v))).collect();
                chart
                    .draw_series(PointSeries::of_element(points.iter().copied(), 4, colour.filled(), &|c, s, st| Circle::new(c, s, st)))
                    .map_err(&err)?;
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2))).map_err(&err)?;
            }
        }
        Ok(())
    })
}
