//! What a run says about itself: its `summary.json` ([`summarize`], softgrasp-record's
//! [`Summary`]) and `scenario.resolved.json` (every parameter and the initial state, to rerun
//! it).

use serde_json::{Value, json};
use softgrasp_record::{ENERGY_TOLERANCE, FaultSummary, SettlingSummary, SlipSummary, Summary};
use std::path::{Path, PathBuf};

use crate::{RunOutcome, Scenario, Settled};

/// The summary of a run of `scenario`, `outcome`, whose two phases took `wall_time_s` seconds.
pub fn summarize(scenario: &Scenario, outcome: &RunOutcome, wall_time_s: f64) -> Summary {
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
    let slip =
        |e: &crate::SlipEvent| SlipSummary { time: e.t, finger: e.finger + 1, margin: e.margin };
    let mut warnings = scenario.warnings.clone();
    if let (Some(e), softgrasp_spec::SlipPolicy::Warn) = (&s.first_slip, scenario.on_slip) {
        warnings.push(format!(
            "t = {} s: finger {} would slip (friction margin {} N); simulation.on_slip = \"stop\" ends the run there",
            softgrasp_message::Num(e.t),
            e.finger + 1,
            softgrasp_message::Num(e.margin)
        ));
    }
    Summary {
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
        let summary = summarize(&scenario, &outcome, 0.0);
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
