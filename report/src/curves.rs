//! Reward curves (the paper's Fig. 5.1 panels): episodic return per episode, raw and as a
//! moving average, one colour per run.

use std::path::Path;

use plotters::prelude::*;

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// One run's curve: a label and `(episode, return)` points.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Reads `episode` and `return` columns of an `episodes.csv` written by the training loop.
pub fn read_episodes_csv(path: &Path) -> Result<Vec<(f64, f64)>, FigureError> {
    let bad = |m: String| FigureError::Draw { path: path.display().to_string(), message: m };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or_else(|| bad("empty file".into()))?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| bad(format!("no column {name:?}")));
    let (ie, ir) = (col("episode")?, col("return")?);
    let mut points = Vec::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| bad(format!("line {}: bad number", k + 2)));
        points.push((num(ie)?, num(ir)?));
    }
    Ok(points)
}

/// Moving average over `window` points (shorter at the start).
pub fn moving_average(points: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len());
    let mut sum = 0.0;
    for (i, (x, y)) in points.iter().enumerate() {
        sum += y;
        if i >= window {
            sum -= points[i - window].1;
        }
        out.push((*x, sum / (i + 1).min(window) as f64));
    }
    out
}

/// Draws the curves to a PNG.
pub fn draw_reward_curves(out: &Path, curves: &[Curve], title: &str, window: usize) -> Result<(), FigureError> {
    ensure_font()?;
    draw_png(out, (1000, 620), |root| {
        root.fill(&WHITE).map_err(draw_err(out))?;
        draw_panel(&root, out, curves, title, window, 24)?;
        Ok(())
    })
}

/// The paper's Fig. 5.1: one panel per region (`(title, curves)`, up to four, 2 x 2), each with
/// its teachers' curves (the three reward modes when the run trained them).
pub fn draw_reward_curve_panels(out: &Path, panels: &[(String, Vec<Curve>)], title: &str, window: usize) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    draw_png(out, (1600, 1100), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (top, body) = root.split_vertically(44);
        top.draw(&Text::new(title.to_string(), (14, 10), (FAMILY, 24).into_font())).map_err(&err)?;
        for (area, (panel_title, curves)) in body.split_evenly((2, 2)).iter().zip(panels) {
            draw_panel(area, out, curves, panel_title, window, 19)?;
        }
        Ok(())
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    out: &Path,
    curves: &[Curve],
    title: &str,
    window: usize,
    caption: u32,
) -> Result<(), FigureError> {
    let err = draw_err(out);
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let x_max = all().map(|p| p.0).fold(1.0, f64::max);
    let (mut y_min, mut y_max) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    if !y_min.is_finite() {
        (y_min, y_max) = (0.0, 1.0);
    }
    let pad = 0.05 * (y_max - y_min).max(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, caption))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, (y_min - pad)..(y_max + pad))
        .map_err(&err)?;
    draw_axes(&mut chart, out, "Episode", "Episodic return")?;
    for (i, c) in curves.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart.draw_series(LineSeries::new(c.points.iter().copied(), colour.mix(0.18))).map_err(&err)?;
        chart
            .draw_series(LineSeries::new(moving_average(&c.points, window), colour.stroke_width(2)))
            .map_err(&err)?
            .label(format!("{} (mean of {window})", c.label))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    draw_legend(&mut chart, out)
}

/// A chart's grid and axes, whole numbers on both, with their descriptions.
pub(crate) fn draw_axes<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    out: &Path,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), FigureError> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()
        .map_err(draw_err(out))
}

/// The legend of a chart's labelled series, in its lower right corner.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    out: &Path,
) -> Result<(), FigureError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()
        .map_err(draw_err(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_of_a_ramp() {
        let p: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, i as f64)).collect();
        let m = moving_average(&p, 2);
        assert_eq!(m.iter().map(|p| p.1).collect::<Vec<_>>(), vec![0.0, 0.5, 1.5, 2.5, 3.5]);
    }
}
