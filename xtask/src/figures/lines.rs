//! Line plots against time: panels stacked under a title, each with its own y axis (linear or
//! log) and its legend beside it, sharing the time axis.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::canvas::{Figure, err};
use super::font::FAMILY;
use super::legend::{self, Entry, Key};
use super::ticks;

/// At most this many points per series are drawn; longer series are min/max decimated.
pub const MAX_POINTS: usize = 5000;

/// Figure width without the legend column, and the default height of one panel, in pixels.
const PLOT_W: u32 = 820;
pub const PANEL_H: u32 = 330;
const TITLE_H: u32 = 40;
const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 45;
const CAPTION_H: u32 = 26;

/// Tableau-10: distinguishable, and legible on white.
pub const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One drawn line.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dashed: bool,
}

/// One set of axes.
pub struct Panel {
    /// Drawn above the axes (a limb's name).
    pub caption: Option<String>,
    pub y_label: String,
    pub log_y: bool,
    pub height: u32,
    pub series: Vec<Series>,
}

impl Panel {
    pub fn new(y_label: impl Into<String>) -> Self {
        Self {
            caption: None,
            y_label: y_label.into(),
            log_y: false,
            height: PANEL_H,
            series: Vec::new(),
        }
    }

    /// Add `y` against `t`; the k-th line of a panel gets the k-th colour (solid for the first
    /// ten, then dashed).
    pub fn add(&mut self, label: &str, t: &[f64], y: &[f64]) {
        let k = self.series.len();
        self.add_styled(label, t, y, COLORS[k % COLORS.len()], (k / COLORS.len()) % 2 == 1);
    }

    /// Add `y` against `t` in this style; points that cannot be drawn (not finite, or not
    /// positive on a log axis) are left out.
    pub fn add_styled(&mut self, label: &str, t: &[f64], y: &[f64], color: RGBColor, dashed: bool) {
        let keep = |v: f64| v.is_finite() && (!self.log_y || v > 0.0);
        let points: Vec<(f64, f64)> = t
            .iter()
            .zip(y)
            .filter(|(t, y)| t.is_finite() && keep(**y))
            .map(|(t, y)| (*t, *y))
            .collect();
        self.series.push(Series {
            label: label.to_string(),
            points: decimate(points, MAX_POINTS),
            color,
            dashed,
        });
    }

    fn legend(&self) -> Vec<Entry> {
        self.series
            .iter()
            .map(|s| Entry::new(Key::Line { color: s.color, dashed: s.dashed }, &s.label))
            .collect()
    }

    fn drawn_height(&self) -> u32 {
        self.height.max(legend::height(self.series.len()) + 30)
    }
}

/// At most `max` points (`max >= 4`): the first and the last, and between them the minimum and
/// the maximum of each bucket in time order, so spikes survive.
pub fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max {
        return points;
    }
    let inner = &points[1..points.len() - 1];
    let buckets = (max - 2) / 2;
    let mut out = Vec::with_capacity(max);
    out.push(points[0]);
    for b in 0..buckets {
        let chunk = &inner[b * inner.len() / buckets..(b + 1) * inner.len() / buckets];
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(lo), Some(hi)) = (chunk.iter().min_by(by_y), chunk.iter().max_by(by_y)) else {
            continue;
        };
        let (first, second) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        out.push(*first);
        if second != first {
            out.push(*second);
        }
    }
    out.push(points[points.len() - 1]);
    out
}

/// The span of `t` (finite values), so every figure of a run shares it.
pub fn x_range(t: &[f64]) -> Range<f64> {
    let (lo, hi) = t
        .iter()
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| (lo.min(t), hi.max(t)));
    if lo > hi {
        0.0..1.0
    } else if lo == hi {
        lo - 0.5..hi + 0.5
    } else {
        lo..hi
    }
}

