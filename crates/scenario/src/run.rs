//! Running a scenario: the optional settling phase, then attitude control, recorded.

use crate::{Integration, Record, Scenario, ScenarioError};
use sim::{Diagnostics, Integrator, SimError, State, System, Workspace};

/// The state attitude control starts from.
#[derive(Debug, Clone)]
pub struct Settled {
    pub state: State,
    /// How long the settling phase ran, s (0 without one).
    pub duration: f64,
    /// `‖v‖∞` at its end.
    pub max_velocity: f64,
    /// Whether the velocities fell below the tolerance (true without a settling phase).
    pub converged: bool,
}

/// Advance `state` from `t0` to `t1` with the scenario's integrator, calling `observe` at
/// `t0` and after every step (fixed step) or every `interval` (adaptive). Returns the steps.
fn advance<F: FnMut(f64, &State, &Workspace)>(
    system: &System,
    integration: &Integration,
    (ws, integ): (&mut Workspace, &mut Integrator),
    state: &mut State,
    (t0, t1, interval): (f64, f64, f64),
    observe: F,
) -> Result<usize, SimError> {
    match integration {
        Integration::Rk4 { step } => {
            let t = sim::simulate(system, ws, integ, state, t0, t1, *step, 1, observe)?;
            Ok(((t - t0) / step).round() as usize)
        }
        Integration::Adaptive(settings) => {
            sim::simulate_adaptive(system, ws, integ, state, t0, t1, settings, interval, observe)
                .map(|(_, steps)| steps)
        }
    }
}

/// The settling phase (grasp controller alone, damping scaled) until `‖v‖∞` falls below the
/// tolerance or the maximum duration passes; without one, the IK state.
pub fn settle(scenario: &Scenario) -> Result<Settled, ScenarioError> {
    let Some(spec) = scenario.settle() else {
        return Ok(Settled {
            state: scenario.initial.clone(),
            duration: 0.0,
            max_velocity: 0.0,
            converged: true,
        });
    };
    let fail = |e: SimError| ScenarioError::Invalid {
        file: scenario.path.display().to_string(),
        field: "initial.settle".into(),
        reason: crate::error::one_line(&format!("the settling phase failed: {e}")),
    };
    let system = scenario
        .system
        .clone()
        .with_controller(scenario.settling_controller(spec)?)
        .map_err(fail)?;
    let (mut ws, mut integ) = (Workspace::new(&system), Integrator::new(&system));
    let mut state = scenario.initial.clone();
    // Check about every 10 ms, a whole number of fixed steps.
    let chunk = match scenario.integration {
        Integration::Rk4 { step } => step * (0.01 / step).ceil(),
        Integration::Adaptive(_) => 0.01,
    };
    let mut t = 0.0;
    // Up to the maximum duration, to rounding of the step grid.
    while t < spec.max_duration - 1e-9 * chunk {
        let t1 = (t + chunk).min(spec.max_duration);
        let steps = advance(
            &system,
            &scenario.integration,
            (&mut ws, &mut integ),
            &mut state,
            (t, t1, chunk),
            |_, _, _| {},
        )
        .map_err(fail)?;
        // Fixed steps end on the step grid, which may pass t1 by less than a step.
        t = match scenario.integration {
            Integration::Rk4 { step } => t + steps as f64 * step,
            Integration::Adaptive(_) => t1,
        };
        if state.v.amax() < spec.velocity_tolerance {
            break;
        }
    }
    let max_velocity = state.v.amax();
    Ok(Settled {
        state,
        duration: t,
        max_velocity,
        converged: max_velocity < spec.velocity_tolerance,
    })
}

/// What a run produced: the record up to its end or its fault.
#[derive(Debug)]
pub struct RunOutcome {
    pub record: Record,
    /// Integration steps taken (for an adaptive run stopped by a fault: records reached).
    pub steps: usize,
    /// The fault event that stopped the run early, if any.
    pub fault: Option<SimError>,
}

/// Attitude control from `start` for `duration` seconds, recorded at the scenario's rate;
/// `progress(t)` is called at every recorded time.
pub fn run(
    scenario: &Scenario,
    start: &State,
    duration: f64,
    mut progress: impl FnMut(f64),
) -> RunOutcome {
    let system = &scenario.system;
    let (mut ws, mut integ) = (Workspace::new(system), Integrator::new(system));
    // Room for the rows up front (bounded: a longer record grows as it goes).
    let rows =
        ((duration / scenario.record_interval).ceil() as usize).saturating_add(2).min(1 << 20);
    let mut record = Record::new(system, rows);
    let mut diag = Diagnostics::new(system);
    let mut state = start.clone();
    // Rows at multiples of the record interval and at the end; energy balance at every step.
    let interval = scenario.record_interval;
    let (mut rows_done, mut observed) = (0usize, 0usize);
    let eps = 1e-9 * interval;
    let result = advance(
        system,
        &scenario.integration,
        (&mut ws, &mut integ),
        &mut state,
        (0.0, duration, interval),
        |t, s, ws| {
            // The energy balance at every step; Δλ and the rest only for rows.
            sim::compute_energy(system, ws, s, t, &mut diag);
            record.observe(&diag);
            observed += 1;
            if t >= rows_done as f64 * interval - eps || t >= duration - eps {
                sim::compute_diagnostics(system, ws, s, t, &mut diag);
                record.push(system, s, ws, &diag);
                rows_done = (t / interval + 1e-9).floor() as usize + 1;
                progress(t);
            }
        },
    );
    match result {
        Ok(steps) => RunOutcome { record, steps, fault: None },
        // Fixed steps: one observation at the start and one after each completed step.
        Err(e) => RunOutcome { record, steps: observed.saturating_sub(1), fault: Some(e) },
    }
}
