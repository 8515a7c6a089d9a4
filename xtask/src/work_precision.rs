//! `cargo xtask work-precision`: error against wall time of the integrators on the converging
//! paper run, the study the scenarios' default integrator and step come from
//! (docs/performance.md).
//!
//! Settles `scenarios/paper_converging.toml` once, then runs attitude control for
//! [`DURATION`] from that state with RK4 and Rosenbrock (a Jacobian every step, and every
//! [`DEFAULT_JACOBIAN_STEPS`]) at several steps and Dormand-Prince at several tolerances, and
//! compares each run's final attitude error and energy with those of a reference run (RK4 at
//! [`REFERENCE_STEP`], ten times below the finest step of interest). Then settles under RK4
//! and Rosenbrock and compares the settled states with a reference settling. Writes
//! `work_precision.csv` and `work_precision.{svg,png}` under `out/work_precision/` and prints
//! both tables as Markdown.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::style::RGBColor;
use softgrasp_scenario::Scenario;
use softgrasp_sim::{
    AdaptiveSettings, DEFAULT_JACOBIAN_STEPS, Diagnostics, Integration, Simulator, State, Workspace,
};

use crate::figures::{self, Curve, Entry, Key, MapFigure};

/// Simulated time of attitude control, s (the 10 s run after settling).
pub const DURATION: f64 = 10.0;
/// The reference run's RK4 step, s.
pub const REFERENCE_STEP: f64 = 1e-4;
/// What "at the paper's accuracy" means: final attitude error and energy within this of the
/// reference.
pub const TOLERANCE: f64 = 1e-6;
/// Timed repetitions of each run (the median is kept).
const REPEAT: usize = 5;

/// RK4 steps, s.
const RK4_STEPS: [f64; 11] =
    [5e-4, 1e-3, 2e-3, 4e-3, 5e-3, 8e-3, 1e-2, 1.25e-2, 1.6e-2, 2e-2, 2.5e-2];
/// Dormand-Prince relative tolerances (absolute: 1e-2 of it).
const DP_RTOL: [f64; 6] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
/// Rosenbrock (ROS34PW2) steps, s, each with the Jacobian of every step and with the
/// default interval's.
const ROSENBROCK_STEPS: [f64; 4] = [5e-3, 1e-2, 2e-2, 4e-2];
/// The settling phase's integrators compared: the scenario's RK4 at 1 ms and Rosenbrock.
const SETTLE_ROSENBROCK_STEPS: [f64; 3] = [5e-3, 1e-2, 2e-2];

/// One integrator setting's run.
struct Point {
    method: &'static str,
    /// The step (RK4, Rosenbrock) or the relative tolerance (Dormand-Prince).
    setting: f64,
    integration: Integration,
    outcome: Result<Final, String>,
}

/// The end of a run and its cost.
#[derive(Clone, Copy)]
struct Final {
    attitude_error: f64,
    energy: f64,
    steps: usize,
    wall_s: f64,
}

/// Runs attitude control from `start` to [`DURATION`] `repeat` times; the final values and
/// the median wall time.
fn simulate(
    scenario: &Scenario,
    start: &State,
    integration: Integration,
    repeat: usize,
) -> Result<Final, String> {
    let mut walls = Vec::with_capacity(repeat);
    let mut end = None;
    for _ in 0..repeat {
        let (system, controller) = (scenario.system.clone(), scenario.controller.clone());
        let clock = Instant::now();
        let mut sim = Simulator::new(system, controller, integration, start.clone(), 0.0)
            .map_err(|e| e.to_string())?;
        sim.run_until(DURATION, |_| ControlFlow::Continue(())).map_err(|e| e.to_string())?;
        walls.push(clock.elapsed().as_secs_f64());
        end = Some((sim.state().clone(), sim.t(), sim.steps()));
    }
    let (state, t, steps) = end.ok_or("no run")?;
    walls.sort_by(f64::total_cmp);
    // E and the attitude error at the final state.
    let system = &scenario.system;
    let mut controller = scenario.controller.clone();
    let mut ws = Workspace::new(system);
    let mut diag = Diagnostics::new(system, &controller);
    softgrasp_sim::diagnostics(system, &mut ws, &mut controller, &state, t, &mut diag)
        .map_err(|e| e.to_string())?;
    let attitude_error = diag.attitude_error.ok_or("the controller has no desired attitude")?;
    Ok(Final { attitude_error, energy: diag.energy, steps, wall_s: walls[repeat / 2] })
}

