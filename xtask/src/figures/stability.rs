//! Stability figures for the report: the outcome of every run of a two-parameter
//! `softgrasp sweep` as a map, with curves over it (a critical gain from a linearization);
//! and the spectral abscissa of the linearized closed loop as a heat map with its zero
//! contour.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;
use softgrasp_scenario::column_label;

use super::canvas;
use super::legend::{Entry, Key};
use super::lines::COLORS;
use super::map::{Curve, Grid, MapFigure};
use super::table::Table;
use super::ticks;

/// Columns of `sweep.csv` (`softgrasp_scenario::Sweep::header`) around its parameters.
const RUN: &str = "run";
const OUTCOME: &str = "outcome";
const FINAL_ERROR: &str = "final_error";

/// Columns of a spectral-abscissa CSV: `K_o` and the factor on `control.joint_damping`.
const GAIN: &str = "attitude_gain";
const DAMPING: &str = "damping_scale";
const ABSCISSA: &str = "spectral_abscissa";

/// How a run ended, as the map colours it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Converged,
    Slow,
    Diverged,
    Fault,
    Invalid,
}

impl Class {
    const ALL: [Self; 5] =
        [Self::Converged, Self::Slow, Self::Diverged, Self::Fault, Self::Invalid];

    /// The class of an `outcome` cell: `converged`, `slow`, `diverged`, `fault:<Kind>`,
    /// `invalid`.
    fn of(outcome: &str) -> Option<Self> {
        match outcome {
            "converged" => Some(Self::Converged),
            "slow" => Some(Self::Slow),
            "diverged" => Some(Self::Diverged),
            "invalid" => Some(Self::Invalid),
            o if o.starts_with("fault:") => Some(Self::Fault),
            _ => None,
        }
    }

    fn color(self) -> RGBColor {
        match self {
            Self::Converged => RGBColor(44, 160, 44),
            Self::Slow => RGBColor(240, 180, 30),
            Self::Diverged => RGBColor(214, 39, 40),
            Self::Fault => RGBColor(118, 73, 168),
            Self::Invalid => RGBColor(150, 150, 150),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::Slow => "slow",
            Self::Diverged => "diverged",
            Self::Fault => "fault",
            Self::Invalid => "invalid",
        }
    }
}

/// `c` blended towards white by `t` in [0, 1].
fn lighter(c: RGBColor, t: f64) -> RGBColor {
    let mix = |v: u8| (f64::from(v) + (255.0 - f64::from(v)) * t.clamp(0.0, 1.0)).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// Column `name`, every value positive (it goes on a log axis).
fn positive<'a>(table: &'a Table, name: &str) -> Result<&'a [f64], String> {
    let v = table.col(name)?;
    match v.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        Some(k) => Err(table.error(format_args!(
            "column `{name}`, row {}: {} is not a positive number (log axis)",
            k + 1,
            v[k]
        ))),
        None => Ok(v),
    }
}

/// The two parameter columns of a sweep CSV: those between `run` and `outcome`.
fn parameters(table: &Table) -> Result<[&str; 2], String> {
    let names = table.names();
    if names.first().map(String::as_str) != Some(RUN) {
        return Err(table.error(format_args!("not a sweep CSV: the first column is not `{RUN}`")));
    }
    let Some(end) = names.iter().position(|n| n == OUTCOME) else {
        return Err(table.error(format_args!("missing column `{OUTCOME}`")));
    };
    match &names[1..end] {
        [x, y] => Ok([x, y]),
        fields => Err(table.error(format_args!(
            "a stability map needs two parameter columns between `{RUN}` and `{OUTCOME}`, found {}",
            fields.len()
        ))),
    }
}