fn y_range(panel: &Panel) -> Range<f64> {
    let ys = panel.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let (lo, hi) =
        ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
    if panel.log_y {
        if lo > hi {
            1e-16..1.0
        } else if lo == hi {
            lo / 10.0..hi * 10.0
        } else {
            lo / 2.0..hi * 2.0
        }
    } else if lo > hi {
        -1.0..1.0
    } else if lo == hi {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        lo - pad..hi + pad
    } else {
        let pad = 0.05 * (hi - lo);
        lo - pad..hi + pad
    }
}

/// Panels stacked under a title, sharing the time axis `x`.
pub struct LineFigure {
    pub title: String,
    pub x: Range<f64>,
    pub x_label: String,
    pub panels: Vec<Panel>,
}

impl LineFigure {
    fn legend_w(&self) -> u32 {
        let entries: Vec<Entry> = self.panels.iter().flat_map(Panel::legend).collect();
        legend::width(&entries, 140, 420)
    }
}

impl Figure for LineFigure {
    fn size(&self) -> (u32, u32) {
        (
            PLOT_W + self.legend_w(),
            TITLE_H + self.panels.iter().map(Panel::drawn_height).sum::<u32>(),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (title, mut rest) = root.split_vertically(TITLE_H);
        title.titled(&self.title, (FAMILY, 20)).map_err(err)?;
        for panel in &self.panels {
            let (area, below) = rest.split_vertically(panel.drawn_height());
            rest = below;
            let (plot, legend_area) = area.split_horizontally(PLOT_W);
            draw_panel(&plot, panel, &self.x, &self.x_label)?;
            legend::draw(&legend_area, &panel.legend())?;
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: &Range<f64>,
    x_label: &str,
) -> Result<(), String> {
    let mut builder = ChartBuilder::on(plot);
    builder.margin(MARGIN).x_label_area_size(X_LABEL_AREA).y_label_area_size(95);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, (FAMILY, 16));
    }
    let y = y_range(panel);
    let caption_h = if panel.caption.is_some() { CAPTION_H } else { 0 };
    let pixels =
        f64::from(plot.dim_in_pixel().1.saturating_sub(2 * MARGIN + X_LABEL_AREA + caption_h));
    if panel.log_y {
        let coord = y
            .clone()
            .log_scale()
            .with_key_points(ticks::log_ticks(&y, pixels))
            .with_light_points(ticks::log_grid(&y));
        let chart = builder.build_cartesian_2d(x.clone(), coord).map_err(err)?;
        draw_chart(chart, panel, (x_label, x), (&|v| ticks::log_label(*v), 10))
    } else {
        let chart = builder
            .build_cartesian_2d::<RangedCoordf64, RangedCoordf64>(
                x.clone().into(),
                y.clone().into(),
            )
            .map_err(err)?;
        let count = ticks::linear_count(pixels);
        draw_chart(chart, panel, (x_label, x), (&|v| ticks::linear(*v, &y), count))
    }
}

fn draw_chart<DB: DrawingBackend, Y>(
    mut chart: ChartContext<'_, DB, Cartesian2d<RangedCoordf64, Y>>,
    panel: &Panel,
    (x_label, x): (&str, &Range<f64>),
    (y_label, y_count): (&dyn Fn(&f64) -> String, usize),
) -> Result<(), String>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| ticks::linear(*v, x))
        .y_label_formatter(y_label)
        .y_labels(y_count)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(err)?;
    for s in &panel.series {
        let style = s.color.stroke_width(2);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))
                .map_err(err)?;
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style)).map_err(err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_runs_are_decimated_keeping_extremes() {
        let n = 20_001;
        let mut points: Vec<(f64, f64)> =
            (0..n).map(|i| (i as f64, (i as f64 * 0.01).sin())).collect();
        points[12_345].1 = 50.0;
        points[777].1 = -50.0;
        let d = decimate(points.clone(), MAX_POINTS);
        assert!(d.len() <= MAX_POINTS && d.len() > MAX_POINTS / 2, "{}", d.len());
        assert_eq!(d.first(), points.first());
        assert_eq!(d.last(), points.last());
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
        assert!(d.contains(&points[12_345]) && d.contains(&points[777]), "spikes kept");
        assert_eq!(decimate(points[..100].to_vec(), MAX_POINTS).len(), 100);
    }
}
