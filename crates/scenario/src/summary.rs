//! What a run says about itself: `summary.json` (typed, read back by the figure and report
//! code) and `scenario.resolved.json` (every parameter and the initial state, to rerun it).

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

use crate::{RunOutcome, Scenario, Settled};

/// `E` may rise by this fraction of its largest magnitude between rows before the run counts
/// as energy-increasing (integration error, not physics).
pub const ENERGY_TOLERANCE: f64 = 1e-9;

/// `summary.json` (docs/outputs.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Attitude error at the first and the last row, rad (absent for a controller without a
    /// desired attitude, or without rows).
    pub initial_attitude_error: Option<f64>,
    /// Attitude error at the last row, rad (absent when `initial_attitude_error` is).
    pub final_attitude_error: Option<f64>,
    /// The largest attitude error of any row, rad.
    #[serde(default)]
    pub max_attitude_error: Option<f64>,
    /// `E` at the first and the last row, J.
    pub initial_energy: Option<f64>,
    /// `E` at the last row, J (absent without rows).
    pub final_energy: Option<f64>,
    /// No rise of `E` between rows above [`ENERGY_TOLERANCE`] of its largest magnitude.
    pub energy_non_increasing: bool,
    /// The largest rise of `E` between consecutive rows, J.
    pub max_energy_increase: f64,
    /// The largest `constraint_residual` (`‖A v‖₂`) of any row, m/s.
    pub max_constraint_residual: f64,
    /// The largest `power_residual` of any row, W.
    pub max_power_residual: f64,
    /// Largest Δλ mismatch (the paper's law only).
    pub max_delta_lambda_mismatch: Option<f64>,
    /// Time of the last row, s.
    pub simulated_time: f64,
    /// Rows of `timeseries.csv`.
    pub rows: usize,
    /// Integration steps of attitude control.
    pub steps: usize,
    /// Wall time of settling and attitude control, s.
    pub wall_time_s: f64,
    /// Simulated time (settling included) over wall time (at least 1 ns, the clock's
    /// resolution, so that the ratio is finite and JSON holds a number).
    pub realtime_ratio: f64,
    /// The settling phase.
    pub settling: SettlingSummary,
    /// The fault event that stopped the run, if any.
    pub fault: Option<FaultSummary>,
    /// Whether the run was stopped from outside (a signal) before its end.
    pub interrupted: bool,
    /// The largest `|(λ_X, λ_Z)| / f` over every step and finger: the smallest friction
    /// coefficient that holds every contact of this run; absent where a contact had a
    /// tangential force and no normal force (no coefficient holds it).
    #[serde(default)]
    pub friction_needed: Option<f64>,
    /// With friction coefficients: the smallest slip margin `μ f - |(λ_X, λ_Z)|` of the run.
    #[serde(default)]
    pub min_slip_margin: Option<SlipSummary>,
    /// The scenario's warnings ([`Scenario::warnings`]) and the run's (a contact that would
    /// slip), one line each.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// A slip margin of a [`Summary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlipSummary {
    /// s.
    pub time: f64,
    /// From 1.
    pub finger: usize,
    /// N.
    pub margin: f64,
}

/// The settling phase of a [`Summary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SettlingSummary {
    /// How long it ran, s (0 without one).
    pub duration: f64,
    /// `‖v‖∞` at its end (absent when it faulted).
    pub max_velocity: Option<f64>,
    /// Whether the velocities fell below `initial.settle.velocity_tolerance` (true without a
    /// settling phase).
    pub converged: bool,
}

/// A fault event of a [`Summary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultSummary {
    /// Time of the event (in its phase's clock), s; absent for a setup error.
    pub time: Option<f64>,
    /// `"ContactLost"`, `"OutsideFace"`, `"SingularKkt"`, … ([`softgrasp_sim::SimError::kind`]).
    pub kind: String,
    /// The finger, from 1; absent for events of the whole system.
    pub finger: Option<usize>,
    /// `"settling"` or `"attitude_control"`.
    pub phase: String,
    /// The error message (the `Display` of the `SimError`).
    pub message: String,
}

