//! The page: `assets/replay.html` with its style, script, three.js and the run's data filled
//! into its `{{NAME}}` slots.

use crate::frames::Frames;
use crate::input::Run;
use crate::round;
use crate::scene::{Fingertip, Part, Scene};
use serde::Serialize;
use softgrasp_record::FaultSummary;
use softgrasp_record::{ATTITUDE_ERROR, ENERGY, FORCE};

const TEMPLATE: &str = include_str!("../assets/replay.html");
const STYLE: &str = include_str!("../assets/replay.css");
const SCRIPT: &str = include_str!("../assets/replay.js");
/// three.js r169 from npm (`three@0.169.0`), MIT; its license is embedded in the page.
const THREE: &str = include_str!("../assets/three/three.module.min.js");
const ORBIT_CONTROLS: &str = include_str!("../assets/three/OrbitControls.js");
const THREE_LICENSE: &str = include_str!("../assets/three/LICENSE");

/// `text` where it can stand inside a `<script>` element: it must not close it early.
fn script_safe<'t>(name: &str, text: &'t str) -> Result<&'t str, String> {
    let lower = text.to_ascii_lowercase();
    if lower.contains("</script") || lower.contains("<!--") {
        Err(format!("{name} contains '</script' or '<!--'"))
    } else {
        Ok(text)
    }
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The template with each `{{NAME}}` replaced by its value; only the template is scanned, so
/// a value may contain anything.
fn fill(template: &str, values: &[(&str, &str)]) -> Result<String, String> {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let end = rest[start..].find("}}").ok_or("an unclosed {{ in the template")? + start;
        let name = &rest[start + 2..end];
        let value = values
            .iter()
            .find(|v| v.0 == name)
            .ok_or_else(|| format!("no value for {{{{{name}}}}}"))?;
        out.push_str(&rest[..start]);
        out.push_str(value.1);
        rest = &rest[end + 2..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The page's data, as its script reads it (`replay-data`).
#[derive(Serialize)]
struct Data<'r> {
    name: &'r str,
    /// The URDF's file name.
    urdf: String,
    fault: &'r Option<FaultSummary>,
    interrupted: bool,
    parts: &'r [Part],
    meshes: &'r [Vec<f64>],
    fingertips: &'r [Fingertip],
    object: Object,
    frames: &'r Frames,
    warnings: &'r [String],
    titles: Titles,
    /// Every recorded group, for the plot whose quantity the reader picks.
    choices: Choices,
}

/// The groups the reader may plot, each series at the times `t` (at most [`MAX_PLOT_POINTS`]).
#[derive(Serialize)]
struct Choices {
    t: Vec<f64>,
    groups: Vec<Choice>,
}

#[derive(Serialize)]
struct Choice {
    key: String,
    /// Quantity and unit.
    title: String,
    /// Each series in physical terms.
    labels: Vec<String>,
    /// One series per column, rounded (`null` where not finite).
    series: Vec<Vec<f64>>,
}

/// At most this many points per series of the chosen plot (the frames, thinned evenly).
pub const MAX_PLOT_POINTS: usize = 1000;

/// Every group of `run` at every `stride`-th frame, the last one always.
fn choices(run: &Run) -> Choices {
    // Every stride-th frame and the last: at most MAX_PLOT_POINTS - 1 of the former.
    let n = run.samples.len();
    let stride = if n <= MAX_PLOT_POINTS { 1 } else { n.div_ceil(MAX_PLOT_POINTS - 1) };
    let last = n.saturating_sub(1);
    let kept: Vec<_> =
        run.samples.iter().enumerate().filter(|(k, _)| k % stride == 0 || *k == last).collect();
    let groups = run
        .groups
        .iter()
        .map(|g| Choice {
            key: g.info.key.clone(),
            title: g.info.title(),
            labels: g.info.labels.clone(),
            series: g
                .indices
                .iter()
                .map(|&c| kept.iter().map(|(_, s)| round::significant(s.row[c])).collect())
                .collect(),
        })
        .collect();
    Choices { t: kept.iter().map(|(_, s)| round::significant(s.t)).collect(), groups }
}

/// The plots' titles, from the record's column table: quantity and unit.
#[derive(Serialize)]
struct Titles {
    error: String,
    energy: String,
    force: String,
}

#[derive(Serialize)]
struct Object {
    /// Each face's corners.
    faces: Vec<Vec<[f64; 3]>>,
}

pub fn render(run: &Run, scene: &Scene, frames: &Frames) -> Result<String, String> {
    let faces = scene
        .object
        .faces()
        .iter()
        .map(|f| f.polygon().corners_O().iter().map(round::point).collect())
        .collect();
    let data = Data {
        name: &run.name,
        urdf: run.urdf_name(),
        fault: &run.summary.fault,
        interrupted: run.summary.interrupted,
        parts: &scene.parts,
        meshes: &scene.meshes,
        fingertips: &scene.fingertips,
        object: Object { faces },
        frames,
        warnings: &scene.warnings,
        titles: Titles {
            error: ATTITUDE_ERROR.title(),
            energy: ENERGY.title(),
            force: FORCE.title(),
        },
        choices: choices(run),
    };
    let data = serde_json::to_string(&data).map_err(|e| e.to_string())?.replace('<', "\\u003c");
    fill(
        TEMPLATE,
        &[
            ("TITLE", &html_escape(&format!("softgrasp replay: {}", run.name))),
            ("STYLE", STYLE),
            ("DATA", &data),
            ("THREE", script_safe("three.module.min.js", THREE)?),
            ("ORBIT_CONTROLS", script_safe("OrbitControls.js", ORBIT_CONTROLS)?),
            ("SCRIPT", script_safe("replay.js", SCRIPT)?),
            ("THREE_LICENSE", &html_escape(THREE_LICENSE)),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_filled_once_and_values_are_not_rescanned() {
        let out = fill("a{{X}}b{{Y}}c", &[("X", "{{Y}}"), ("Y", "1")]).unwrap();
        assert_eq!(out, "a{{Y}}b1c");
        assert!(fill("{{Z}}", &[]).is_err());
        assert!(fill("{{X", &[("X", "")]).is_err());
    }

    #[test]
    fn the_embedded_scripts_cannot_close_their_element() {
        for (name, text) in [("three", THREE), ("orbit", ORBIT_CONTROLS), ("replay", SCRIPT)] {
            assert!(script_safe(name, text).is_ok(), "{name}");
        }
        assert!(script_safe("x", "a</SCRIPT>").is_err());
        assert!(
            THREE_LICENSE.contains("MIT") || THREE_LICENSE.contains("Permission is hereby granted")
        );
    }
}
