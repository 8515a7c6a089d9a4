//! Beyond the paper (docs/model.md §12): gravity and its compensation with a wrong mass, the
//! friction each shipped scenario needs, a real attitude sensor (latency and noise), tracking
//! a moving `R_d(t)`, and recovery from a torque pulse; each study's runs (in process, by the
//! scenario crate), its figure and the numbers the report quotes.

use std::fmt::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use softgrasp_scenario::{Record, RunOutcome, Scenario, Settled, run, run_settled, settle};
use softgrasp_spatial::so3;
use softgrasp_spec::{
    AttitudeSpec, DisturbanceSpec, ScenarioFile, SensorSpec, TrajectorySpec, WaypointSpec,
};

use super::expected::Measured;
use super::report::g;
use crate::figures::{self, LineFigure, Panel, x_range};

/// The converging base of the sensor, tracking and disturbance studies, and its duration.
const PAPER: &str = "scenarios/paper_converging.toml";
/// The gravity study's scenario.
const GRAVITY: &str = "scenarios/allegro_gravity.toml";
/// A run counts as converging when it ends without a fault below this attitude error, rad.
pub const CONVERGED_RAD: f64 = 1e-2;
/// Sensor rate of the latency and noise studies, Hz (a camera).
pub const SENSOR_RATE: f64 = 60.0;
/// Latencies studied, s.
const LATENCIES: [f64; 14] =
    [0.0, 0.025, 0.05, 0.075, 0.1, 0.125, 0.15, 0.175, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0];
/// Noise levels studied (σ per axis), rad.
const NOISES: [f64; 7] = [0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05];
/// The sensor studies' peak error is taken over the run's last this many seconds.
const STEADY_S: f64 = 10.0;
/// The torque pulse: start, duration (s) and torque about world z (N·m).
pub const PULSE: (f64, f64, f64) = (15.0, 0.1, 0.01);

/// One run's curves and its ending.
pub struct Curves {
    pub label: String,
    pub t: Vec<f64>,
    pub attitude_error: Vec<f64>,
    /// Object height (world z), m.
    pub z: Vec<f64>,
    pub fault: Option<String>,
}

impl Curves {
    fn final_error(&self) -> f64 {
        if self.fault.is_some() {
            f64::NAN
        } else {
            *self.attitude_error.last().unwrap_or(&f64::NAN)
        }
    }

    /// The largest attitude error over the last [`STEADY_S`] seconds (the start's own error
    /// would hide what the sensor does).
    fn peak_error(&self) -> f64 {
        let t_end = *self.t.last().unwrap_or(&0.0);
        let late = self.t.iter().zip(&self.attitude_error).filter(|(t, _)| **t >= t_end - STEADY_S);
        late.fold(0.0, |m, (_, e)| m.max(*e))
    }

    fn converged(&self) -> bool {
        self.final_error() < CONVERGED_RAD
    }
}

/// A sensor setting and its run.
pub struct SensorPoint {
    pub value: f64,
    pub curves: Curves,
}

/// What the studies found.
pub struct Beyond {
    /// Exact mass, +20%, -20%, no compensation; with where settling left the object (m below
    /// the grasp IK's height).
    pub gravity: Vec<(Curves, f64)>,
    pub latency: Vec<SensorPoint>,
    pub noise: Vec<SensorPoint>,
    /// The tracking run and the angle of `R_d(t)` from `R_d(0)`.
    pub tracking: (Curves, Vec<f64>),
    /// Without and with the pulse.
    pub disturbance: (Curves, Curves),
    pub figures: Vec<PathBuf>,
}

/// `file` with `patch` applied to its typed spec.
fn load(
    root: &Path,
    file: &str,
    patch: impl FnOnce(&mut ScenarioFile) -> Result<(), String>,
) -> Result<Scenario, String> {
    let path = root.join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut spec: ScenarioFile = toml::from_str(&text).map_err(|e| format!("{file}: {e}"))?;
    patch(&mut spec)?;
    Scenario::compile(&spec, &path).map_err(|e| e.to_string())
}