/// Cells when the points are a grid, else markers; point k coloured `colors[k]`.
fn place(figure: &mut MapFigure, x: &[f64], y: &[f64], colors: &[RGBColor]) {
    match Grid::of(x, y) {
        Some(grid) => figure.cells = (0..x.len()).map(|k| (grid.rect(k), colors[k])).collect(),
        None => {
            figure.points =
                x.iter().zip(y).map(|(a, b)| (*a, *b)).zip(colors.iter().copied()).collect()
        }
    }
}

/// The map of `sweep_csv` (a `softgrasp sweep` over two parameters, both positive): x the
/// first parameter, y the second, log-log; one colour per outcome class, lighter for a
/// larger final error; `curves` (name, points `(x, y)`) drawn over it as lines with markers,
/// broken where a point is not finite and positive. Writes `stability_map.{svg,png}` into
/// `out_dir`; returns their paths.
pub fn plot_stability_map(
    sweep_csv: &Path,
    curves: &[(String, Vec<(f64, f64)>)],
    out_dir: &Path,
    title: &str,
) -> Result<Vec<PathBuf>, String> {
    let table = Table::read(sweep_csv, &[OUTCOME])?;
    let [fx, fy] = parameters(&table)?;
    let (x, y) = (positive(&table, fx)?, positive(&table, fy)?);
    let outcomes = table.text(OUTCOME)?;
    let final_error = table.col(FINAL_ERROR)?;
    let classes: Vec<Class> = outcomes
        .iter()
        .enumerate()
        .map(|(k, o)| {
            Class::of(o)
                .ok_or_else(|| table.error(format_args!("row {}: unknown outcome `{o}`", k + 1)))
        })
        .collect::<Result<_, _>>()?;

    // Shade within each class: lighter for a larger final error (log scale).
    let log_error = |e: f64| (e.is_finite() && e > 0.0).then(|| e.log10());
    let spans = Class::ALL.map(|class| {
        let logs = classes.iter().zip(final_error).filter(|(c, _)| **c == class);
        let (lo, hi) = logs
            .filter_map(|(_, e)| log_error(*e))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        (hi > lo).then_some((lo, hi))
    });
    let colors: Vec<RGBColor> = classes
        .iter()
        .zip(final_error)
        .map(|(c, e)| {
            let t = match (spans[*c as usize], log_error(*e)) {
                (Some((lo, hi)), Some(v)) => 0.55 * (v - lo) / (hi - lo),
                _ => 0.0,
            };
            lighter(c.color(), t)
        })
        .collect();

    let mut legend = Vec::new();
    for class in Class::ALL {
        let n = classes.iter().filter(|c| **c == class).count();
        if n == 0 {
            continue;
        }
        let mut label = format!("{} ({n})", class.name());
        if class == Class::Fault {
            let mut kinds: Vec<&str> =
                outcomes.iter().filter_map(|o| o.strip_prefix("fault:")).collect();
            kinds.sort_unstable();
            kinds.dedup();
            label = format!("fault: {} ({n})", kinds.join(", "));
        }
        if let Some((lo, hi)) = spans[class as usize] {
            let e = |v: f64| ticks::scientific(10f64.powf(v));
            label += &format!(", final error {} … {} rad", e(lo), e(hi));
        }
        legend.push(Entry::new(Key::Cell(class.color()), label));
    }
    if spans.iter().any(Option::is_some) {
        legend.push(Entry::new(Key::None, "lighter: larger final error"));
    }
    let mut drawn = Vec::new();
    for (k, (name, points)) in curves.iter().enumerate() {
        let color = [RGBColor(0, 0, 0), COLORS[0], COLORS[9], COLORS[6]][k % 4];
        legend.push(Entry::new(Key::Marker(color), name.clone()));
        let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite() && p.0 > 0.0 && p.1 > 0.0;
        for piece in points.split(|p| !ok(p)).filter(|p| !p.is_empty()) {
            drawn.push(Curve { points: piece.to_vec(), color, markers: true });
        }
    }
    let mut figure = MapFigure {
        title: format!("{title}: outcome of each run"),
        x_label: column_label(fx),
        y_label: column_label(fy),
        cells: Vec::new(),
        points: Vec::new(),
        curves: drawn,
        legend,
    };
    place(&mut figure, x, y, &colors);
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    canvas::save(&figure, out_dir, "stability_map")
}

