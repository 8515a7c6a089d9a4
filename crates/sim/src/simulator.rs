//! The [`Simulator`]: a system, its controller, the state and the integrator in one value,
//! stepped like MuJoCo's `mj_step(m, d)`.

use std::ops::ControlFlow;

use softgrasp_control::Controller;

use crate::integrate::{DORMAND_PRINCE, RK4, Stepper};
use crate::rosenbrock::{Linear, ROS34PW2};
use crate::{Fault, SimError, State, System, Workspace};

/// How time advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integration {
    /// Classical fourth-order Runge-Kutta with a fixed step, s.
    Rk4 {
        /// The time step, s.
        step: f64,
    },
    /// Dormand-Prince 5(4) with error control.
    DormandPrince(AdaptiveSettings),
    /// The linearly implicit ROS34PW2 (a Rosenbrock-W method of order 3, L-stable) with a
    /// fixed step, s: stable at steps far past RK4's limit on stiff damping (fast real
    /// eigenvalues, as a settling phase's raised damping gives); on lightly damped contact
    /// vibration it damps the vibration and loses to RK4 (docs/performance.md). Its Jacobian
    /// comes from forward differences (`2(n+6)` evaluations) every `jacobian_steps` steps (at
    /// least 1), and after [`Simulator::set_state`] or [`Simulator::controller_mut`], and is
    /// reused in between.
    Rosenbrock {
        /// The time step, s.
        step: f64,
        /// The steps between Jacobian updates (at least 1).
        jacobian_steps: usize,
    },
}

/// Error control of [`Integration::DormandPrince`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (rad, m, rad/s, m/s alike).
    pub atol: f64,
    /// First trial step, s.
    pub h_initial: f64,
    /// Smallest step before the run fails, s.
    pub h_min: f64,
    /// Largest step, s.
    pub h_max: f64,
}

impl Default for AdaptiveSettings {
    /// `rtol = 1e-8`, `atol = 1e-10`, steps from `1e-4` within `[1e-12, 1e-2]` s.
    fn default() -> Self {
        Self { rtol: 1e-8, atol: 1e-10, h_initial: 1e-4, h_min: 1e-12, h_max: 1e-2 }
    }
}

impl Integration {
    /// The longest step it takes, s.
    pub fn longest_step(&self) -> f64 {
        match self {
            Self::Rk4 { step } | Self::Rosenbrock { step, .. } => *step,
            Self::DormandPrince(s) => s.h_max,
        }
    }

    /// The step of a fixed-step method, `None` for the adaptive one.
    pub fn fixed_step(&self) -> Option<f64> {
        match self {
            Self::Rk4 { step } | Self::Rosenbrock { step, .. } => Some(*step),
            Self::DormandPrince(_) => None,
        }
    }

    /// The same method at a fixed step `step` (the adaptive one becomes RK4).
    pub fn at_step(&self, step: f64) -> Self {
        match *self {
            Self::Rosenbrock { jacobian_steps, .. } => Self::Rosenbrock { step, jacobian_steps },
            Self::Rk4 { .. } | Self::DormandPrince(_) => Self::Rk4 { step },
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        let positive: &[(&'static str, f64)] = match self {
            Self::Rk4 { step } => &[("time step", *step)],
            Self::Rosenbrock { step, jacobian_steps } => {
                &[("time step", *step), ("Jacobian interval in steps", *jacobian_steps as f64)]
            }
            Self::DormandPrince(s) => &[
                ("rtol", s.rtol),
                ("h_initial", s.h_initial),
                ("h_min", s.h_min),
                ("h_max", s.h_max),
            ],
        };
        for &(name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidParameter { name, value, expected: "finite, > 0" });
            }
        }
        // atol = 0 would make the error of a zero state component 0/0.
        if let Self::DormandPrince(s) = self
            && !(s.atol.is_finite() && s.atol > 0.0 && s.h_min <= s.h_max)
        {
            return Err(SimError::InvalidParameter {
                name: "atol or h_min",
                value: s.atol,
                expected: "atol finite and > 0, h_min <= h_max",
            });
        }
        Ok(())
    }
}

