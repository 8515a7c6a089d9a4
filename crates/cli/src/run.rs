//! `softgrasp run`: a scenario file in; `timeseries.csv`, `summary.json` and
//! `scenario.resolved.json` out (`docs/outputs.md`).

use crate::output::{csv, write_atomically};
use scenario::{Record, Scenario, Settled};
use serde_json::{Value, json};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Output directory (default `out/<scenario file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated seconds of attitude control, overriding the scenario's duration.
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
}

/// The files a run writes.
const OUTPUTS: [&str; 3] = ["timeseries.csv", "summary.json", "scenario.resolved.json"];

/// `E` may rise by this fraction of its largest magnitude between records before the run
/// counts as energy-increasing (integration error, not physics).
const ENERGY_TOLERANCE: f64 = 1e-9;

/// Returns whether the run ended without a fault event.
pub fn run(args: &Args) -> Result<bool, String> {
    // Validate everything before any file is written.
    let scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let duration = match args.duration {
        Some(d) if d.is_finite() && d > 0.0 => d,
        Some(d) => return Err(format!("--duration: {d} must be a finite number > 0")),
        None => scenario.duration,
    };
    // Default output: out/<scenario file stem> (a name from the file could leave out/).
    let stem = args
        .scenario
        .file_stem()
        .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
    let out = args.out.clone().unwrap_or_else(|| Path::new("out").join(stem));

    let started = Instant::now();
    let settled = scenario::settle(&scenario).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: cannot create: {e}", out.display()))?;
    // The three files belong together: an earlier run's must not outlive a failed write.
    for name in OUTPUTS {
        match std::fs::remove_file(out.join(name)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(format!("{}: cannot replace: {e}", out.join(name).display()));
            }
            _ => {}
        }
    }
    let progress = progress_bar(duration);
    let outcome = scenario::run(&scenario, &settled.state, duration, |t| {
        if let Some(bar) = &progress {
            bar.set_position((t * 1000.0) as u64);
        }
    });
    if let Some(bar) = &progress {
        bar.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();

    let record = &outcome.record;
    write_atomically(&out.join(OUTPUTS[0]), csv(&record.header, &record.values).as_bytes())?;
    let summary = summary(record, &outcome, &settled, wall);
    write_atomically(&out.join(OUTPUTS[1]), pretty(&summary).as_bytes())?;
    write_atomically(
        &out.join(OUTPUTS[2]),
        pretty(&resolved(&scenario, &settled, duration)).as_bytes(),
    )?;

    // On a terminal, one closing line; elsewhere only a fault is worth a line (scripts read
    // summary.json and the exit code).
    if std::io::stderr().is_terminal() || outcome.fault.is_some() {
        let fault = outcome
            .fault
            .as_ref()
            .map(|e| format!(", stopped by a fault: {e}"))
            .unwrap_or_default();
        eprintln!(
            "{}: IK residual {:.1e} m, {} s simulated in {wall:.2} s, final attitude error {:.3e} rad{fault}; wrote {}",
            scenario.name,
            scenario.grasp.residual,
            summary["simulated_time"],
            summary["final_attitude_error"].as_f64().unwrap_or(f64::NAN),
            out.display()
        );
    }
    Ok(outcome.fault.is_none())
}

/// A progress bar on a terminal, nothing otherwise.
fn progress_bar(duration: f64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new((duration * 1000.0) as u64);
    let style = indicatif::ProgressStyle::with_template(
        "{spinner} simulated {pos} / {len} ms [{bar:40}] {elapsed} (eta {eta})",
    )
    .map(|s| s.progress_chars("=> "));
    if let Ok(style) = style {
        bar.set_style(style);
    }
    Some(bar)
}

fn pretty(v: &Value) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string()) + "\n"
}

fn column_max_abs(record: &Record, name: &str) -> f64 {
    record.column(name).map_or(0.0, |c| c.fold(0.0, |m, x: f64| m.max(x.abs())))
}

fn summary(record: &Record, outcome: &scenario::RunOutcome, settled: &Settled, wall: f64) -> Value {
    let energy: Vec<f64> = record.column("E").map(|c| c.collect()).unwrap_or_default();
    let max_increase = energy.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let scale = energy.iter().fold(0.0, |m: f64, e| m.max(e.abs())).max(f64::MIN_POSITIVE);
    let last = |name: &str| record.column(name).and_then(|c| c.last());
    let simulated = last("t").unwrap_or(0.0);
    let fault = outcome.fault.as_ref().map(|e| {
        let kind = e.kind();
        // Fingers count from 1, as in the record's columns and the messages.
        json!({ "time": e.time(), "kind": kind, "finger": e.finger().map(|f| f + 1), "message": e.to_string() })
    });
    json!({
        "final_attitude_error": last("attitude_error"),
        "initial_attitude_error": record.column("attitude_error").and_then(|mut c| c.next()),
        "final_energy": energy.last(),
        "initial_energy": energy.first(),
        "energy_non_increasing": max_increase <= ENERGY_TOLERANCE * scale,
        "max_energy_increase": max_increase,
        "max_constraint_residual": column_max_abs(record, "constraint_residual"),
        "max_power_residual": column_max_abs(record, "power_residual"),
        "max_delta_lambda_mismatch": column_max_abs(record, "dl_mismatch"),
        "simulated_time": simulated,
        "rows": record.len(),
        "steps": outcome.steps,
        "wall_time_s": wall,
        // Settling and attitude control, both simulated, over the wall time of both.
        "realtime_ratio": (settled.duration + simulated) / wall.max(f64::MIN_POSITIVE),
        "settling": { "duration": settled.duration, "max_velocity": settled.max_velocity, "converged": settled.converged },
        "fault": fault,
    })
}

fn resolved(scenario: &Scenario, settled: &Settled, duration: f64) -> Value {
    let s = &settled.state;
    // The duration actually run (`--duration` overrides the file's).
    let mut parameters = scenario.resolved_spec();
    parameters["simulation"]["duration"] = json!(duration);
    let rows = |m: &nalgebra::Matrix3<f64>| -> Vec<[f64; 3]> {
        (0..3).map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]).collect()
    };
    json!({
        "scenario_file": scenario.path.display().to_string(),
        "urdf": std::fs::canonicalize(&scenario.urdf).unwrap_or_else(|_| scenario.urdf.clone()).display().to_string(),
        "parameters": parameters,
        "joint_names": scenario.system.model().joint_names().collect::<Vec<_>>(),
        "grasp_ik": {
            "q": scenario.grasp.q.as_slice(),
            "residual_m": scenario.grasp.residual,
            "iterations": scenario.grasp.iterations,
            "jacobian_singular_values": [scenario.grasp.jacobian_singular_values.0, scenario.grasp.jacobian_singular_values.1],
        },
        "initial_state": {
            "q": s.q.as_slice(),
            "v": s.v.as_slice(),
            "object_position": s.p_WO.as_slice(),
            "object_attitude": rows(&s.R_WO),
            "settling_duration": settled.duration,
        },
    })
}