/// The heat map of `csv` (`attitude_gain,damping_scale,spectral_abscissa`, gains and scales
/// positive) on log-log axes: blue where the linearized loop is stable (negative abscissa),
/// red where it is not, the deeper the larger `|σ|`; the zero contour (the edges between cells
/// of opposite sign) in black. Writes `spectral_abscissa.{svg,png}` into `out_dir`.
pub fn plot_spectral_abscissa(csv: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let table = Table::read(csv, &[])?;
    let (x, y) = (positive(&table, GAIN)?, positive(&table, DAMPING)?);
    let sigma = table.col(ABSCISSA)?;
    let (neg, pos) = sigma
        .iter()
        .filter(|s| s.is_finite())
        .fold((0.0_f64, 0.0_f64), |(n, p), &s| (n.max(-s), p.max(s)));
    let color = |s: f64| {
        let (base, max) =
            if s < 0.0 { (RGBColor(33, 102, 172), neg) } else { (RGBColor(178, 24, 43), pos) };
        if !s.is_finite() {
            RGBColor(150, 150, 150)
        } else if max == 0.0 {
            RGBColor(255, 255, 255)
        } else {
            lighter(base, 1.0 - s.abs() / max)
        }
    };
    let mut legend = Vec::new();
    for (max, sign) in [(pos, 1.0), (neg, -1.0)] {
        if max > 0.0 {
            for f in [1.0, 0.5, 0.1] {
                let s = sign * f * max;
                legend.push(Entry::new(
                    Key::Cell(color(s)),
                    format!("σ = {}", ticks::linear(s, &(0.0..max))),
                ));
            }
        }
    }
    if sigma.iter().any(|s| !s.is_finite()) {
        legend.push(Entry::new(Key::Cell(color(f64::NAN)), "no value"));
    }
    let mut figure = MapFigure {
        title: format!(
            "{}: spectral abscissa σ [1/s] of the linearized closed loop",
            csv.file_name()
                .map_or_else(|| csv.display().to_string(), |n| n.to_string_lossy().into())
        ),
        x_label: column_label("control.attitude_gain"),
        y_label: column_label("control.joint_damping (×)"),
        cells: Vec::new(),
        points: Vec::new(),
        curves: Vec::new(),
        legend,
    };
    let colors: Vec<RGBColor> = sigma.iter().map(|s| color(*s)).collect();
    place(&mut figure, x, y, &colors);
    if let Some(grid) = Grid::of(x, y) {
        figure.curves = zero_contour(&grid, sigma);
        if !figure.curves.is_empty() {
            figure
                .legend
                .push(Entry::new(Key::Line { color: RGBColor(0, 0, 0), dashed: false }, "σ = 0"));
        }
    }
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    canvas::save(&figure, out_dir, "spectral_abscissa")
}

/// The edges between neighbouring cells where `sigma` changes sign: the zero contour at the
/// grid's resolution.
fn zero_contour(grid: &Grid, sigma: &[f64]) -> Vec<Curve> {
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    let mut at = vec![f64::NAN; nx * ny];
    for (k, &(i, j)) in grid.cell.iter().enumerate() {
        at[i * ny + j] = sigma[k];
    }
    let sign_change = |a: f64, b: f64| a.is_finite() && b.is_finite() && (a < 0.0) != (b < 0.0);
    let mut edges = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let [(x0, y0), (x1, y1)] = grid.rect_at((i, j));
            if i + 1 < nx && sign_change(at[i * ny + j], at[(i + 1) * ny + j]) {
                edges.push(vec![(x1, y0), (x1, y1)]);
            }
            if j + 1 < ny && sign_change(at[i * ny + j], at[i * ny + j + 1]) {
                edges.push(vec![(x0, y1), (x1, y1)]);
            }
        }
    }
    edges
        .into_iter()
        .map(|points| Curve { points, color: RGBColor(0, 0, 0), markers: false })
        .collect()
}

