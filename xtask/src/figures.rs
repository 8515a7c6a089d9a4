//! Paper-style figures from one `timeseries.csv` written by `softgrasp run` (its format is in
//! `docs/outputs.md`): Figs. 6–10 of the paper (object frame `R` against `R_d`, `Δλ_q`, `Δλ_x`
//! and `Δλ_ω`, joint velocities, object velocities), plus the energy balance, the attitude error
//! on a log axis and the fingertip forces and penetrations. SVG only, no system fonts needed.
//!
//! Columns are found by header name, so any number of joints (`q_<joint>`, `qd_<joint>`,
//! `dlq_<joint>`) and fingers (`f_<i>`, `dr_<i>`) works; a missing column is a one-line error
//! naming the file and the column.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// At most this many points per series are drawn; longer series are min/max decimated.
pub const MAX_POINTS: usize = 5000;

/// Figure width without the legend column, and the height of one panel, in pixels.
const PLOT_W: u32 = 820;
const PANEL_H: u32 = 330;
const TITLE_H: u32 = 40;
/// Height of one legend row, in pixels.
const LEGEND_ROW: u32 = 18;

/// Tableau-10: distinguishable, and legible on white.
const COLORS: [RGBColor; 10] = [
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

/// The columns of one `timeseries.csv`, by header name.
pub struct Table {
    path: PathBuf,
    names: Vec<String>,
    cols: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Self, String> {
        let file = path.display();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| format!("{file}: {e}"))?;
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| format!("{file}: {e}"))?
            .iter()
            .map(str::to_string)
            .collect();
        if let Some(dup) =
            names.iter().enumerate().find_map(|(i, n)| names[..i].contains(n).then_some(n))
        {
            return Err(format!("{file}: column `{dup}` appears twice in the header"));
        }
        let mut cols = vec![Vec::new(); names.len()];
        for record in reader.records() {
            let record = record.map_err(|e| format!("{file}: {e}"))?;
            let line = record.position().map_or(0, csv::Position::line);
            for ((field, col), name) in record.iter().zip(&mut cols).zip(&names) {
                let value = field.parse::<f64>().map_err(|_| {
                    format!("{file}: line {line}: column `{name}`: not a number: {field:?}")
                })?;
                col.push(value);
            }
        }
        if cols.first().is_none_or(Vec::is_empty) {
            return Err(format!("{file}: no data rows"));
        }
        Ok(Self { path: path.to_path_buf(), names, cols })
    }

    /// The column called `name`, or a one-line error naming the file and the column.
    pub fn col(&self, name: &str) -> Result<&[f64], String> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.cols[i].as_slice())
            .ok_or_else(|| format!("{}: missing column `{name}`", self.path.display()))
    }

    /// Joint names, in model (header) order, from the `q_<joint>` columns.
    pub fn joints(&self) -> Result<Vec<&str>, String> {
        let joints: Vec<&str> = self.names.iter().filter_map(|n| n.strip_prefix("q_")).collect();
        if joints.is_empty() {
            return Err(format!("{}: no `q_<joint>` columns", self.path.display()));
        }
        Ok(joints)
    }

    /// Finger numbers, ascending, from the `f_<i>` columns.
    pub fn fingers(&self) -> Result<Vec<usize>, String> {
        let mut fingers: Vec<usize> =
            self.names.iter().filter_map(|n| n.strip_prefix("f_")?.parse().ok()).collect();
        fingers.sort_unstable();
        if fingers.is_empty() {
            return Err(format!("{}: no `f_<i>` columns", self.path.display()));
        }
        Ok(fingers)
    }
}

/// One drawn line.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
}

/// One set of axes.
struct Panel {
    y_label: String,
    log_y: bool,
    series: Vec<Series>,
}

impl Panel {
    fn new(y_label: &str) -> Self {
        Self { y_label: y_label.to_string(), log_y: false, series: Vec::new() }
    }

    /// Add column `name` against `t`; the k-th line of a panel gets the k-th colour (solid for
    /// the first ten, then dashed).
    fn add(&mut self, table: &Table, name: &str) -> Result<(), String> {
        let k = self.series.len();
        self.add_styled(table, name, COLORS[k % COLORS.len()], (k / COLORS.len()) % 2 == 1)
    }