impl Summary {
    /// The summary of a run of `scenario`, `outcome`, whose two phases took `wall_time_s`
    /// seconds.
    pub fn new(scenario: &Scenario, outcome: &RunOutcome, wall_time_s: f64) -> Self {
        let s = outcome.record.stats();
        let simulated = s.last_t.unwrap_or(0.0);
        let scale = s.max_abs_energy.max(f64::MIN_POSITIVE);
        let fault = outcome.fault.as_ref().map(|(phase, e)| {
            let event = e.as_fault();
            FaultSummary {
                time: event.map(|(t, _)| t),
                kind: e.kind().to_string(),
                // Fingers count from 1, as in the record's columns and the messages.
                finger: event.and_then(|(_, f)| f.finger()).map(|i| i + 1),
                phase: phase.name().to_string(),
                message: e.to_string(),
            }
        });
        let settled = &outcome.settled;
        let slip = |e: &crate::SlipEvent| SlipSummary {
            time: e.t,
            finger: e.finger + 1,
            margin: e.margin,
        };
        let mut warnings = scenario.warnings.clone();
        if let (Some(e), crate::SlipPolicy::Warn) = (&s.first_slip, scenario.on_slip) {
            warnings.push(format!(
                "t = {} s: finger {} would slip (friction margin {} N); simulation.on_slip = \"stop\" ends the run there",
                softgrasp_message::Num(e.t),
                e.finger + 1,
                softgrasp_message::Num(e.margin)
            ));
        }
        Self {
            initial_attitude_error: s.first_attitude_error,
            final_attitude_error: s.last_attitude_error,
            max_attitude_error: s.max_attitude_error,
            initial_energy: s.first_energy,
            final_energy: s.last_energy,
            energy_non_increasing: s.max_energy_increase <= ENERGY_TOLERANCE * scale,
            max_energy_increase: s.max_energy_increase,
            max_constraint_residual: s.max_constraint_residual,
            max_power_residual: s.max_power_residual,
            max_delta_lambda_mismatch: s.max_delta_lambda_mismatch,
            simulated_time: simulated,
            rows: s.rows,
            steps: outcome.steps,
            wall_time_s,
            realtime_ratio: (settled.duration + simulated) / wall_time_s.max(1e-9),
            settling: SettlingSummary {
                duration: settled.duration,
                max_velocity: settled.max_velocity.is_finite().then_some(settled.max_velocity),
                converged: settled.converged,
            },
            fault,
            interrupted: outcome.interrupted,
            friction_needed: s.max_friction_needed.is_finite().then_some(s.max_friction_needed),
            min_slip_margin: s.min_slip_margin.as_ref().map(slip),
            warnings,
        }
    }
}

/// `scenario.resolved.json` written into `run_dir`: every parameter after defaults (the
/// duration actually run) and the initial state after the grasp IK and any settling phase.
/// The scenario file and the URDF are named relative to `run_dir` (no local absolute path in
/// a file to be shared; the run directory and the robot move together).
pub fn resolved(scenario: &Scenario, settled: &Settled, duration: f64, run_dir: &Path) -> Value {
    let s = &settled.state;
    let mut parameters = scenario.resolved_spec();
    parameters["simulation"]["duration"] = json!(duration);
    let rows = |m: &nalgebra::Matrix3<f64>| -> Vec<[f64; 3]> {
        (0..3).map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]).collect()
    };
    let shown = |path: &Path| relative_to(path, run_dir).display().to_string();
    let grasp = &scenario.grasp;
    json!({
        "scenario_file": shown(&scenario.path),
        "urdf": shown(&scenario.urdf),
        "parameters": parameters,
        "joint_names": scenario.system.model().joint_names().collect::<Vec<_>>(),
        "grasp_ik": {
            "q": grasp.q.as_slice(),
            "residual_m": grasp.residual,
            "iterations": grasp.iterations,
            "jacobian_singular_values": [grasp.jacobian_singular_values.0, grasp.jacobian_singular_values.1],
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

/// `path` as seen from the directory `from` (which need not exist yet; its parent must):
/// `../` for each component of `from` past the common prefix, then the rest of `path`. Either
/// made absolute and free of links first; `path` as it is when that fails.
fn relative_to(path: &Path, from: &Path) -> PathBuf {
    let absolute = |p: &Path| -> Option<PathBuf> {
        match (std::fs::canonicalize(p), p.parent(), p.file_name()) {
            (Ok(p), _, _) => Some(p),
            // A directory about to be made: its parent made canonical.
            (Err(_), Some(parent), Some(name)) => {
                let parent = if parent.as_os_str().is_empty() { Path::new(".") } else { parent };
                Some(std::fs::canonicalize(parent).ok()?.join(name))
            }
            _ => None,
        }
    };
    let (Some(path_abs), Some(from_abs)) = (absolute(path), absolute(from)) else {
        return path.to_path_buf();
    };
    let (to, from): (Vec<_>, Vec<_>) =
        (path_abs.components().collect(), from_abs.components().collect());
    let common = to.iter().zip(&from).take_while(|(a, b)| a == b).count();
    let mut relative: PathBuf = from[common..].iter().map(|_| "..").collect();
    relative.extend(&to[common..]);
    relative
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ops::ControlFlow;

    /// A run timed at 0 s (a clock too coarse to see it) still writes a number, which JSON can
    /// hold (an infinite ratio would be written `null` and the summary could not be read back).
    #[test]
    fn a_run_timed_at_zero_seconds_has_a_finite_realtime_ratio() {
        let scenario = crate::Scenario::load("../../scenarios/paper.toml").unwrap();
        let record = crate::Record::new(&scenario.system, &scenario.controller);
        let outcome = crate::run(&scenario, 0.05, record, &|| false, |_| ControlFlow::Continue(()));
        let summary = Summary::new(&scenario, &outcome, 0.0);
        // 0.05 s of control (no settling), over 1 ns.
        assert_eq!(summary.settling.duration, 0.0);
        assert!(
            (summary.realtime_ratio - 0.05e9).abs() <= 1e-12 * 0.05e9,
            "{}",
            summary.realtime_ratio
        );
        let json = serde_json::to_value(&summary).unwrap();
        assert_eq!(json["realtime_ratio"].as_f64(), Some(summary.realtime_ratio));
    }
}
