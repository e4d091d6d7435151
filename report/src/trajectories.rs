//! The paper's Fig. 5.3: trajectories of several tasks for every method, one panel per task,
//! over the total intensity F around the task, with start and goal marked.

use std::path::Path;

use geonav_common::geo::LonLat;
use geonav_common::grid::Grid;
use plotters::prelude::*;

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// Legend entries per row.
const LEGEND_PER_ROW: usize = 9;

/// One task's panel: its start, goal and each method's path.
pub struct TaskPaths {
    pub start: LonLat,
    pub goal: LonLat,
    /// `(method, positions)`, in the legend's order.
    pub paths: Vec<(String, Vec<LonLat>)>,
}

/// Draws up to nine panels (3 x 3) to a PNG.
pub fn draw_trajectories(out: &Path, grid: &Grid, tasks: &[TaskPaths], title: &str) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    // The legend: up to nine methods a row.
    let methods = tasks.first().map_or(0, |t| t.paths.len());
    let legend_rows = methods.div_ceil(LEGEND_PER_ROW).max(1) as i32;
    let top_height = 40 + 22 * legend_rows;
    draw_png(out, (1500, 1500 + top_height as u32), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (top, body) = root.split_vertically(top_height);
        top.draw(&Text::new(title.to_string(), (14, 8), (FAMILY, 24).into_font())).map_err(&err)?;
        if let Some(first) = tasks.first() {
            // The legend: one colour per method.
            for (i, (name, _)) in first.paths.iter().enumerate() {
                let x = 14 + 160 * (i % LEGEND_PER_ROW) as i32;
                let y = 40 + 22 * (i / LEGEND_PER_ROW) as i32;
                let c = Palette99::pick(i).to_rgba();
                top.draw(&Rectangle::new([(x, y), (x + 24, y + 12)], c.filled())).map_err(&err)?;
                top.draw(&Text::new(name.clone(), (x + 30, y - 4), (FAMILY, 16).into_font())).map_err(&err)?;
            }
        }
        for (panel, task) in body.split_evenly((3, 3)).iter().zip(tasks) {
            // Around start and goal: a path that wanders off leaves the panel (where it leaves shows
            // which way it went) rather than shrinking every other path to a dot.
            let (s, g) = (task.start, task.goal);
            let (lon0, lon1, lat0, lat1) = (s.lon.min(g.lon), s.lon.max(g.lon), s.lat.min(g.lat), s.lat.max(g.lat));
            let pad = 0.6 * (lon1 - lon0).max(lat1 - lat0).max(0.1);
            let (lon0, lon1, lat0, lat1) = (lon0 - pad, lon1 + pad, lat0 - pad, lat1 + pad);
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(34)
                .y_label_area_size(50)
                .build_cartesian_2d(lon0..lon1, lat0..lat1)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(4)
                .y_labels(4)
                .label_style((FAMILY, 12))
                .x_desc("lon (°E)")
                .y_desc("lat (°N)")
                .axis_desc_style((FAMILY, 13))
                .draw()
                .map_err(&err)?;
            // F around the task as a grey background.
            let n = 60;
            let (dx, dy) = ((lon1 - lon0) / n as f64, (lat1 - lat0) / n as f64);
            let values: Vec<f64> = (0..n * n)
                .map(|k| grid.cell(grid.locate_clamped(LonLat::new(lon0 + (k % n) as f64 * dx, lat0 + (k / n) as f64 * dy))).f_nt as f64)
                .collect();
            let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
            chart
                .draw_series(values.iter().enumerate().map(|(k, v)| {
                    let (x, y) = (lon0 + (k % n) as f64 * dx, lat0 + (k / n) as f64 * dy);
                    let g = 255.0 - 70.0 * (v - lo) / (hi - lo).max(1e-9);
                    Rectangle::new([(x, y), (x + dx, y + dy)], RGBColor(g as u8, g as u8, g as u8).filled())
                }))
                .map_err(&err)?;
            for (i, (_, path)) in task.paths.iter().enumerate() {
                let c = Palette99::pick(i).to_rgba();
                let inside = |p: &LonLat| (lon0..=lon1).contains(&p.lon) && (lat0..=lat1).contains(&p.lat);
                // Up to where the path first leaves the panel, that point moved onto its edge.
                let mut points: Vec<(f64, f64)> = path.iter().take_while(|p| inside(p)).map(|p| (p.lon, p.lat)).collect();
                if let Some(out) = path.get(points.len()) {
                    points.push((out.lon.clamp(lon0, lon1), out.lat.clamp(lat0, lat1)));
                }
                chart.draw_series(std::iter::once(PathElement::new(points, c.stroke_width(2)))).map_err(&err)?;
            }
            chart.draw_series(std::iter::once(Circle::new((task.start.lon, task.start.lat), 6, BLACK.filled()))).map_err(&err)?;
            chart.draw_series(std::iter::once(TriangleMarker::new((task.goal.lon, task.goal.lat), 9, RED.filled()))).map_err(&err)?;
        }
        Ok(())
    })
}