fn dormand_prince(rtol: f64) -> Integration {
    Integration::DormandPrince(AdaptiveSettings {
        rtol,
        atol: 1e-2 * rtol,
        h_initial: 1e-3,
        h_min: 1e-10,
        h_max: 5e-2,
    })
}

/// The study: the points' table on stdout, the CSV and the figure under `out/work_precision/`.
pub fn run(root: &Path) -> Result<(), String> {
    let path = root.join("scenarios/paper_converging.toml");
    let scenario = Scenario::load(&path).map_err(|e| e.to_string())?;
    let settled = softgrasp_scenario::settle(&scenario, &|| false).map_err(|e| e.to_string())?;
    let start = settled.state;
    eprintln!(
        "work-precision: settled for {} s; reference run (RK4, h = {REFERENCE_STEP} s)",
        settled.duration
    );
    let reference = simulate(&scenario, &start, Integration::Rk4 { step: REFERENCE_STEP }, 1)?;
    let rosenbrock = |method, jacobian_steps| {
        ROSENBROCK_STEPS
            .iter()
            .map(move |&step| (method, step, Integration::Rosenbrock { step, jacobian_steps }))
    };
    let settings = RK4_STEPS
        .iter()
        .map(|&h| ("rk4", h, Integration::Rk4 { step: h }))
        .chain(DP_RTOL.iter().map(|&r| ("dormand_prince", r, dormand_prince(r))))
        .chain(rosenbrock("rosenbrock_every_step", 1))
        .chain(rosenbrock("rosenbrock", DEFAULT_JACOBIAN_STEPS));
    let mut points = Vec::new();
    for (method, setting, integration) in settings {
        eprintln!("work-precision: {method} {setting:e}");
        let outcome = simulate(&scenario, &start, integration, REPEAT);
        points.push(Point { method, setting, integration, outcome });
    }
    let out = root.join("out/work_precision");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_csv(&out.join("work_precision.csv"), &reference, &points)?;
    let files = plot(&out, &points, &reference)?;
    println!("{}", markdown(&reference, &points));
    println!("{}", settling(root, &path)?);
    for file in files {
        println!("{}", file.display());
    }
    Ok(())
}

/// `|Δ attitude error|` and `|ΔE|` against the reference.
fn deviations(f: &Final, reference: &Final) -> (f64, f64) {
    ((f.attitude_error - reference.attitude_error).abs(), (f.energy - reference.energy).abs())
}

fn write_csv(path: &Path, reference: &Final, points: &[Point]) -> Result<(), String> {
    let fail = |e: csv::Error| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    w.write_record([
        "method",
        "setting",
        "steps",
        "wall_s",
        "realtime_ratio",
        "final_attitude_error",
        "final_energy",
        "attitude_error_deviation",
        "energy_deviation",
        "fault",
    ])
    .map_err(fail)?;
    let rows = std::iter::once(("reference_rk4", REFERENCE_STEP, Ok(*reference)))
        .chain(points.iter().map(|p| (p.method, p.setting, p.outcome.clone())));
    for (method, setting, outcome) in rows {
        let mut row = vec![method.to_string(), format!("{setting:e}")];
        match outcome {
            Ok(f) => {
                let (de, d_energy) = deviations(&f, reference);
                row.extend(
                    [f.steps as f64, f.wall_s, DURATION / f.wall_s]
                        .into_iter()
                        .chain([f.attitude_error, f.energy, de, d_energy])
                        .map(|v| format!("{v:e}")),
                );
                row.push(String::new());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 7));
                row.push(e);
            }
        }
        w.write_record(&row).map_err(fail)?;
    }
    w.flush().map_err(|e| format!("{}: {e}", path.display()))
}