/// The curves of a run's in-memory record.
fn curves(label: &str, outcome: &RunOutcome) -> Result<Curves, String> {
    let record = &outcome.record;
    let column = |name: &str| -> Result<Vec<f64>, String> {
        Ok(record.column(name).ok_or(format!("no column {name} in memory"))?.collect())
    };
    Ok(Curves {
        label: label.to_string(),
        t: column("t")?,
        attitude_error: column("attitude_error")?,
        z: column("x_z")?,
        fault: outcome.fault.as_ref().map(|(_, e)| e.to_string()),
    })
}

/// Attitude control of `scenario` from `settled`, recorded in memory.
fn attitude_control(scenario: &Scenario, settled: &Settled) -> RunOutcome {
    let record = Record::new(&scenario.system, &scenario.controller);
    let settled = Ok(settled.clone());
    run_settled(scenario, settled, scenario.duration, record, &|| false, |_| {
        ControlFlow::Continue(())
    })
}

pub fn reproduce(root: &Path, out: &Path) -> Result<Beyond, String> {
    let dir = out.join("figures").join("beyond");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;

    // Gravity: the compensation with the true mass, 20% over and under, and none.
    let true_mass = load(root, GRAVITY, |_| Ok(()))?.system.contact().object().mass();
    let mut gravity = Vec::new();
    for (label, mass) in [
        ("exact mass", Some(1.0)),
        ("mass +20%", Some(1.2)),
        ("mass -20%", Some(0.8)),
        ("no compensation", None),
    ] {
        let s = load(root, GRAVITY, |spec| {
            let compensation = spec.control.gravity_compensation.as_mut();
            let compensation = compensation.ok_or(format!("{GRAVITY}: no gravity_compensation"))?;
            match mass {
                Some(scale) => compensation.object_mass = true_mass * scale,
                None => spec.control.gravity_compensation = None,
            }
            Ok(())
        })?;
        let outcome = run(&s, s.duration, Record::new(&s.system, &s.controller), &|| false, |_| {
            ControlFlow::Continue(())
        });
        let sag = s.initial.p_WO.z - outcome.settled.state.p_WO.z;
        gravity.push((curves(label, &outcome)?, sag));
    }

    // The sensor: latency at 60 Hz without noise, then noise at 60 Hz without latency; settling
    // does not see the sensor (its attitude term is off), so every run starts from one settle.
    let base = load(root, PAPER, |_| Ok(()))?;
    let settled = settle(&base, &|| false).map_err(|e| e.to_string())?;
    let sensor_run = |latency: f64, noise: f64| -> Result<Curves, String> {
        let s = load(root, PAPER, |spec| {
            spec.sensor = Some(SensorSpec { rate: SENSOR_RATE, latency, noise, seed: 1 });
            Ok(())
        })?;
        curves(&format!("latency {latency} s, noise {noise} rad"), &attitude_control(&s, &settled))
    };
    let latency = LATENCIES
        .iter()
        .map(|&l| Ok(SensorPoint { value: l, curves: sensor_run(l, 0.0)? }))
        .collect::<Result<Vec<_>, String>>()?;
    let noise = NOISES
        .iter()
        .map(|&n| Ok(SensorPoint { value: n, curves: sensor_run(0.0, n)? }))
        .collect::<Result<Vec<_>, String>>()?;

    // Tracking: R_d(0) is the file's, then three waypoints.
    let s = load(root, PAPER, |spec| {
        let waypoint =
            |t, axis_angle| WaypointSpec { t, attitude: AttitudeSpec::AxisAngle(axis_angle) };
        let waypoints = vec![
            waypoint(10.0, [0.2, 0.2, 0.0]),
            waypoint(18.0, [0.0, 0.3, -0.1]),
            waypoint(24.0, [0.0; 3]),
        ];
        spec.control.trajectory = Some(TrajectorySpec::Waypoints { waypoints });
        Ok(())
    })?;
    let outcome = attitude_control(&s, &settled);
    let tracking = curves("tracking", &outcome)?;
    let r_d0 = s.controller.gains().R_d;
    let turned: Vec<f64> = tracking
        .t
        .iter()
        .map(|&t| so3::log(&(s.controller.desired(t).0 * r_d0.transpose())).norm())
        .collect();

    // A torque pulse after convergence, against the same run without it.
    let quiet = curves("no pulse", &attitude_control(&base, &settled))?;
    let (start, duration, torque) = PULSE;
    let s = load(root, PAPER, |spec| {
        let torque = [0.0, 0.0, torque];
        spec.disturbances = vec![DisturbanceSpec { start, duration, force: [0.0; 3], torque }];
        Ok(())
    })?;
    let pushed = curves("torque pulse", &attitude_control(&s, &settled))?;

    let mut beyond = Beyond {
        gravity,
        latency,
        noise,
        tracking: (tracking, turned),
        disturbance: (quiet, pushed),
        figures: Vec::new(),
    };
    beyond.figures = plot(&beyond, &dir)?;
    Ok(beyond)
}

