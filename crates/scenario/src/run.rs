//! Running a scenario: the optional settling phase, then attitude control, recorded.

use std::ops::ControlFlow;

use crate::{Record, Scenario};
use softgrasp_control::{Controller, PaperController};
use softgrasp_sim::{Diagnostics, Fault, Integration, SimError, Simulator, State, System};
use softgrasp_spec::{SettleSpec, SlipPolicy};

/// The state attitude control starts from.
#[derive(Debug, Clone)]
pub struct Settled {
    /// The state at the settling phase's end (the IK state, at rest, without one).
    pub state: State,
    /// How long the settling phase ran, s (0 without one).
    pub duration: f64,
    /// `‖v‖∞` at its end.
    pub max_velocity: f64,
    /// Whether the velocities fell below the tolerance (true without a settling phase).
    pub converged: bool,
    /// Whether `stop` ended the settling phase early (the run then stops before attitude
    /// control).
    pub interrupted: bool,
}

/// Which part of a run a fault event stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// The optional settling phase before attitude control.
    Settling,
    /// Attitude control, the recorded phase.
    AttitudeControl,
}

impl Phase {
    /// `"settling"` or `"attitude_control"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Settling => "settling",
            Self::AttitudeControl => "attitude_control",
        }
    }
}

/// What a run produced: the record up to its end, its fault or its interruption.
pub struct RunOutcome {
    /// The rows of attitude control and their statistics.
    pub record: Record,
    /// The settling phase's end (the IK state if it faulted).
    pub settled: Settled,
    /// Integration steps of attitude control.
    pub steps: usize,
    /// The fault event that stopped the run early, and in which phase.
    pub fault: Option<(Phase, SimError)>,
    /// Whether `stop` or `progress` stopped the run early.
    pub interrupted: bool,
}

/// The step limit of each phase.
fn step_limit(scenario: &Scenario) -> usize {
    usize::try_from(scenario.max_steps).unwrap_or(usize::MAX)
}

/// Asked at every integration step whether to stop (a signal's flag, for instance): `true`
/// ends the run after the step under way.
pub type Stop<'a> = &'a dyn Fn() -> bool;

fn until(stop: Stop) -> ControlFlow<()> {
    if stop() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
}

/// Everything the settling phase reads, and nothing else: the system without what only
/// attitude control uses (the disturbances, on its clock; the sensor, which feeds the attitude
/// term; the friction coefficients, for its slip margins), the settling controller and
/// settings, the IK state, the integrator and the step limit. A sweep shares one settling
/// phase between runs whose problems have the same `Debug` text (by its digest): a field
/// settling reads is a field of this type, so no such key can leave one out (every type in it
/// derives `Debug`, which prints every field, each number to its last digit).
#[derive(Debug)]
pub(crate) struct SettlingProblem<'s> {
    system: System,
    controller: &'s PaperController,
    spec: &'s SettleSpec,
    initial: &'s State,
    integration: Integration,
    step_limit: usize,
}

impl<'s> SettlingProblem<'s> {
    /// The settling phase of `scenario`, if it has one.
    pub(crate) fn of(scenario: &'s Scenario) -> Result<Option<Self>, SimError> {
        let Some((spec, controller)) = scenario.settling() else { return Ok(None) };
        let system = scenario.system.clone().with_disturbances(Vec::new())?;
        let system = system.without_sensor().without_friction();
        Ok(Some(Self {
            system,
            controller,
            spec,
            initial: &scenario.initial,
            integration: scenario.settling_integration,
            step_limit: step_limit(scenario),
        }))
    }

    /// Settles: until `‖v‖∞` falls below the tolerance or the maximum duration passes, or
    /// `stop` says so. `Err` holds the fault event that ended it.
    pub(crate) fn solve(self, stop: Stop) -> Result<Settled, SimError> {
        let Self { system, controller, spec, initial, integration, step_limit } = self;
        let mut sim =
            Simulator::new(system, controller.clone(), integration, initial.clone(), 0.0)?
                .with_step_limit(step_limit);
        // Check about every 10 ms, a whole number of fixed steps.
        let chunk = integration.fixed_step().map_or(0.01, |step| step * (0.01 / step).ceil());
        // Up to the maximum duration, to rounding of the step grid.
        let mut interrupted = false;
        while sim.t() < spec.max_duration - 1e-9 * chunk {
            let t1 = (sim.t() + chunk).min(spec.max_duration);
            interrupted = !sim.run_until(t1, |_| until(stop))?;
            if interrupted || sim.state().v.amax() < spec.velocity_tolerance {
                break;
            }
        }
        let max_velocity = sim.state().v.amax();
        Ok(Settled {
            state: sim.state().clone(),
            duration: sim.t(),
            max_velocity,
            converged: max_velocity < spec.velocity_tolerance,
            interrupted,
        })
    }
}

/// The state of a scenario without a settling phase: the IK state, at rest.
fn unsettled(scenario: &Scenario) -> Settled {
    Settled {
        state: scenario.initial.clone(),
        duration: 0.0,
        max_velocity: 0.0,
        converged: true,
        interrupted: false,
    }
}

