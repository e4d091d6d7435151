//! The paper's Fig. 3-2: total intensity F over the map, with the training regions drawn and
//! labelled, and a colour bar in nT; and the same map of the anomaly, F minus the main field's,
//! its colours spanning the central 98% of its values about zero (a few local anomalies of
//! hundreds of nT would otherwise leave the tens of nT between them one colour).

use std::path::Path;

use geonav_common::field::FieldModel;
use geonav_common::geo::LonLat;
use geonav_common::grid::Grid;
use geonav_common::region::Bounds;
use plotters::prelude::*;

use crate::font::{FAMILY, ensure_font};
use crate::png_file::draw_png;
use crate::{FigureError, draw_err};

/// A labelled rectangle to draw on the map.
pub struct LabelledRegion<'a> {
    pub name: &'a str,
    pub bounds: Bounds,
}

/// Draws F over `grid` (which covers `map`) with `regions` outlined, to a PNG at `out`.
pub fn draw_field_map(out: &Path, grid: &Grid, map: Bounds, regions: &[LabelledRegion<'_>], title: &str) -> Result<(), FigureError> {
    draw_map(out, map, regions, title, "F (nT)", ColourRange::Full, &|p| grid.cell(grid.locate_clamped(p)).f_nt as f64)
}

/// Draws the anomaly over `grid`: its F at each node minus the main field's F there (`model`).
pub fn draw_anomaly_map(
    out: &Path,
    grid: &Grid,
    model: &FieldModel,
    map: Bounds,
    regions: &[LabelledRegion<'_>],
    title: &str,
) -> Result<(), FigureError> {
    draw_map(out, map, regions, title, "dF (nT), 98%", ColourRange::Symmetric { share: ANOMALY_SHARE }, &|p| {
        let c = grid.locate_clamped(p);
        let node = grid.position(c);
        grid.cell(c).f_nt as f64 - model.at_unchecked(node.lon, node.lat).f_nt
    })
}

/// The share of the anomaly's values its colours span: the rest, the strongest, saturate.
const ANOMALY_SHARE: f64 = 0.98;

/// The values a map's colours span.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ColourRange {
    /// From the least value to the greatest.
    Full,
    /// From `-a` to `a`, `a` the magnitude that `share` of the values stay within; the values
    /// beyond take the end colours.
    Symmetric { share: f64 },
}

/// Draws `value` over `map` with `regions` outlined and a colour bar captioned `bar_caption`.
fn draw_map(
    out: &Path,
    map: Bounds,
    regions: &[LabelledRegion<'_>],
    title: &str,
    bar_caption: &str,
    range: ColourRange,
    value: &dyn Fn(LonLat) -> f64,
) -> Result<(), FigureError> {
    ensure_font()?;
    let err = draw_err(out);
    draw_png(out, (1200, 720), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (main, bar) = root.split_horizontally(1060);

        let raster = Raster::sample(value, map, 450, 250);
        let (cols, dlon, dlat) = (raster.cols, raster.dlon, raster.dlat);
        let [lo, hi] = raster.span(range);
        let colour = |v: f64| ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi.max(lo + 1e-9));

        let mut chart = ChartBuilder::on(&main)
            .caption(title, (FAMILY, 26))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(64)
            .build_cartesian_2d(map.lon[0]..map.lon[1], map.lat[0]..map.lat[1])
            .map_err(&err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("Longitude (degrees east)")
            .y_desc("Latitude (degrees north)")
            .label_style((FAMILY, 16))
            .axis_desc_style((FAMILY, 18))
            .draw()
            .map_err(&err)?;
        chart
            .draw_series(raster.values.iter().enumerate().map(|(k, v)| {
                let (r, c) = (k / cols, k % cols);
                let x0 = map.lon[0] + c as f64 * dlon;
                let y0 = map.lat[0] + r as f64 * dlat;
                Rectangle::new([(x0, y0), (x0 + dlon, y0 + dlat)], colour(*v).filled())
            }))
            .map_err(&err)?;
        for region in regions {
            let b = region.bounds;
            chart
                .draw_series(std::iter::once(Rectangle::new([(b.lon[0], b.lat[0]), (b.lon[1], b.lat[1])], RED.stroke_width(3))))
                .map_err(&err)?;
            let centre = ((b.lon[0] + b.lon[1]) / 2.0, (b.lat[0] + b.lat[1]) / 2.0);
            let style = TextStyle::from((FAMILY, 30).into_font()).color(&WHITE).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
            chart.draw_series(std::iter::once(Text::new(region.name.to_string(), centre, style))).map_err(&err)?;
        }

        draw_colour_bar(&bar, lo, hi, bar_caption, out)?;
        Ok(())
    })
}

/// A value sampled on a raster of `cols` x `rows` points over the map (a few pixels per cell), with
/// its range.
struct Raster {
    values: Vec<f64>,
    cols: usize,
    dlon: f64,
    dlat: f64,
    lo: f64,
    hi: f64,
}

impl Raster {
    fn sample(value: &dyn Fn(LonLat) -> f64, map: Bounds, cols: usize, rows: usize) -> Self {
        let (dlon, dlat) = ((map.lon[1] - map.lon[0]) / cols as f64, (map.lat[1] - map.lat[0]) / rows as f64);
        let mut values = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            for c in 0..cols {
                let p = LonLat::new(map.lon[0] + (c as f64 + 0.5) * dlon, map.lat[0] + (r as f64 + 0.5) * dlat);
                values.push(value(p));
            }
        }
        Self::of(values, cols, dlon, dlat)
    }

    /// A raster of `values`, with their range.
    fn of(values: Vec<f64>, cols: usize, dlon: f64, dlat: f64) -> Self {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self { values, cols, dlon, dlat, lo, hi }
    }

    /// The values the colours span, as `range` asks.
    fn span(&self, range: ColourRange) -> [f64; 2] {
        match range {
            ColourRange::Full => [self.lo, self.hi],
            ColourRange::Symmetric { share } => {
                let mut magnitudes: Vec<f64> = self.values.iter().map(|v| v.abs()).filter(|v| v.is_finite()).collect();
                if magnitudes.is_empty() {
                    return [self.lo, self.hi];
                }
                magnitudes.sort_by(f64::total_cmp);
                let k = ((share.clamp(0.0, 1.0) * magnitudes.len() as f64).ceil() as usize).clamp(1, magnitudes.len());
                let a = magnitudes[k - 1].max(1e-9);
                [-a, a]
            }
        }
    }
}