    fn add_styled(
        &mut self,
        table: &Table,
        name: &str,
        color: RGBColor,
        dashed: bool,
    ) -> Result<(), String> {
        let t = table.col("t")?;
        let y = table.col(name)?;
        let keep = |v: f64| v.is_finite() && (!self.log_y || v > 0.0);
        let points: Vec<(f64, f64)> = t
            .iter()
            .zip(y)
            .filter(|(t, y)| t.is_finite() && keep(**y))
            .map(|(t, y)| (*t, *y))
            .collect();
        self.series.push(Series {
            label: name.to_string(),
            points: decimate(points, MAX_POINTS),
            color,
            dashed,
        });
        Ok(())
    }

    fn height(&self) -> u32 {
        PANEL_H.max(60 + LEGEND_ROW * self.series.len() as u32)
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

/// Tick labels on an axis spanning `span`: plain for ordinary magnitudes, scientific otherwise;
/// rounding noise (`-1.1e-16` for a zero tick) is zero.
fn tick(v: f64, span: f64) -> String {
    let a = v.abs();
    if a <= 1e-9 * span {
        "0".to_string()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}").replace(".0e", "e")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The recorded time span, so every figure of a run shares it (even one with nothing to draw).
fn x_range(t: &[f64]) -> Range<f64> {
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

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn draw_chart<X, Y>(
    mut chart: ChartContext<'_, SVGBackend<'_>, Cartesian2d<X, Y>>,
    panel: &Panel,
    (x_span, y_span): (f64, f64),
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| tick(*v, x_span))
        .y_label_formatter(&|v| tick(*v, y_span))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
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

/// A legend beside the axes: a line sample and the column name for each series.
fn draw_legend(area: &Area<'_>, panel: &Panel) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    for (k, s) in panel.series.iter().enumerate() {
        let y = 30 + LEGEND_ROW as i32 * k as i32;
        let style = s.color.stroke_width(2);
        if s.dashed {
            area.draw(&PathElement::new(vec![(8, y), (18, y)], style)).map_err(err)?;
            area.draw(&PathElement::new(vec![(24, y), (34, y)], style)).map_err(err)?;
        } else {
            area.draw(&PathElement::new(vec![(8, y), (34, y)], style)).map_err(err)?;
        }
        let font = ("sans-serif", 14).into_font().color(&BLACK).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ),
        );
        area.draw(&Text::new(s.label.clone(), (42, y), font)).map_err(err)?;
    }
    Ok(())
}

/// Write `panels`, stacked, under `title` into the SVG file `path`.
fn draw(path: &Path, title: &str, x: &Range<f64>, panels: &[Panel]) -> Result<(), String> {
    let longest =
        panels.iter().flat_map(|p| &p.series).map(|s| s.label.chars().count()).max().unwrap_or(0);
    let legend_w = (60 + 8 * longest as u32).clamp(140, 420);
    let height = TITLE_H + panels.iter().map(Panel::height).sum::<u32>();
    let in_file = |e: String| format!("{}: {e}", path.display());
    let root = SVGBackend::new(path, (PLOT_W + legend_w, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| in_file(e.to_string()))?;
    let (title_area, mut rest) = root.split_vertically(TITLE_H);
    title_area.titled(title, ("sans-serif", 20)).map_err(|e| in_file(e.to_string()))?;
    for panel in panels {
        let (area, below) = rest.split_vertically(panel.height());
        rest = below;
        let (plot, legend) = area.split_horizontally(PLOT_W);
        let mut builder = ChartBuilder::on(&plot);
        builder.margin(12).x_label_area_size(45).y_label_area_size(95);
        let y = y_range(panel);
        let spans = (x.end - x.start, if panel.log_y { 0.0 } else { y.end - y.start });
        if panel.log_y {
            let chart = builder
                .build_cartesian_2d(x.clone(), y.log_scale())
                .map_err(|e| in_file(e.to_string()))?;
            draw_chart(chart, panel, spans).map_err(in_file)?;
        } else {
            let chart = builder
                .build_cartesian_2d::<RangedCoordf64, RangedCoordf64>(x.clone().into(), y.into())
                .map_err(|e| in_file(e.to_string()))?;
            draw_chart(chart, panel, spans).map_err(in_file)?;
        }
        draw_legend(&legend, panel).map_err(in_file)?;
    }
    root.present().map_err(|e| in_file(e.to_string()))
}

/// A panel with the given columns, each in its own colour.
fn panel(
    table: &Table,
    y_label: &str,
    names: impl IntoIterator<Item = String>,
) -> Result<Panel, String> {
    let mut p = Panel::new(y_label);
    for name in names {
        p.add(table, &name)?;
    }
    Ok(p)
}

fn xyz(prefix: &str) -> Vec<String> {
    ["x", "y", "z"].iter().map(|a| format!("{prefix}_{a}")).collect()
}

/// One figure: file name, title, panels.
type Figure = (&'static str, String, Vec<Panel>);

/// Every figure of one run, all columns checked before any is drawn.
fn figures(table: &Table, prefix: &str) -> Result<Vec<Figure>, String> {
    let joints = table.joints()?;
    let fingers = table.fingers()?;
    let each_joint = |p: &str| joints.iter().map(|j| format!("{p}_{j}")).collect::<Vec<_>>();
    let each_finger = |p: &str| fingers.iter().map(|i| format!("{p}_{i}")).collect::<Vec<_>>();

    let mut attitude = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let mut p = Panel::new(&format!("r_{axis} = column {k} of R [-]"));
        for row in 0..3 {
            p.add_styled(table, &format!("R_{row}{k}"), COLORS[row], false)?;
        }
        for row in 0..3 {
            p.add_styled(table, &format!("Rd_{row}{k}"), COLORS[row], true)?;
        }
        attitude.push(p);
    }
    let mut error = Panel::new("attitude error [rad] (log)");
    error.log_y = true;
    error.add(table, "attitude_error")?;

    Ok(vec![
        (
            "fig6_attitude.svg",
            format!("{prefix}: Fig. 6, object frame R = (r_x, r_y, r_z) (solid) and R_d (dashed)"),
            attitude,
        ),
        (
            "fig7_dlambda_q.svg",
            format!("{prefix}: Fig. 7, Δλ_q (eq. 36)"),
            vec![panel(table, "Δλ_q [N·m (revolute), N (prismatic)]", each_joint("dlq"))?],
        ),
        (
            "fig8_dlambda_x_omega.svg",
            format!("{prefix}: Fig. 8, Δλ_x (eq. 37) and Δλ_ω (eq. 38)"),
            vec![panel(table, "Δλ_x [N]", xyz("dlx"))?, panel(table, "Δλ_ω [N·m]", xyz("dlw"))?],
        ),
        (
            "fig9_joint_velocities.svg",
            format!("{prefix}: Fig. 9, joint velocities"),
            vec![panel(table, "dq/dt [rad/s (revolute), m/s (prismatic)]", each_joint("qd"))?],
        ),
        (
            "fig10_object_velocities.svg",
            format!("{prefix}: Fig. 10, object velocities (world frame)"),
            vec![panel(table, "dx/dt [m/s]", xyz("xd"))?, panel(table, "ω [rad/s]", xyz("w"))?],
        ),
        (
            "energy.svg",
            format!("{prefix}: total energy and dissipation"),
            vec![
                panel(table, "E [J]", ["E".to_string()])?,
                panel(
                    table,
                    "power [W]",
                    ["diss_joint", "diss_twist", "diss_normal", "D"].map(String::from),
                )?,
            ],
        ),
        (
            "attitude_error.svg",
            format!("{prefix}: attitude error, angle of R R_dᵀ (zeros not drawn)"),
            vec![error],
        ),
        (
            "forces.svg",
            format!("{prefix}: fingertip normal forces and penetrations"),
            vec![
                panel(table, "f_i [N]", each_finger("f"))?,
                panel(table, "Δr_i [m]", each_finger("dr"))?,
            ],
        ),
    ])
}

/// Plot the run in `csv_path` into `out_dir` (created if needed); returns the SVG files written.
pub fn plot_run(
    csv_path: &Path,
    out_dir: &Path,
    title_prefix: &str,
) -> Result<Vec<PathBuf>, String> {
    let table = Table::read(csv_path)?;
    let figures = figures(&table, title_prefix)?;
    let x = x_range(table.col("t")?);
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut written = Vec::new();
    for (name, title, panels) in &figures {
        let path = out_dir.join(name);
        draw(&path, title, &x, panels)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    const JOINTS: [&str; 2] = ["arm_shoulder", "finger_1_j1"];

    /// Every column of docs/outputs.md, in its order, for 2 joints and 3 fingers.
    pub(crate) fn header() -> Vec<String> {
        let mut h = vec!["t".to_string()];
        h.extend(JOINTS.iter().map(|j| format!("q_{j}")));
        h.extend(JOINTS.iter().map(|j| format!("qd_{j}")));
        h.extend(xyz("x"));
        h.extend(xyz("xd"));
        for m in ["R", "Rd"] {
            for r in 0..3 {
                for c in 0..3 {
                    h.push(format!("{m}_{r}{c}"));
                }
            }
        }
        h.extend(xyz("w"));
        h.push("attitude_error".into());
        h.extend((1..=3).map(|i| format!("f_{i}")));
        for i in 1..=3 {
            h.push(format!("lambda_X_{i}"));
            h.push(format!("lambda_Z_{i}"));
        }
        h.extend((1..=3).map(|i| format!("dr_{i}")));
        h.extend(["E", "diss_joint", "diss_twist", "diss_normal", "D"].map(String::from));
        h.extend(JOINTS.iter().map(|j| format!("dlq_{j}")));
        h.extend(xyz("dlx"));
        h.extend(xyz("dlw"));
        h.extend(["dl_mismatch", "power_residual", "constraint_residual"].map(String::from));
        h
    }

    /// A rotation about z converging to the identity; other columns smooth and distinct.
    fn row(header: &[String], t: f64) -> String {
        let a = 0.5 * (-t).exp();
        let (s, c) = a.sin_cos();
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        header
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let v = match name.as_str() {
                    "t" => t,
                    "attitude_error" => {
                        if t == 0.5 {
                            0.0
                        } else {
                            a
                        }
                    }
                    n if n.starts_with("R_") || n.starts_with("Rd_") => {
                        let d: Vec<usize> =
                            n.bytes().rev().take(2).map(|b| (b - b'0') as usize).collect();
                        if n.starts_with("Rd_") {
                            (d[1] == d[0]) as u8 as f64
                        } else {
                            r[d[1]][d[0]]
                        }
                    }
                    _ => (k as f64 + 1.0) * (t * (1.0 + k as f64 * 0.1)).sin() * (-t).exp(),
                };
                format!("{v}")
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-figures-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    pub(crate) fn write_csv(dir: &Path, header: &[String], rows: usize) -> PathBuf {
        let mut text = header.join(",") + "\n";
        for i in 0..rows {
            text += &row(header, i as f64 * 0.01);
            text += "\n";
        }
        let path = dir.join("timeseries.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn plots_every_figure_with_its_series() {
        let dir = temp_dir("all");
        let csv = write_csv(&dir, &header(), 801);
        let out = dir.join("figures");
        let written = plot_run(&csv, &out, "synthetic").unwrap();
        let svg = |name: &str| {
            let path = out.join(name);
            assert!(written.contains(&path), "{name} not reported");
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(text.starts_with("<svg") && text.len() > 1000, "{name} is empty");
            assert!(text.contains("synthetic"), "{name} has no title");
            assert!(text.contains("t [s]"), "{name} has no time axis label");
            text
        };
        let expect = |name: &str, series: &[String]| {
            let text = svg(name);
            // The contents of every `<text …>…</text>` element.
            let labels: Vec<&str> = text
                .split("<text")
                .skip(1)
                .filter_map(|t| Some(t[t.find('>')? + 1..t.find("</text>")?].trim()))
                .collect();
            for s in series {
                assert!(labels.contains(&s.as_str()), "{name} lacks series {s}");
            }
        };
        let joints = |p: &str| JOINTS.iter().map(|j| format!("{p}_{j}")).collect::<Vec<_>>();
        let fingers = |p: &str| (1..=3).map(|i| format!("{p}_{i}")).collect::<Vec<_>>();
        let matrix: Vec<String> = ["R", "Rd"]
            .iter()
            .flat_map(|m| (0..9).map(move |k| format!("{m}_{}{}", k / 3, k % 3)))
            .collect();
        expect("fig6_attitude.svg", &matrix);
        expect("fig7_dlambda_q.svg", &joints("dlq"));
        expect("fig8_dlambda_x_omega.svg", &[xyz("dlx"), xyz("dlw")].concat());
        expect("fig9_joint_velocities.svg", &joints("qd"));
        expect("fig10_object_velocities.svg", &[xyz("xd"), xyz("w")].concat());
        expect(
            "energy.svg",
            &["E", "diss_joint", "diss_twist", "diss_normal", "D"].map(String::from),
        );
        expect("attitude_error.svg", &["attitude_error".to_string()]);
        expect("forces.svg", &[fingers("f"), fingers("dr")].concat());
        assert_eq!(written.len(), 8);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_column_is_one_line_naming_file_and_column() {
        for missing in ["Rd_12", "dlq_finger_1_j1", "dr_2", "diss_twist"] {
            let dir = temp_dir(&format!("missing-{missing}"));
            let header: Vec<String> = header().into_iter().filter(|h| h != missing).collect();
            let csv = write_csv(&dir, &header, 5);
            let err = plot_run(&csv, &dir.join("figures"), "x").unwrap_err();
            assert_eq!(err, format!("{}: missing column `{missing}`", csv.display()));
            assert!(!err.contains('\n'));
            assert!(!dir.join("figures").exists(), "nothing is drawn when a column is missing");
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    #[test]
    fn constant_and_non_finite_values_still_plot() {
        let dir = temp_dir("degenerate");
        let header = header();
        let row = |t: &str, v: &str| {
            std::iter::once(t)
                .chain(std::iter::repeat_n(v, header.len() - 1))
                .collect::<Vec<_>>()
                .join(",")
        };
        let text = [
            header.join(","),
            row("0", "0"),
            row("0.1", "NaN"),
            row("0.2", "inf"),
            row("0.3", "0"),
        ]
        .join("\n");
        let csv = dir.join("timeseries.csv");
        std::fs::write(&csv, text + "\n").unwrap();
        assert_eq!(plot_run(&csv, &dir.join("figures"), "flat").unwrap().len(), 8);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_number_and_empty_file_are_one_line_errors() {
        let dir = temp_dir("bad");
        let csv = dir.join("timeseries.csv");
        std::fs::write(&csv, "t,q_a\n0,1\n0.1,oops\n").unwrap();
        let err = Table::read(&csv).err().unwrap();
        assert!(err.contains("line 3") && err.contains("`q_a`") && !err.contains('\n'), "{err}");
        std::fs::write(&csv, "t,q_a\n").unwrap();
        assert_eq!(Table::read(&csv).err().unwrap(), format!("{}: no data rows", csv.display()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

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

    #[test]
    fn long_csv_gives_small_svgs() {
        let dir = temp_dir("long");
        let csv = write_csv(&dir, &header(), 30_000);
        let written = plot_run(&csv, &dir.join("figures"), "long").unwrap();
        for path in written {
            let size = std::fs::metadata(&path).unwrap().len();
            assert!(size < 2_000_000, "{}: {size} bytes", path.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0, 1.0), "0");
        assert_eq!(tick(-1.1e-16, 1.6), "0");
        assert_eq!(tick(0.25, 1.0), "0.25");
        assert_eq!(tick(2.0, 1.0), "2");
        assert_eq!(tick(1e-6, 1e-5), "1e-6");
        assert_eq!(tick(2.5e-6, 0.0), "2.5e-6");
        assert_eq!(tick(-12345.0, 1e5), "-1.2e4");
    }
}