/// A log-scale attitude-error panel of `runs`.
fn error_panel<'a>(runs: impl IntoIterator<Item = &'a Curves>) -> Panel {
    let mut panel = Panel::new("attitude error [rad]");
    panel.log_y = true;
    for c in runs {
        panel.add(&c.label, &c.t, &c.attitude_error);
    }
    panel
}

fn plot(b: &Beyond, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let runs: Vec<&Curves> = b.gravity.iter().map(|(c, _)| c).collect();
    let mut height = Panel::new("object height z [m]");
    for c in &runs {
        height.add(&c.label, &c.t, &c.z);
    }
    let figure = LineFigure {
        title: "Gravity: Allegro box, compensation with the true mass, 20% off, and none".into(),
        x: x_range(&runs[0].t),
        x_label: "t [s]".into(),
        panels: vec![error_panel(runs.iter().copied()), height],
    };
    files.extend(figures::save(&figure, dir, "gravity")?);

    // Final and peak attitude error against latency and noise.
    let sweep = |points: &[SensorPoint], x_label: &str, scale: f64, name: &str, title: &str| {
        let x: Vec<f64> = points.iter().map(|p| p.value * scale).collect();
        let mut panel = Panel::new("attitude error [rad]");
        panel.log_y = true;
        let finals: Vec<f64> = points.iter().map(|p| p.curves.final_error()).collect();
        let peaks: Vec<f64> = points.iter().map(|p| p.curves.peak_error()).collect();
        panel.add("final (30 s; none: a fault)", &x, &finals);
        panel.add(&format!("peak over the last {STEADY_S} s"), &x, &peaks);
        panel.add(
            &format!("converged below {CONVERGED_RAD} rad"),
            &x,
            &vec![CONVERGED_RAD; x.len()],
        );
        let figure = LineFigure {
            title: title.into(),
            x: x_range(&x),
            x_label: x_label.into(),
            panels: vec![panel],
        };
        figures::save(&figure, dir, name)
    };
    files.extend(sweep(
        &b.latency,
        "latency [ms]",
        1e3,
        "sensor_latency",
        "Sensor latency at 60 Hz (paper_converging)",
    )?);
    files.extend(sweep(
        &b.noise,
        "noise σ per axis [rad]",
        1.0,
        "sensor_noise",
        "Sensor noise at 60 Hz (paper_converging)",
    )?);

    let (tracking, turned) = &b.tracking;
    let mut angle = Panel::new("R_d(t) from R_d(0) [rad]");
    angle.add("waypoints at 10, 18, 24 s", &tracking.t, turned);
    let figure = LineFigure {
        title: "Tracking a moving R_d(t) (paper_converging)".into(),
        x: x_range(&tracking.t),
        x_label: "t [s]".into(),
        panels: vec![error_panel([tracking]), angle],
    };
    files.extend(figures::save(&figure, dir, "tracking")?);

    let (quiet, pushed) = &b.disturbance;
    let figure = LineFigure {
        title: format!(
            "Recovery from a {} N·m, {} s torque pulse at t = {} s",
            PULSE.2, PULSE.1, PULSE.0
        ),
        x: x_range(&quiet.t),
        x_label: "t [s]".into(),
        panels: vec![error_panel([quiet, pushed])],
    };
    files.extend(figures::save(&figure, dir, "disturbance")?);
    Ok(files)
}