/// The table of docs/performance.md.
fn markdown(reference: &Final, points: &[Point]) -> String {
    let mut s = format!(
        "reference: RK4, h = {REFERENCE_STEP} s: final attitude error {:.9e} rad, E {:.9e} J, \
         {:.3} s wall ({:.0}x real time)\n\n\
         | method | step / rtol | steps | wall (ms) | real time | Δ attitude error (rad) | ΔE (J) | within {TOLERANCE:e} |\n\
         |---|---|---|---|---|---|---|---|\n",
        reference.attitude_error,
        reference.energy,
        reference.wall_s,
        DURATION / reference.wall_s,
    );
    for p in points {
        let name = match p.integration {
            Integration::Rk4 { .. } => "RK4".to_string(),
            Integration::DormandPrince(_) => "Dormand-Prince".to_string(),
            Integration::Rosenbrock { jacobian_steps: 1, .. } => "Rosenbrock, J every step".into(),
            Integration::Rosenbrock { jacobian_steps, .. } => {
                format!("Rosenbrock, J every {jacobian_steps} steps")
            }
        };
        match &p.outcome {
            Ok(f) => {
                let (de, d_energy) = deviations(f, reference);
                let ok = if de.max(d_energy) <= TOLERANCE { "yes" } else { "no" };
                s.push_str(&format!(
                    "| {name} | {:e} | {} | {:.1} | {:.0}x | {de:.1e} | {d_energy:.1e} | {ok} |\n",
                    p.setting,
                    f.steps,
                    1e3 * f.wall_s,
                    DURATION / f.wall_s
                ));
            }
            Err(e) => s.push_str(&format!("| {name} | {:e} | | | | | | fault: {e} |\n", p.setting)),
        }
    }
    s
}

/// The settling phase under other integrators: `initial.settle.integrator` set in the
/// scenario's table. Each settled state against a reference settling (RK4 at
/// [`REFERENCE_STEP`]), with the median wall time of [`REPEAT`] settlings; a Markdown table.
fn settling(root: &Path, path: &Path) -> Result<String, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let base: toml::Table = text.parse().map_err(|e| format!("{}: {e}", path.display()))?;
    let with_integrator = |integrator: toml::Table| -> Result<Scenario, String> {
        let mut table = base.clone();
        let settle = table
            .get_mut("initial")
            .and_then(|t| t.get_mut("settle"))
            .and_then(|t| t.as_table_mut())
            .ok_or("the scenario has no [initial.settle]")?;
        settle.remove("step");
        settle.insert("integrator".into(), toml::Value::Table(integrator));
        Scenario::from_table(table, path).map_err(|e| e.to_string())
    };
    let integrator = |method: &str, step: f64| {
        let mut t = toml::Table::new();
        t.insert("method".into(), method.into());
        t.insert("step".into(), step.into());
        t
    };
    eprintln!("work-precision: reference settling (RK4, h = {REFERENCE_STEP} s)");
    let reference =
        softgrasp_scenario::settle(&with_integrator(integrator("rk4", REFERENCE_STEP))?, &|| false)
            .map_err(|e| e.to_string())?
            .state;
    let settings = std::iter::once(("RK4", 1e-3, integrator("rk4", 1e-3))).chain(
        SETTLE_ROSENBROCK_STEPS.iter().map(|&h| ("Rosenbrock", h, integrator("rosenbrock", h))),
    );
    let mut s = format!(
        "settling ({}), against RK4 at h = {REFERENCE_STEP} s:\n\n\
         | method | step | wall (ms) | max abs. Δq (rad) | max abs. Δv (rad/s, m/s) |\n|---|---|---|---|---|\n",
        path.strip_prefix(root).unwrap_or(path).display()
    );
    for (name, step, table) in settings {
        eprintln!("work-precision: settling, {name} {step:e}");
        let scenario = with_integrator(table)?;
        let mut walls = Vec::with_capacity(REPEAT);
        let mut state = None;
        for _ in 0..REPEAT {
            let clock = Instant::now();
            let settled = softgrasp_scenario::settle(&scenario, &|| false);
            walls.push(clock.elapsed().as_secs_f64());
            state = Some(settled);
        }
        walls.sort_by(f64::total_cmp);
        match state.ok_or("no run")? {
            Ok(settled) => {
                let dq = (&settled.state.q - &reference.q).amax();
                let dv = (&settled.state.v - &reference.v).amax();
                s.push_str(&format!(
                    "| {name} | {step:e} | {:.1} | {dq:.1e} | {dv:.1e} |\n",
                    1e3 * walls[REPEAT / 2]
                ));
            }
            Err(e) => s.push_str(&format!("| {name} | {step:e} | | fault: {e} | |\n")),
        }
    }
    Ok(s)
}

