//! A map over two positive parameters on log-log axes: one coloured cell per grid point (or a
//! marker per point when the points are not a grid), lines over them, a legend beside.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{Figure, err};
use super::font::FAMILY;
use super::legend::{self, Entry};
use super::ticks;

const PLOT_W: u32 = 760;
const PLOT_H: u32 = 640;
const TITLE_H: u32 = 40;
const MARGIN: u32 = 16;
const LABEL_AREA: u32 = 60;

/// The cells of a full grid: the distinct values of each axis, and each point's cell.
pub struct Grid {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// `(i, j)` of point k: `xs[i]`, `ys[j]`.
    pub cell: Vec<(usize, usize)>,
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
}

/// The distinct values, ascending (equal to a relative 1e-9).
fn distinct(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    d
}

impl Grid {
    /// The grid of points `(x[k], y[k])`, if they hold every pair of their distinct values
    /// exactly once (a `softgrasp sweep` grid; a random sample is not one).
    pub fn of(x: &[f64], y: &[f64]) -> Option<Self> {
        let (xs, ys) = (distinct(x), distinct(y));
        let index = |d: &[f64], v: f64| d.iter().position(|u| (u - v).abs() <= 1e-9 * u.abs());
        let cell: Vec<(usize, usize)> = x
            .iter()
            .zip(y)
            .map(|(&a, &b)| Some((index(&xs, a)?, index(&ys, b)?)))
            .collect::<Option<_>>()?;
        let mut seen = vec![false; xs.len() * ys.len()];
        for &(i, j) in &cell {
            if std::mem::replace(&mut seen[i * ys.len() + j], true) {
                return None;
            }
        }
        let (x_edges, y_edges) = (log_edges(&xs), log_edges(&ys));
        seen.iter().all(|s| *s).then_some(Self { xs, ys, cell, x_edges, y_edges })
    }

    /// The cell of point k: its corners `(x0, y0)`, `(x1, y1)`.
    pub fn rect(&self, k: usize) -> [(f64, f64); 2] {
        self.rect_at(self.cell[k])
    }

    /// The cell of `(xs[i], ys[j])`.
    pub fn rect_at(&self, (i, j): (usize, usize)) -> [(f64, f64); 2] {
        let (x, y) = (&self.x_edges, &self.y_edges);
        [(x[i], y[j]), (x[i + 1], y[j + 1])]
    }
}

/// Cell edges on a log axis: the geometric midpoints between values, and as far beyond the
/// ends (a factor of two around a single value).
pub fn log_edges(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n == 1 {
        return vec![values[0] / 2.0, values[0] * 2.0];
    }
    let mid = |a: f64, b: f64| (a * b).sqrt();
    let mut e = vec![values[0] * values[0] / mid(values[0], values[1])];
    e.extend(values.windows(2).map(|w| mid(w[0], w[1])));
    e.push(values[n - 1] * values[n - 1] / mid(values[n - 2], values[n - 1]));
    e
}

/// A line over the map.
pub struct Curve {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Drawn with a marker at each point.
    pub markers: bool,
}

pub struct MapFigure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub cells: Vec<([(f64, f64); 2], RGBColor)>,
    /// Points that are not on a grid.
    pub points: Vec<((f64, f64), RGBColor)>,
    pub curves: Vec<Curve>,
    pub legend: Vec<Entry>,
}

impl MapFigure {
    /// The axes' ranges: everything drawn, with a margin for lone points.
    fn ranges(&self) -> (Range<f64>, Range<f64>) {
        let mut xy: Vec<(f64, f64)> = self.cells.iter().flat_map(|(r, _)| *r).collect();
        for &((x, y), _) in &self.points {
            xy.extend([(x / 1.2, y / 1.2), (x * 1.2, y * 1.2)]);
        }
        xy.extend(self.curves.iter().flat_map(|c| c.points.iter().copied()));
        let range = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v
                .filter(|v| v.is_finite() && *v > 0.0)
                .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
            if lo > hi {
                0.1..10.0
            } else if lo == hi {
                lo / 2.0..hi * 2.0
            } else {
                lo..hi
            }
        };
        (range(&mut xy.iter().map(|p| p.0)), range(&mut xy.iter().map(|p| p.1)))
    }
}

impl Figure for MapFigure {
    fn size(&self) -> (u32, u32) {
        (
            PLOT_W + legend::width(&self.legend, 160, 480),
            TITLE_H + PLOT_H.max(legend::height(self.legend.len()) + 20),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (title, rest) = root.split_vertically(TITLE_H);
        title.titled(&self.title, (FAMILY, 20)).map_err(err)?;
        let (plot, legend_area) = rest.split_horizontally(PLOT_W);
        let (x, y) = self.ranges();
        let (w, h) = plot.dim_in_pixel();
        let axis = |r: &Range<f64>, pixels: u32| {
            let pixels = f64::from(pixels.saturating_sub(2 * MARGIN + LABEL_AREA));
            r.clone()
                .log_scale()
                .with_key_points(ticks::log_ticks(r, pixels))
                .with_light_points(ticks::log_grid(r))
        };
        let mut chart = ChartBuilder::on(&plot)
            .margin(MARGIN)
            .x_label_area_size(LABEL_AREA)
            .y_label_area_size(LABEL_AREA + 10)
            .build_cartesian_2d(axis(&x, w), axis(&y, h))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| ticks::log_label(*v))
            .y_label_formatter(&|v| ticks::log_label(*v))
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(self.cells.iter().map(|(r, c)| Rectangle::new(*r, c.filled())))
            .map_err(err)?;
        chart
            .draw_series(self.points.iter().map(|(p, c)| Circle::new(*p, 5, c.filled())))
            .map_err(err)?;
        for curve in &self.curves {
            let style = curve.color.stroke_width(3);
            chart.draw_series(LineSeries::new(curve.points.iter().copied(), style)).map_err(err)?;
            if curve.markers {
                chart
                    .draw_series(
                        curve.points.iter().map(|p| Circle::new(*p, 4, curve.color.filled())),
                    )
                    .map_err(err)?;
            }
        }
        legend::draw(&legend_area, &self.legend)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_their_cells() {
        let x = [1.0, 1.0, 10.0, 10.0, 100.000_000_000_01, 100.0];
        let y = [0.5, 2.0, 0.5, 2.0, 0.5, 2.0];
        let g = Grid::of(&x, &y).unwrap();
        assert_eq!((g.xs.len(), g.ys.len()), (3, 2));
        let [(x0, y0), (x1, y1)] = g.rect(2);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(x0, 10f64.sqrt()) && close(x1, 1000f64.sqrt()), "{x0} {x1}");
        assert!(close(y0, 0.25) && close(y1, 1.0), "{y0} {y1}");
        assert!(Grid::of(&x[..5], &y[..5]).is_none(), "a missing pair is no grid");
        assert!(Grid::of(&[1.0, 1.0, 2.0], &[1.0, 1.0, 2.0]).is_none(), "a repeated pair either");
        assert_eq!(log_edges(&[4.0]), [2.0, 8.0]);
    }
}