/// The largest latency of the study after which the run still converges (all smaller ones
/// converging too).
fn largest_converging_latency(b: &Beyond) -> Option<f64> {
    b.latency.iter().take_while(|p| p.curves.converged()).last().map(|p| p.value)
}

/// After the pulse, the time until the attitude error is back within 1e-3 rad of the run
/// without it (and stays), s; the largest difference.
fn recovery(b: &Beyond) -> (Option<f64>, f64) {
    let (quiet, pushed) = &b.disturbance;
    let end = PULSE.0 + PULSE.1;
    let mut since = None;
    let mut peak: f64 = 0.0;
    for ((t, a), q) in pushed.t.iter().zip(&pushed.attitude_error).zip(&quiet.attitude_error) {
        let d = (a - q).abs();
        peak = peak.max(d);
        if *t < end {
            continue;
        }
        if d < 1e-3 {
            since.get_or_insert(*t - end);
        } else {
            since = None;
        }
    }
    (since, peak)
}

/// The tracking error's largest value after the first waypoint's segment starts settling
/// (t ≥ 5 s) and its final value.
fn tracking_errors(b: &Beyond) -> (f64, f64) {
    let c = &b.tracking.0;
    let after = c.t.iter().zip(&c.attitude_error).filter(|(t, _)| **t >= 5.0).map(|(_, e)| *e);
    (after.fold(0.0, f64::max), c.final_error())
}

pub fn measure(b: &Beyond, m: &mut Measured) {
    for ((c, sag), key) in b.gravity.iter().zip(["exact", "plus20", "minus20", "none"]) {
        m.number(format!("gravity.{key}.final_attitude_error"), c.final_error());
        m.number(format!("gravity.{key}.settling_sag"), *sag);
    }
    m.number(
        "sensor.largest_converging_latency",
        largest_converging_latency(b).unwrap_or(f64::NAN),
    );
    for p in &b.noise {
        m.number(format!("sensor.noise_{}.final_attitude_error", p.value), p.curves.final_error());
    }
    let (peak, last) = tracking_errors(b);
    m.number("tracking.max_error_after_5s", peak);
    m.number("tracking.final_attitude_error", last);
    let (since, peak) = recovery(b);
    m.number("disturbance.peak_deviation", peak);
    m.number("disturbance.recovery_time", since.unwrap_or(f64::NAN));
}

/// The PNG `name` of `files` as Markdown, relative to the report.
fn image(out: &Path, files: &[PathBuf], name: &str, caption: &str) -> String {
    files
        .iter()
        .find(|f| {
            f.extension().is_some_and(|e| e == "png") && f.file_stem().is_some_and(|s| s == name)
        })
        .map_or_else(
            || format!("(figure {name}.png was not drawn)\n"),
            |f| format!("![{caption}]({})\n", f.strip_prefix(out).unwrap_or(f).display()),
        )
}

