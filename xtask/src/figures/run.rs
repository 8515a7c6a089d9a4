//! The figures of one run's `timeseries.csv` (`docs/outputs.md`): the paper's Figs. 6–10, the
//! energy balance, the attitude error and the fingertip forces. Columns are found through the
//! record's column table (`softgrasp_record::COLUMNS`, with the paper's law's own columns);
//! a figure whose optional columns the controller does not write (no desired attitude, not
//! the paper's law) is left out.

use std::ops::Range;
use std::path::{Path, PathBuf};

use softgrasp_control::{DELTA_LAMBDA_Q, DELTA_LAMBDA_W, DELTA_LAMBDA_X};
use softgrasp_record::{
    ANGULAR_VELOCITY, ATTITUDE, ATTITUDE_ERROR, ColumnGroup, DESIRED_ATTITUDE, ENERGY, FORCE,
    JOINT_DISSIPATION, JOINT_POSITION, JOINT_VELOCITY, NORMAL_DISSIPATION, OBJECT_VELOCITY,
    OTHER_POWER, PENETRATION, Presence, TIME, TWIST_DISSIPATION,
};

use super::canvas;
use super::limbs::{self, Limb};
use super::lines::{COLORS, LineFigure, Panel, x_range};
use super::table::Table;

/// Height of one limb's panel in Figs. 7 and 9.
const LIMB_PANEL_H: u32 = 240;

/// One run's table with its joints and fingers.
struct Run<'a> {
    table: &'a Table,
    t: &'a [f64],
    joints: Vec<&'a str>,
    fingers: usize,
}

impl<'a> Run<'a> {
    fn new(table: &'a Table) -> Result<Self, String> {
        let joints: Vec<&str> =
            table.names().iter().filter_map(|n| n.strip_prefix(JOINT_POSITION.key)).collect();
        if joints.is_empty() {
            return Err(table.error(format_args!("no `{}<joint>` columns", JOINT_POSITION.key)));
        }
        let fingers = table
            .names()
            .iter()
            .filter_map(|n| n.strip_prefix(FORCE.key)?.parse::<usize>().ok())
            .max()
            .ok_or_else(|| table.error(format_args!("no `{}<i>` columns", FORCE.key)))?;
        Ok(Self { table, t: table.col(TIME.key)?, joints, fingers })
    }

    /// Whether `group` is in the file: an optional group is absent when none of its columns
    /// is; otherwise a missing column is an error naming it.
    fn has(&self, group: &ColumnGroup) -> Result<bool, String> {
        let names = group.names(&self.joints, self.fingers);
        if group.presence != Presence::Always && !names.iter().any(|n| self.table.has(n)) {
            return Ok(false);
        }
        match names.iter().find(|n| !self.table.has(n)) {
            Some(n) => Err(self.table.error(format_args!("missing column `{n}`"))),
            None => Ok(true),
        }
    }

    /// A panel of `group`'s columns for these parts (joint names, axes, finger numbers).
    fn panel<S: AsRef<str>>(
        &self,
        y_label: String,
        group: &ColumnGroup,
        parts: &[S],
    ) -> Result<Panel, String> {
        let mut p = Panel::new(y_label);
        for part in parts.iter().map(AsRef::as_ref) {
            // Looked up by the column's name, drawn with its label in physical terms.
            p.add(&group.label(part), self.t, self.table.col(&group.name(part))?);
        }
        Ok(p)
    }