#[cfg(test)]
mod tests {
    use softgrasp_scenario::Outcome;

    use super::*;
    use crate::figures::run::tests::{check_pair, svg_texts, temp_dir};

    #[test]
    fn every_outcome_label_has_its_class() {
        let cases = [
            (Outcome::Converged, Class::Converged),
            (Outcome::Slow, Class::Slow),
            (Outcome::Diverged, Class::Diverged),
            (Outcome::Fault("ContactLost".into()), Class::Fault),
            (Outcome::Invalid("bad gain".into()), Class::Invalid),
        ];
        for (outcome, class) in cases {
            assert_eq!(Class::of(&outcome.label()), Some(class), "{outcome:?}");
        }
        assert_eq!(Class::of("exploded"), None);
        let colors: std::collections::BTreeSet<_> =
            Class::ALL.iter().map(|c| (c.color().0, c.color().1, c.color().2)).collect();
        assert_eq!(colors.len(), Class::ALL.len(), "one colour per class");
    }

    const HEADER: &str = "run,control.attitude_gain,control.joint_damping (×),outcome,initial_error,\
                          final_error,time_to_tolerance,max_energy_increase,initial_energy,\
                          final_energy,simulated_time";

    /// A 5 x 4 log grid: converged above a diagonal, slow and diverged below, a fault and an
    /// invalid run.
    fn sweep_csv(dir: &Path) -> PathBuf {
        let mut text = HEADER.to_string() + "\n";
        let mut run = 0;
        for i in 0..5 {
            for j in 0..4 {
                let (k, d) = (0.002 * 4f64.powi(i), 0.5 * 3f64.powi(j));
                let (outcome, error) = match (i, j) {
                    (4, 3) => ("fault:ContactLost".to_string(), f64::NAN),
                    (0, 0) => ("invalid".to_string(), f64::NAN),
                    _ if i >= j => ("converged".to_string(), 1e-3 * 10f64.powi(-(i - j))),
                    _ if j == i + 1 => ("slow".to_string(), 0.05),
                    _ => ("diverged".to_string(), 0.4),
                };
                text += &format!("{run},{k},{d},{outcome},0.3,{error},NaN,0,1,1,20\n");
                run += 1;
            }
        }
        let path = dir.join("sweep.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn stability_map_has_a_cell_per_run_a_legend_and_the_curves() {
        let dir = temp_dir("stability");
        let csv = sweep_csv(&dir);
        let out = dir.join("figures");
        let critical: Vec<(f64, f64)> =
            vec![(0.004, 0.4), (0.02, 1.5), (f64::NAN, 3.0), (0.1, 5.0), (0.6, 15.0)];
        let curves = [("K_o* (linearization)".to_string(), critical)];
        let written = plot_stability_map(&csv, &curves, &out, "paper_map").unwrap();
        assert_eq!(written, [out.join("stability_map.svg"), out.join("stability_map.png")]);
        let svg = check_pair(&written[0], "paper_map");
        let texts = svg_texts(&svg);
        for label in [
            "converged (12), final error 1e-7 … 1e-3 rad",
            "slow (3)",
            "diverged (3)",
            "fault: ContactLost (1)",
            "invalid (1)",
            "K_o* (linearization)",
            // The axes in physical terms, the damping as the factor it is.
            "attitude gain K_o [N·m]",
            "joint damping C (× base)",
        ] {
            assert!(texts.iter().any(|t| t == label), "no {label:?} in {texts:?}");
        }
        assert!(texts.iter().any(|t| t == "lighter: larger final error"), "{texts:?}");
        // 20 cells and 5 legend swatches (twice: fill and frame), beside the frame and mesh.
        assert!(svg.matches("<rect").count() >= 20 + 10, "{}", svg.matches("<rect").count());
        // The curve breaks at its NaN point: two lines, a marker at each of the 4 other points,
        // one in the legend.
        assert_eq!(svg.matches("<circle").count(), 5);
        let bare = plot_stability_map(&csv, &[], &dir.join("bare"), "paper_map").unwrap();
        let bare = std::fs::read_to_string(&bare[0]).unwrap();
        let lines = |s: &str| s.matches("<polyline").count();
        assert_eq!(lines(&svg), lines(&bare) + 2 + 1, "two pieces and the legend's sample");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_random_sample_is_drawn_as_points() {
        let dir = temp_dir("sample");
        let csv = dir.join("sweep.csv");
        let rows =
            ["0,0.01,1,converged,0.3,1e-4", "1,0.2,3,diverged,0.3,0.5", "2,0.05,7,slow,0.3,0.1"];
        let text = rows.iter().fold(HEADER.to_string() + "\n", |t, r| t + r + ",NaN,0,1,1,20\n");
        std::fs::write(&csv, text).unwrap();
        let written = plot_stability_map(&csv, &[], &dir, "sample").unwrap();
        let svg = check_pair(&written[0], "sample");
        assert!(svg.matches("<circle").count() >= 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_sweep_files_are_one_line_errors() {
        let dir = temp_dir("bad-sweep");
        let csv = dir.join("sweep.csv");
        let cases = [
            (
                "run,a,outcome,initial_error,final_error\n0,1,converged,1,1\n",
                "a stability map needs two parameter columns between `run` and `outcome`, found 1",
            ),
            (
                "x,a,b,outcome,final_error\n0,1,1,converged,1\n",
                "not a sweep CSV: the first column is not `run`",
            ),
            ("run,a,b,final_error\n0,1,1,1\n", "missing column `outcome`"),
            (
                "run,a,b,outcome,final_error\n0,1,1,exploded,1\n",
                "row 1: unknown outcome `exploded`",
            ),
            (
                "run,a,b,outcome,final_error\n0,1,1,converged,1\n1,1,0,slow,1\n",
                "column `b`, row 2: 0 is not a positive number (log axis)",
            ),
            ("run,a,b,outcome\n0,1,1,converged\n", "missing column `final_error`"),
        ];
        for (text, reason) in cases {
            std::fs::write(&csv, text).unwrap();
            let err = plot_stability_map(&csv, &[], &dir, "x").unwrap_err();
            assert_eq!(err, format!("{}: {reason}", csv.display()));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn spectral_abscissa_heat_map_with_its_zero_contour() {
        let dir = temp_dir("spectral");
        let csv = dir.join("abscissa.csv");
        let mut text = format!("{GAIN},{DAMPING},{ABSCISSA}\n");
        for i in 0..6 {
            for j in 0..5 {
                let (k, d) = (0.002 * 3f64.powi(i), 0.5 * 2.5f64.powi(j));
                // Unstable for large gains at low damping.
                text += &format!("{k},{d},{}\n", (k / 0.05).ln() - (d / 2.0).ln());
            }
        }
        std::fs::write(&csv, text).unwrap();
        let written = plot_spectral_abscissa(&csv, &dir.join("figures")).unwrap();
        assert_eq!(written[0], dir.join("figures/spectral_abscissa.svg"));
        let svg = check_pair(&written[0], "spectral abscissa");
        let texts = svg_texts(&svg);
        assert!(texts.iter().any(|t| t == "σ = 0"), "{texts:?}");
        assert!(texts.iter().any(|t| t.starts_with("σ = -")), "{texts:?}");
        for axis in ["attitude gain K_o [N·m]", "joint damping C (× base)"] {
            assert!(texts.iter().any(|t| t == axis), "no {axis:?} in {texts:?}");
        }
        // The contour: black segments.
        assert!(svg.matches("stroke=\"#000000\"").count() >= 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