/// The legend's range of Rosenbrock steps.
fn rosenbrock_steps() -> String {
    let last = ROSENBROCK_STEPS[ROSENBROCK_STEPS.len() - 1];
    format!("h = {:e} .. {last:e} s", ROSENBROCK_STEPS[0])
}

/// Error (the larger of the two deviations) against wall time, one curve per method, and the
/// tolerance as a line.
fn plot(out: &Path, points: &[Point], reference: &Final) -> Result<Vec<PathBuf>, String> {
    let curve = |method: &str, color: RGBColor| Curve {
        points: points
            .iter()
            .filter(|p| p.method == method)
            .filter_map(|p| p.outcome.as_ref().ok())
            .map(|f| {
                let (de, d_energy) = deviations(f, reference);
                // A deviation of exactly zero cannot be drawn on a log axis.
                (f.wall_s, de.max(d_energy).max(1e-16))
            })
            .collect(),
        color,
        markers: true,
    };
    let (rk4, dp) = (figures::COLORS[0], figures::COLORS[1]);
    let (ros_fresh, ros) = (figures::COLORS[2], figures::COLORS[3]);
    let walls: Vec<f64> =
        points.iter().filter_map(|p| p.outcome.as_ref().ok()).map(|f| f.wall_s).collect();
    let (lo, hi) = walls.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), &w| (a.min(w), b.max(w)));
    let grey = RGBColor(120, 120, 120);
    let tolerance =
        Curve { points: vec![(lo, TOLERANCE), (hi, TOLERANCE)], color: grey, markers: false };
    let figure = MapFigure {
        title: format!(
            "Work-precision: converging paper run, {DURATION} s after settling, against RK4 at h = {REFERENCE_STEP} s"
        ),
        x_label: "wall time (s)".into(),
        y_label: "max(|Δ attitude error| rad, |ΔE| J) at t_end".into(),
        cells: Vec::new(),
        points: Vec::new(),
        curves: vec![
            curve("rk4", rk4),
            curve("dormand_prince", dp),
            curve("rosenbrock_every_step", ros_fresh),
            curve("rosenbrock", ros),
            tolerance,
        ],
        legend: vec![
            Entry::new(
                Key::Marker(rk4),
                format!("RK4, h = {:e} .. {:e} s", RK4_STEPS[0], RK4_STEPS[RK4_STEPS.len() - 1]),
            ),
            Entry::new(
                Key::Marker(dp),
                format!(
                    "Dormand-Prince, rtol = {:e} .. {:e}",
                    DP_RTOL[0],
                    DP_RTOL[DP_RTOL.len() - 1]
                ),
            ),
            Entry::new(
                Key::Marker(ros_fresh),
                format!("Rosenbrock, J every step, {}", rosenbrock_steps()),
            ),
            Entry::new(
                Key::Marker(ros),
                format!(
                    "Rosenbrock, J every {DEFAULT_JACOBIAN_STEPS} steps, {}",
                    rosenbrock_steps()
                ),
            ),
            Entry::new(
                Key::Line { color: grey, dashed: false },
                format!("tolerance {TOLERANCE:e}"),
            ),
        ],
    };
    figures::save(&figure, out, "work_precision")
}