    /// One panel per limb of `group` (a per-joint group).
    fn limb_panels(
        &self,
        y_label: &str,
        group: &ColumnGroup,
        limbs: &[Limb<'_>],
    ) -> Result<Vec<Panel>, String> {
        limbs
            .iter()
            .map(|(limb, joints)| {
                let mut p = self.panel(y_label.to_string(), group, joints)?;
                p.caption = Some(limb.clone());
                p.height = LIMB_PANEL_H;
                Ok(p)
            })
            .collect()
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

/// Every figure of the run that its columns allow, each checked before any is drawn: file
/// name (without extension) and figure.
fn figures(
    run: &Run<'_>,
    prefix: &str,
    limbs: &[Limb<'_>],
) -> Result<Vec<(&'static str, LineFigure)>, String> {
    let x: Range<f64> = x_range(run.t);
    let figure = |name, title: &str, panels| {
        (
            name,
            LineFigure {
                title: format!("{prefix}: {title}"),
                x: x.clone(),
                x_label: TIME.title(),
                panels,
            },
        )
    };
    let mut out = Vec::new();

    if run.has(&ATTITUDE)? && run.has(&DESIRED_ATTITUDE)? {
        let mut panels = Vec::new();
        for (k, axis) in XYZ.iter().enumerate() {
            let mut p = Panel::new(format!("r_{axis} = column {k} of R"));
            for (group, dashed) in [(&ATTITUDE, false), (&DESIRED_ATTITUDE, true)] {
                for row in 0..3 {
                    let entry = format!("{row}{k}");
                    let y = run.table.col(&group.name(&entry))?;
                    p.add_styled(&group.label(&entry), run.t, y, COLORS[row], dashed);
                }
            }
            panels.push(p);
        }
        out.push(figure(
            "fig6_attitude",
            "Fig. 6, object frame R = (r_x, r_y, r_z) (solid) and R_d (dashed)",
            panels,
        ));
    }
    if run.has(&DELTA_LAMBDA_Q)? {
        out.push(figure(
            "fig7_delta_lambda_q",
            "Fig. 7, Δλ_q (eq. 36), one panel per limb",
            run.limb_panels(&DELTA_LAMBDA_Q.title(), &DELTA_LAMBDA_Q, limbs)?,
        ));
    }
    if run.has(&DELTA_LAMBDA_X)? && run.has(&DELTA_LAMBDA_W)? {
        out.push(figure(
            "fig8_delta_lambda_x_w",
            "Fig. 8, Δλ_x (eq. 37) and Δλ_ω (eq. 38)",
            vec![
                run.panel(DELTA_LAMBDA_X.title(), &DELTA_LAMBDA_X, &XYZ)?,
                run.panel(DELTA_LAMBDA_W.title(), &DELTA_LAMBDA_W, &XYZ)?,
            ],
        ));
    }
    out.push(figure(
        "fig9_joint_velocities",
        "Fig. 9, joint velocities, one panel per limb",
        run.limb_panels(&JOINT_VELOCITY.title(), &JOINT_VELOCITY, limbs)?,
    ));
    out.push(figure(
        "fig10_object_velocities",
        "Fig. 10, object velocities (world frame)",
        vec![
            run.panel(OBJECT_VELOCITY.title(), &OBJECT_VELOCITY, &XYZ)?,
            run.panel(ANGULAR_VELOCITY.title(), &ANGULAR_VELOCITY, &XYZ)?,
        ],
    ));
    let mut power = Panel::new("power [W]");
    for group in [&JOINT_DISSIPATION, &TWIST_DISSIPATION, &NORMAL_DISSIPATION, &OTHER_POWER] {
        power.add(group.symbol, run.t, run.table.col(group.key)?);
    }
    out.push(figure(
        "energy",
        "total energy and dissipation",
        vec![run.panel(ENERGY.title(), &ENERGY, &[""])?, power],
    ));
    if run.has(&ATTITUDE_ERROR)? {
        let mut error = Panel::new(format!("{} (log)", ATTITUDE_ERROR.title()));
        error.log_y = true;
        error.add(ATTITUDE_ERROR.symbol, run.t, run.table.col(ATTITUDE_ERROR.key)?);
        out.push(figure(
            "attitude_error",
            "attitude error, angle of R R_dᵀ (zeros not drawn)",
            vec![error],
        ));
    }
    let fingers: Vec<String> = (1..=run.fingers).map(|i| i.to_string()).collect();
    out.push(figure(
        "forces",
        "fingertip normal forces and penetrations",
        vec![
            run.panel(FORCE.title(), &FORCE, &fingers)?,
            run.panel(PENETRATION.title(), &PENETRATION, &fingers)?,
        ],
    ));
    Ok(out)
}

/// Plot the run in `csv_path` into `out_dir` (created if needed), each figure as SVG and PNG;
/// returns the files written. `limbs` (limb name → its joint names, in model order) lays out
/// Figs. 7 and 9, one panel per limb; empty, the joint names' prefixes do.
pub fn plot_run(
    csv_path: &Path,
    out_dir: &Path,
    title_prefix: &str,
    limbs: &[(String, Vec<String>)],
) -> Result<Vec<PathBuf>, String> {
    let table = Table::read(csv_path, &[])?;
    let run = Run::new(&table)?;
    let limbs = limbs::group(&run.joints, limbs).map_err(|e| table.error(e))?;
    let figures = figures(&run, title_prefix, &limbs)?;
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut written = Vec::new();
    for (name, figure) in &figures {
        written.extend(canvas::save(figure, out_dir, name)?);
    }
    Ok(written)
}

#[cfg(test)]
pub(crate) mod tests {
    use softgrasp_control::PAPER_COLUMNS;
    use softgrasp_record::record_groups;

    use super::*;
    use crate::figures::font;

    const JOINTS: [&str; 3] = ["arm_shoulder", "arm_elbow", "finger_1_j1"];
    const FINGERS: usize = 3;

    /// Every column the record writes, in its order, for these joints and fingers.
    pub(crate) fn header() -> Vec<String> {
        record_groups(PAPER_COLUMNS).flat_map(|g| g.names(&JOINTS, FINGERS)).collect()
    }

    /// A rotation about z converging to the identity, an attitude error spanning sixteen
    /// decades; other columns smooth and distinct.
    fn row(header: &[String], t: f64) -> String {
        let a = 0.5 * (-t).exp();
        let (s, c) = a.sin_cos();
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let entry = |n: &str| -> Option<(usize, usize)> {
            let d = n.as_bytes();
            Some(((d.get(d.len().checked_sub(2)?)? - b'0').into(), (d[d.len() - 1] - b'0').into()))
        };
        header
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let v = if name == TIME.key {
                    t
                } else if name == ATTITUDE_ERROR.key {
                    if t == 0.5 { 0.0 } else { 0.5 * (-37.0 * t).exp() }
                } else if name.starts_with(DESIRED_ATTITUDE.key) {
                    entry(name).map_or(0.0, |(i, j)| f64::from(u8::from(i == j)))
                } else if name.starts_with(ATTITUDE.key) {
                    entry(name).map_or(0.0, |(i, j)| r[i][j])
                } else {
                    (k as f64 + 1.0) * (t * (1.0 + k as f64 * 0.1)).sin() * (-t).exp()
                };
                v.to_string()
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    pub(crate) fn temp_dir(tag: &str) -> PathBuf {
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

    const ALL: [&str; 8] = [
        "fig6_attitude",
        "fig7_delta_lambda_q",
        "fig8_delta_lambda_x_w",
        "fig9_joint_velocities",
        "fig10_object_velocities",
        "energy",
        "attitude_error",
        "forces",
    ];

    /// The files of these figures, SVG then PNG for each.
    fn files(out: &Path, names: &[&str]) -> Vec<PathBuf> {
        names.iter().flat_map(|n| ["svg", "png"].map(|e| out.join(format!("{n}.{e}")))).collect()
    }

    /// The contents of every `<text …>…</text>` element.
    pub(crate) fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| Some(t[t.find('>')? + 1..t.find("</text>")?].trim().to_string()))
            .collect()
    }

    /// Width and height of an SVG's root element.
    pub(crate) fn svg_size(svg: &str) -> (u32, u32) {
        let attr = |name: &str| -> u32 {
            let start = svg.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            svg[start..start + svg[start..].find('"').unwrap()].parse().unwrap()
        };
        (attr("width"), attr("height"))
    }

    /// Decodes a PNG: its size and the share of pixels that are not white.
    pub(crate) fn png_info(path: &Path) -> ((u32, u32), f64) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let bytes = &buf[..info.buffer_size()];
        let channels = info.color_type.samples();
        let inked = bytes.chunks(channels).filter(|p| p[..3].iter().any(|&c| c < 250)).count();
        ((info.width, info.height), inked as f64 / (bytes.len() / channels) as f64)
    }

    /// An SVG has `title`, every character of its texts in the embedded font (no boxes in the
    /// PNG), and a PNG twin of its size with something drawn; returns the SVG.
    pub(crate) fn check_pair(svg_path: &Path, title: &str) -> String {
        use ab_glyph::Font;
        let text = std::fs::read_to_string(svg_path).unwrap();
        let name = svg_path.display();
        assert!(text.starts_with("<svg") && text.len() > 1000, "{name} is empty");
        let texts = svg_texts(&text);
        assert!(texts.iter().any(|t| t.contains(title)), "{name} has no title");
        let font = ab_glyph::FontRef::try_from_slice(font::TTF).unwrap();
        for c in texts.iter().flat_map(|t| t.chars()).filter(|c| !c.is_whitespace()) {
            assert_ne!(font.glyph_id(c).0, 0, "{name}: no glyph for {c:?}");
        }
        let png = svg_path.with_extension("png");
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{} is not a PNG", png.display());
        let (size, inked) = png_info(&png);
        assert_eq!(size, svg_size(&text), "{} and its SVG differ in size", png.display());
        assert!(inked > 0.01 && inked < 0.95, "{}: {inked} of the pixels drawn", png.display());
        text
    }

    #[test]
    fn plots_every_figure_with_its_series_as_svg_and_png() {
        let dir = temp_dir("all");
        let csv = write_csv(&dir, &header(), 801);
        let out = dir.join("figures");
        let written = plot_run(&csv, &out, "synthetic", &[]).unwrap();
        assert_eq!(written, files(&out, &ALL));
        let expect = |name: &str, series: &[String]| {
            let text = check_pair(&out.join(format!("{name}.svg")), "synthetic");
            let labels = svg_texts(&text);
            assert!(labels.iter().any(|l| l == "t [s]"), "{name} has no time axis label");
            for s in series {
                assert!(labels.contains(s), "{name} lacks {s}");
            }
        };
        // Each series by its label in physical terms.
        let names = |g: &ColumnGroup| -> Vec<String> {
            let names = g.names(&JOINTS, FINGERS);
            names.iter().map(|n| g.label(&n[g.key.len()..])).collect()
        };
        let limbs = ["arm", "finger_1"].map(String::from);
        expect("fig6_attitude", &[names(&ATTITUDE), names(&DESIRED_ATTITUDE)].concat());
        expect("fig7_delta_lambda_q", &[names(&DELTA_LAMBDA_Q), limbs.to_vec()].concat());
        expect("fig8_delta_lambda_x_w", &[names(&DELTA_LAMBDA_X), names(&DELTA_LAMBDA_W)].concat());
        expect("fig9_joint_velocities", &[names(&JOINT_VELOCITY), limbs.to_vec()].concat());
        expect(
            "fig10_object_velocities",
            &[names(&OBJECT_VELOCITY), names(&ANGULAR_VELOCITY)].concat(),
        );
        let power = [ENERGY, JOINT_DISSIPATION, TWIST_DISSIPATION, NORMAL_DISSIPATION, OTHER_POWER];
        expect("energy", &power.iter().map(|g| g.symbol.to_string()).collect::<Vec<_>>());
        expect("attitude_error", &names(&ATTITUDE_ERROR));
        expect("forces", &[names(&FORCE), names(&PENETRATION)].concat());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The panels of Figs. 7 and 9 follow the limbs given, whatever the joint names say.
    #[test]
    fn limbs_given_lay_out_figs_7_and_9() {
        let dir = temp_dir("limbs");
        let csv = write_csv(&dir, &header(), 50);
        let out = dir.join("figures");
        let limbs = [
            ("the arm".to_string(), vec!["arm_shoulder".to_string()]),
            ("finger 1".to_string(), vec!["arm_elbow".to_string(), "finger_1_j1".to_string()]),
        ];
        plot_run(&csv, &out, "limbs", &limbs).unwrap();
        for name in ["fig7_delta_lambda_q", "fig9_joint_velocities"] {
            let texts =
                svg_texts(&std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap());
            assert!(texts.iter().any(|t| t == "the arm") && texts.iter().any(|t| t == "finger 1"));
            assert!(!texts.iter().any(|t| t == "arm" || t == "finger_1"), "{name}: {texts:?}");
        }
        let bad = [("arm".to_string(), vec!["arm_shoulder".to_string()])];
        let err = plot_run(&csv, &dir.join("bad"), "limbs", &bad).unwrap_err();
        assert_eq!(
            err,
            format!("{}: joint `arm_elbow` is in none of the limbs given", csv.display())
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_column_is_one_line_naming_file_and_column() {
        for missing in ["Rd_12", "dlq_finger_1_j1", "dr_2", "diss_twist", "qd_arm_elbow", "w_y"] {
            let dir = temp_dir(&format!("missing-{missing}"));
            let header: Vec<String> = header().into_iter().filter(|h| h != missing).collect();
            let csv = write_csv(&dir, &header, 5);
            let err = plot_run(&csv, &dir.join("figures"), "x", &[]).unwrap_err();
            assert_eq!(err, format!("{}: missing column `{missing}`", csv.display()));
            assert!(!dir.join("figures").exists(), "nothing is drawn when a column is missing");
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A controller without a desired attitude, or other than the paper's law, writes fewer
    /// columns: the figures that need them are left out, the others drawn.
    #[test]
    fn figures_of_absent_optional_columns_are_left_out() {
        let cases = [
            (Presence::DesiredAttitude, ["fig6_attitude", "attitude_error"]),
            (Presence::Controller, ["fig7_delta_lambda_q", "fig8_delta_lambda_x_w"]),
        ];
        for (absent, skipped) in cases {
            let dir = temp_dir(&format!("absent-{absent:?}"));
            let header: Vec<String> = record_groups(PAPER_COLUMNS)
                .filter(|g| g.presence != absent)
                .flat_map(|g| g.names(&JOINTS, FINGERS))
                .collect();
            let csv = write_csv(&dir, &header, 20);
            let out = dir.join("figures");
            let written = plot_run(&csv, &out, "x", &[]).unwrap();
            let drawn: Vec<&str> = ALL.into_iter().filter(|n| !skipped.contains(n)).collect();
            assert_eq!(written, files(&out, &drawn), "{absent:?}");
            assert_eq!(std::fs::read_dir(&out).unwrap().count(), written.len());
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
        assert_eq!(plot_run(&csv, &dir.join("figures"), "flat", &[]).unwrap().len(), 16);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn long_csv_gives_small_files() {
        let dir = temp_dir("long");
        let csv = write_csv(&dir, &header(), 30_000);
        let written = plot_run(&csv, &dir.join("figures"), "long", &[]).unwrap();
        for path in written {
            let size = std::fs::metadata(&path).unwrap().len();
            assert!(size < 2_000_000, "{}: {size} bytes", path.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The attitude error spans sixteen decades: its axis has decade labels only, far enough
    /// apart not to overlap.
    #[test]
    fn log_axis_labels_do_not_overlap() {
        let dir = temp_dir("log");
        let csv = write_csv(&dir, &header(), 101);
        let out = dir.join("figures");
        plot_run(&csv, &out, "log", &[]).unwrap();
        let svg = std::fs::read_to_string(out.join("attitude_error.svg")).unwrap();
        // The y labels: the right-aligned texts.
        let labels: Vec<(String, f64)> = svg
            .split("<text")
            .skip(1)
            .filter(|t| t.contains("text-anchor=\"end\""))
            .filter_map(|t| {
                let body = t[t.find('>')? + 1..t.find("</text>")?].trim().to_string();
                Some((body, t.split("y=\"").nth(1)?.split('"').next()?.parse().ok()?))
            })
            .collect();
        assert!(labels.iter().all(|(l, _)| l == "1" || l.starts_with("1e-")), "{labels:?}");
        let mut ys: Vec<f64> = labels.iter().map(|l| l.1).collect();
        ys.sort_by(f64::total_cmp);
        assert!(ys.len() >= 4, "{labels:?}");
        assert!(ys.windows(2).all(|w| w[1] - w[0] >= 20.0), "{labels:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