/// The colour bar from `lo` to `hi` nT, in viridis.
fn draw_colour_bar(
    bar: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    lo: f64,
    hi: f64,
    caption: &str,
    out: &Path,
) -> Result<(), FigureError> {
    let err = draw_err(out);
    let colour = |v: f64| ViridisRGB::get_color_normalized(v, lo, hi.max(lo + 1e-9));
    let mut cb = ChartBuilder::on(bar)
        .margin_top(50)
        .margin_bottom(62)
        .margin_right(8)
        .y_label_area_size(90)
        .caption(caption, (FAMILY, 16))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(&err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FAMILY, 14))
        .draw()
        .map_err(&err)?;
    let steps = 200;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour((a + b) / 2.0).filled())
    }))
    .map_err(&err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_few_strong_anomalies_saturate_instead_of_stretching_the_colours() {
        // 98 values within 50 nT, one at +400 and one at -900: the colours span +-50.
        let mut values: Vec<f64> = (0..98).map(|k| -49.0 + k as f64).collect();
        values.extend([400.0, -900.0]);
        let r = Raster::of(values.clone(), values.len(), 1.0, 1.0);
        assert_eq!(r.span(ColourRange::Full), [-900.0, 400.0]);
        assert_eq!(r.span(ColourRange::Symmetric { share: 0.98 }), [-49.0, 49.0]);
        assert_eq!(r.span(ColourRange::Symmetric { share: 1.0 }), [-900.0, 900.0]);
    }
}