/// A closed-loop simulation: the [`System`], its controller, the state and time, and the
/// integrator with every buffer it needs, preallocated.
///
/// After construction and after every step the [`Workspace`] holds the evaluation at the
/// current state (accelerations, multipliers, contacts, torques), so a caller can record it
/// without evaluating again. A step that fails leaves state and time unchanged and reports
/// the fault event ([`SimError::Fault`]) with its time; the workspace then holds the failed
/// evaluation until the next successful one.
///
/// Fixed steps run on the grid `t_start + k h` of each [`Simulator::run_until`] call; adaptive
/// steps are shortened to land on the end time and on every multiple of the sample interval
/// ([`Simulator::with_sample_interval`]), where a caller records.
pub struct Simulator<C> {
    stepper: Stepper<C>,
    integration: Integration,
    state: State,
    /// The adaptive method's trial state.
    trial: State,
    /// The Rosenbrock method's Jacobian, factors and stage buffers.
    linear: Option<Linear>,
    t: f64,
    /// Steps taken since construction.
    steps: usize,
    /// The adaptive method's next trial step.
    h: f64,
    sample_interval: Option<f64>,
    /// Steps after which a step fails with [`Fault::StepLimit`].
    step_limit: usize,
}

impl<C: Controller> Simulator<C> {
    /// A simulation of `system` under `controller` from `state` at time `t`, evaluated there.
    ///
    /// Errors: bad integration settings or state sizes, and a fault event at the start state.
    pub fn new(
        system: System,
        controller: C,
        integration: Integration,
        state: State,
        t: f64,
    ) -> Result<Self, SimError> {
        integration.validate()?;
        if let Some(sensor) = system.sensor() {
            let in_flight = crate::sensor::samples_in_flight(sensor, integration.longest_step());
            if !in_flight.is_finite() || in_flight > crate::sensor::MAX_SAMPLES_IN_FLIGHT {
                return Err(SimError::InvalidParameter {
                    name: "sensor samples in flight, (latency + longest step) x rate",
                    value: in_flight,
                    expected: "<= 1e6",
                });
            }
        }
        if !t.is_finite() {
            let (name, expected) = ("start time", "finite");
            return Err(SimError::InvalidParameter { name, value: t, expected });
        }
        let h = match integration {
            Integration::Rk4 { step } | Integration::Rosenbrock { step, .. } => step,
            Integration::DormandPrince(s) => s.h_initial.min(s.h_max),
        };
        let linear = matches!(integration, Integration::Rosenbrock { .. })
            .then(|| Linear::new(2 * system.n_generalized()));
        let mut sim = Self {
            stepper: Stepper::new(system, controller),
            integration,
            trial: state.clone(),
            linear,
            state,
            t,
            steps: 0,
            h,
            sample_interval: None,
            step_limit: usize::MAX,
        };
        sim.stepper.ws.start_sensor(t, &sim.state.R_WO, integration.longest_step());
        sim.stepper.evaluate(&sim.state, t)?;
        Ok(sim)
    }

    /// Adaptive steps also land on every multiple of `interval` (s) after the start of each
    /// [`Simulator::run_until`]; fixed steps are unaffected.
    pub fn with_sample_interval(mut self, interval: f64) -> Result<Self, SimError> {
        if !(interval.is_finite() && interval > 0.0) {
            return Err(SimError::InvalidParameter {
                name: "sample interval",
                value: interval,
                expected: "finite, > 0",
            });
        }
        self.sample_interval = Some(interval);
        Ok(self)
    }

    /// At most `limit` steps (since construction): the next one fails with
    /// [`Fault::StepLimit`], an adaptive run's bound on work however small its steps get.
    pub fn with_step_limit(mut self, limit: usize) -> Self {
        self.step_limit = limit;
        self
    }