/// The settling phase (grasp controller alone, damping scaled) until `‖v‖∞` falls below the
/// tolerance or the maximum duration passes, or `stop` says so; without one, the IK state.
/// `Err` holds the fault event that ended it.
pub fn settle(scenario: &Scenario, stop: Stop) -> Result<Settled, SimError> {
    match SettlingProblem::of(scenario)? {
        Some(problem) => problem.solve(stop),
        None => Ok(unsettled(scenario)),
    }
}

/// The settling phase, then attitude control for `duration` seconds, recorded into `record`
/// at the scenario's rate (made for the scenario's system and controller, in memory or
/// streamed). `stop`, asked at every integration step, ends the run after the step under
/// way, with a row of that state, marked interrupted.
/// `progress(t)` is called at every recorded time and may stop the run with
/// `ControlFlow::Break` (it then ends at that row, marked interrupted).
pub fn run(
    scenario: &Scenario,
    duration: f64,
    record: Record,
    stop: Stop,
    progress: impl FnMut(f64) -> ControlFlow<()>,
) -> RunOutcome {
    run_settled(scenario, settle(scenario, stop), duration, record, stop, progress)
}

/// [`run`] from the outcome of a settling phase done before ([`settle`]; a sweep shares one
/// between runs that differ only in what settling does not use).
pub fn run_settled(
    scenario: &Scenario,
    settled: Result<Settled, SimError>,
    duration: f64,
    record: Record,
    stop: Stop,
    progress: impl FnMut(f64) -> ControlFlow<()>,
) -> RunOutcome {
    let controller = scenario.controller.clone();
    run_settled_with(scenario, settled, controller, duration, record, stop, progress)
}

/// [`run_settled`] with another controller for attitude control (the settling phase is the
/// scenario's, as [`settle`] does it); `record` made for the scenario's system and
/// `controller`.
pub fn run_settled_with<C: Controller>(
    scenario: &Scenario,
    settled: Result<Settled, SimError>,
    controller: C,
    duration: f64,
    mut record: Record,
    stop: Stop,
    mut progress: impl FnMut(f64) -> ControlFlow<()>,
) -> RunOutcome {
    let settled = match settled {
        // Stopped while settling: no attitude control, no row.
        Ok(settled) if settled.interrupted => {
            return RunOutcome { record, settled, steps: 0, fault: None, interrupted: true };
        }
        Ok(settled) => settled,
        Err(e) => {
            let settled = Settled {
                state: scenario.initial.clone(),
                duration: e.as_fault().map_or(0.0, |(t, _)| t),
                max_velocity: f64::NAN,
                converged: false,
                interrupted: false,
            };
            let fault = Some((Phase::Settling, e));
            return RunOutcome { record, settled, steps: 0, fault, interrupted: false };
        }
    };
    let system = scenario.system.clone();
    let start = settled.state.clone();
    let sim = Simulator::new(system, controller, scenario.integration, start, 0.0)
        .and_then(|s| s.with_sample_interval(scenario.record_interval))
        .map(|s| s.with_step_limit(step_limit(scenario)));
    let mut sim = match sim {
        Ok(sim) => sim,
        Err(e) => {
            let fault = Some((Phase::AttitudeControl, e));
            return RunOutcome { record, settled, steps: 0, fault, interrupted: false };
        }
    };
    let mut diag = Diagnostics::new(sim.system(), sim.controller());
    // Rows at multiples of the record interval and at the end; energy balance at every step.
    let interval = scenario.record_interval;
    let eps = 1e-9 * interval;
    let mut rows_done = 0usize;
    let mut interrupted = false;
    let mut slipped = None;
    let stop_on_slip = scenario.on_slip == SlipPolicy::Stop;
    let mut observe = |sim: &Simulator<C>| {
        let (t, state, ws) = (sim.t(), sim.state(), sim.workspace());
        // The energy balance and the friction at every step; Δλ and the rest only for rows.
        softgrasp_sim::compute_energy(sim.system(), ws, sim.controller(), state, t, &mut diag);
        softgrasp_sim::compute_friction(sim.system(), ws, &mut diag);
        record.observe(&diag);
        // A contact that would slip ends the run here, with this state's row, if so asked.
        if stop_on_slip && slipped.is_none() {
            slipped = record.stats().first_slip;
        }
        let stopped = until(stop).is_break();
        let due = t >= rows_done as f64 * interval - eps || t >= duration - eps;
        if stopped || slipped.is_some() || due {
            softgrasp_sim::compute_diagnostics(
                sim.system(),
                ws,
                sim.controller(),
                state,
                t,
                &mut diag,
            );
            record.push(sim.system(), sim.controller(), state, ws, &diag);
            rows_done = (t / interval + 1e-9).floor() as usize + 1;
            if slipped.is_some() {
                return ControlFlow::Break(());
            }
            if stopped || progress(t).is_break() || record.failed() {
                interrupted = true;
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    };
    let result = match observe(&sim) {
        ControlFlow::Break(()) => Ok(false),
        ControlFlow::Continue(()) => sim.run_until(duration, observe),
    };
    let steps = sim.steps();
    let slip_fault = slipped.map(|e| SimError::Fault {
        t: e.t,
        source: Fault::WouldSlip { finger: e.finger, margin: e.margin },
    });
    let fault = result.err().or(slip_fault).map(|e| (Phase::AttitudeControl, e));
    RunOutcome { record, settled, steps, fault, interrupted }
}
