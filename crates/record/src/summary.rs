//! `summary.json`, typed: what a run says about itself (read back by the viewer, the figures
//! and the report).

use serde::{Deserialize, Serialize};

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
    /// The scenario's warnings and the run's (a contact that would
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
    /// `"ContactLost"`, `"OutsideFace"`, `"SingularKkt"`, … (the simulator's error kind).
    pub kind: String,
    /// The finger, from 1; absent for events of the whole system.
    pub finger: Option<usize>,
    /// `"settling"` or `"attitude_control"`.
    pub phase: String,
    /// The error message (the `Display` of the `SimError`).
    pub message: String,
}