    /// The time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The system.
    pub fn system(&self) -> &System {
        &self.stepper.system
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.stepper.controller
    }

    /// The controller, to change its settings between steps (the Rosenbrock method then
    /// recomputes its Jacobian at the next step).
    pub fn controller_mut(&mut self) -> &mut C {
        self.invalidate_jacobian();
        &mut self.stepper.controller
    }

    /// The evaluation at the current state.
    pub fn workspace(&self) -> &Workspace {
        &self.stepper.ws
    }

    /// The integration method.
    pub fn integration(&self) -> &Integration {
        &self.integration
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Puts the simulation at `state` and time `t`, starts the attitude sensor (if any) over
    /// there, and evaluates. On an error the simulation keeps its previous state (the sensor
    /// has started over all the same).
    pub fn set_state(&mut self, state: &State, t: f64) -> Result<(), SimError> {
        state.check_dimensions(self.state.q.len())?;
        self.stepper.ws.start_sensor(t, &state.R_WO, self.integration.longest_step());
        self.stepper.evaluate(state, t)?;
        self.invalidate_jacobian();
        self.state.copy_from(state);
        self.t = t;
        Ok(())
    }

    /// Evaluates at the current state again (after a change of the controller's settings).
    pub fn evaluate(&mut self) -> Result<(), SimError> {
        self.stepper.evaluate(&self.state, self.t)
    }

    /// One step: of the fixed size, or the next accepted adaptive step (at most up to `t_max`).
    pub fn step(&mut self) -> Result<(), SimError> {
        match self.integration {
            Integration::Rk4 { step } | Integration::Rosenbrock { step, .. } => {
                self.fixed_step(step, self.t + step)
            }
            Integration::DormandPrince(s) => self.adaptive_step(&s, f64::INFINITY),
        }
    }

    /// Steps until `t_end`, calling `observe(self)` after every step (the workspace then holds
    /// the evaluation at the new state); `observe` may stop the run early with
    /// `ControlFlow::Break`. Returns whether the run reached `t_end`. Fixed steps are
    /// `ceil(|t_end - t| / h)` steps of `±h` (the last one may pass `t_end` by less than a
    /// step; an end time in the past integrates backwards); adaptive steps go forward only.
    pub fn run_until(
        &mut self,
        t_end: f64,
        mut observe: impl FnMut(&Self) -> ControlFlow<()>,
    ) -> Result<bool, SimError> {
        let t_start = self.t;
        match self.integration {
            Integration::Rk4 { step } | Integration::Rosenbrock { step, .. } => {
                // Backwards too (an end time before the start), with steps of -h.
                let h = if t_end >= t_start { step } else { -step };
                let steps = ((t_end - t_start) / h - 1e-9).ceil().max(0.0) as usize;
                for k in 0..steps {
                    self.fixed_step(h, t_start + (k + 1) as f64 * h)?;
                    if observe(self).is_break() {
                        return Ok(false);
                    }
                }
            }
            Integration::DormandPrince(s) => {
                let eps = 1e-12 * (t_end - t_start).abs().max(1.0);
                let mut samples = 1usize;
                while self.t < t_end - eps {
                    let next_sample = self
                        .sample_interval
                        .map_or(f64::INFINITY, |dt| t_start + samples as f64 * dt);
                    let t_max = next_sample.min(t_end);
                    self.adaptive_step(&s, t_max)?;
                    if self.t >= next_sample - eps {
                        samples += 1;
                    }
                    if observe(self).is_break() {
                        return Ok(false);
                    }
                }
            }
        }
        Ok(true)
    }

    /// One fixed step of `h` (exactly: not `t_next - t`, which carries the clock's
    /// rounding), to the time `t_next` on the step grid, then the evaluation there (the first
    /// stage of the next step, and what an observer records).
    fn fixed_step(&mut self, h: f64, t_next: f64) -> Result<(), SimError> {
        self.check_step_limit()?;
        self.trial.copy_from(&self.state);
        let step = (self.t, h);
        if let Integration::Rosenbrock { jacobian_steps, .. } = self.integration {
            // Made in `new` for this method (the fallback allocates only if it were not).
            let dim = 2 * self.stepper.system.n_generalized();
            let linear = self.linear.get_or_insert_with(|| Linear::new(dim));
            let refresh = self.steps.is_multiple_of(jacobian_steps);
            self.stepper.w_step(linear, &ROS34PW2, &mut self.trial, step, refresh)?;
        } else {
            self.stepper.rk_step(&RK4, &mut self.trial, step, (0.0, 1.0), true)?;
        }
        self.stepper.evaluate(&self.trial, t_next)?;
        self.sample_sensor(t_next)?;
        std::mem::swap(&mut self.state, &mut self.trial);
        self.t = t_next;
        self.steps += 1;
        Ok(())
    }

    /// The next accepted Dormand-Prince step, at most to `t_max`, then the evaluation there.
    /// A fault inside a trial step shrinks the step; one that persists below `h_min` ends the
    /// run.
    fn adaptive_step(&mut self, s: &AdaptiveSettings, t_max: f64) -> Result<(), SimError> {
        self.check_step_limit()?;
        loop {
            let h_try = self.h.min(t_max - self.t);
            self.trial.copy_from(&self.state);
            let tol = (s.rtol, s.atol);
            let outcome = self
                .stepper
                .rk_step(&DORMAND_PRINCE, &mut self.trial, (self.t, h_try), tol, false)
                .and_then(|err| {
                    if err <= 1.0 {
                        self.stepper.evaluate(&self.trial, self.t + h_try)?;
                    }
                    Ok(err)
                });
            match outcome {
                Ok(err) if err <= 1.0 => {
                    self.sample_sensor(self.t + h_try)?;
                    std::mem::swap(&mut self.state, &mut self.trial);
                    self.t += h_try;
                    self.steps += 1;
                    let grow = if err > 0.0 { 0.9 * err.powf(-0.2) } else { 5.0 };
                    // A step shortened to land on t_max does not limit the next one.
                    self.h = (self.h.max(h_try) * grow.clamp(0.2, 5.0)).min(s.h_max);
                    return Ok(());
                }
                // No NaN retries: a NaN error norm would make a NaN step, never accepted.
                Ok(err) if err.is_nan() => {
                    return Err(SimError::fault(
                        self.t,
                        Fault::NonFinite { what: "error estimate" },
                    ));
                }
                Ok(err) => self.h = h_try * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0),
                // A trial step can overshoot into an invalid state; retry smaller.
                Err(_) if h_try > s.h_min => self.h = h_try * 0.25,
                Err(e) => return Err(e),
            }
            if self.h < s.h_min {
                return Err(SimError::fault(self.t, Fault::StepSizeUnderflow { h: self.h }));
            }
        }
    }

    /// The sensor's samples over the accepted step from the state to the trial state at
    /// `t_next`, evaluated there again if one is delivered at once (latency below a step). A
    /// failure of that evaluation fails the step with the sensor's samples already taken.
    fn sample_sensor(&mut self, t_next: f64) -> Result<(), SimError> {
        let (from, to) = ((self.t, &self.state.R_WO), (t_next, &self.trial.R_WO));
        if self.stepper.ws.sample_sensor(from, to) {
            self.stepper.evaluate(&self.trial, t_next)?;
        }
        Ok(())
    }

    /// The Rosenbrock method's Jacobian is recomputed at the next step.
    fn invalidate_jacobian(&mut self) {
        if let Some(linear) = &mut self.linear {
            linear.invalidate();
        }
    }

    fn check_step_limit(&self) -> Result<(), SimError> {
        if self.steps >= self.step_limit {
            return Err(SimError::fault(self.t, Fault::StepLimit { limit: self.step_limit }));
        }
        Ok(())
    }
}