/// The report's section: one paragraph and one figure per study; `friction` is each shipped
/// case's stem, the friction it needs and its fault's kind.
pub fn write(
    r: &mut String,
    out: &Path,
    b: &Beyond,
    friction: &[(&str, Option<f64>, Option<String>)],
) {
    let _ = writeln!(r, "## Beyond the paper\n");
    let _ = writeln!(r, "What each of the paper's simplifications costs (docs/model.md §12).\n");

    let _ = writeln!(r, "### Gravity and its compensation\n");
    let row = |(c, sag): &(Curves, f64)| {
        format!(
            "{}: settled at {} m from the grasp's height, attitude error {} rad at {} s{}",
            c.label,
            g(-*sag),
            g(c.final_error()),
            g(*c.t.last().unwrap_or(&0.0)),
            c.fault.as_ref().map_or(String::new(), |f| format!(" ({f})"))
        )
    };
    let lines: Vec<String> = b.gravity.iter().map(row).collect();
    let _ = writeln!(
        r,
        "The Allegro box (`{GRAVITY}`) in gravity along the palm's -z. The compensation adds the \
         hand's own gravity torques `g(q)` and the box's weight shared equally by the four \
         fingers through their Jacobians; the weight is then carried at the fingertips' \
         centroid, not at the centre of mass, so a residual gravity torque remains that the \
         attitude term must hold. {}.\n",
        lines.join("; ")
    );
    r.push_str(&image(out, &b.figures, "gravity", "gravity"));

    let _ = writeln!(r, "\n### Friction\n");
    let list: Vec<String> = friction
        .iter()
        .map(|(stem, mu, fault)| {
            let mu = mu
                .map_or("∞ (a contact with no normal force)".into(), |mu| format!("≥ {}", g(mu)));
            match fault {
                None => format!("{stem} μ {mu}"),
                // Near a lost contact f → 0 while λ does not: the ratio grows without bound.
                Some(kind) => format!(
                    "{stem} μ {mu} (up to its {kind} fault, where a contact force falls to zero)"
                ),
            }
        })
        .collect();
    let _ = writeln!(
        r,
        "The rolling constraint holds each fingertip with the tangential force `(λ_X, λ_Z)`; a \
         contact with Coulomb friction `μ` holds it only while `|(λ_X, λ_Z)| ≤ μ f`. The largest \
         ratio over every step of a run is the smallest `μ` that run needs (summary \
         `friction_needed`): {}. The twist is viscous (eq. 10) and gets no limit.\n",
        list.join(", ")
    );

    let _ = writeln!(r, "### A real attitude sensor\n");
    let fmt = |points: &[SensorPoint], unit: &str, scale: f64| -> String {
        points
            .iter()
            .map(|p| match &p.curves.fault {
                // A run a fault stopped has no final error: what stopped it instead.
                Some(fault) => format!("{} {unit}: stopped by {fault}", g(p.value * scale)),
                None => format!(
                    "{} {unit}: {} (peak over the last {STEADY_S} s {})",
                    g(p.value * scale),
                    g(p.curves.final_error()),
                    g(p.curves.peak_error())
                ),
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let _ = writeln!(
        r,
        "`{PAPER}` with its attitude measured at {SENSOR_RATE} Hz, held between samples. Final \
         (30 s) attitude error against latency: {}. The largest latency studied after which the \
         run still ends below {CONVERGED_RAD} rad: {}. Against noise σ per axis (no latency): {}.\n",
        fmt(&b.latency, "ms", 1e3),
        largest_converging_latency(b).map_or("none".into(), |l| format!("{} ms", g(l * 1e3))),
        fmt(&b.noise, "rad", 1.0)
    );
    r.push_str(&image(out, &b.figures, "sensor_latency", "sensor latency"));
    r.push_str(&image(out, &b.figures, "sensor_noise", "sensor noise"));

    let _ = writeln!(r, "\n### Tracking a moving target\n");
    let (peak, last) = tracking_errors(b);
    let _ = writeln!(
        r,
        "`{PAPER}` with `R_d(t)` moving along geodesics through three waypoints (10, 18 and 24 s); \
         the paper's law has no feed-forward of `ω_d`, so it lags: the tracking error after 5 s \
         is at most {} rad, and {} rad at 30 s, 6 s after the last waypoint.\n",
        g(peak),
        g(last)
    );
    r.push_str(&image(out, &b.figures, "tracking", "tracking"));

    let _ = writeln!(r, "\n### Disturbances\n");
    let (since, peak) = recovery(b);
    let _ = writeln!(
        r,
        "A {} N·m torque about world z for {} s at t = {} s on `{PAPER}`'s converged grasp: the \
         attitude error departs from the undisturbed run's by at most {} rad and is back within \
         1e-3 rad of it {} after the pulse.\n",
        PULSE.2,
        PULSE.1,
        PULSE.0,
        g(peak),
        since.map_or("not within the run".into(), |s| format!("{} s", g(s)))
    );
    r.push_str(&image(out, &b.figures, "disturbance", "disturbance"));
    r.push('\n');
}
