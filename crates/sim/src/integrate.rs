//! Explicit Runge-Kutta integration on `Rⁿ × R³ × SO(3) × R^{n+6}` and the run loops.
//!
//! A step works in the tangent coordinates `δ = (Δq, Δx, θ, Δv)` at the step's start, retracted
//! by `q = q₀ + Δq`, `x = x₀ + Δx`, `R = exp(θ) R₀`, `v = v₀ + Δv` (Munthe-Kaas). With `ω` in
//! world coordinates, `Ṙ = [ω]× R` gives `θ̇ = dexp⁻¹_θ ω`, so every stage is a point of the
//! group and the scheme keeps the order of its Butcher tableau.

use nalgebra::{DVector, Vector3};

use crate::{SimError, State, System, Workspace, evaluate};

/// An explicit Butcher tableau, optionally with an embedded lower-order solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    /// Stage times `c_s`.
    pub c: &'static [f64],
    /// Lower-triangular coefficients `a_sj`, row `s` of length `s`.
    pub a: &'static [&'static [f64]],
    /// Weights `b_s` of the propagated solution.
    pub b: &'static [f64],
    /// Weights of the embedded solution (empty if none).
    pub b_embedded: &'static [f64],
    /// Order of the propagated solution.
    pub order: u32,
}

/// The classical fourth-order Runge-Kutta method.
pub const RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    b_embedded: &[],
    order: 4,
};

/// Dormand-Prince 5(4): fifth-order solution, fourth-order embedded error estimate.
pub const DORMAND_PRINCE: Tableau = Tableau {
    c: &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
        &[9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
        &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
    ],
    b: &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0],
    b_embedded: &[
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ],
    order: 5,
};

/// `dexp⁻¹_θ ω = ω - ½ θ × ω + c(φ) θ × (θ × ω)`, `c = (1 - (φ/2) cot(φ/2)) / φ²`, `φ = |θ|`:
/// the rate of the exponential coordinates `θ` of `R = exp(θ) R₀` under `Ṙ = [ω]× R`.
pub fn dexp_inv(theta: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    let phi2 = theta.norm_squared();
    // Series 1/12 + φ²/720 where the closed form cancels.
    let c = if phi2 < 1e-6 {
        1.0 / 12.0 + phi2 / 720.0
    } else {
        let phi = phi2.sqrt();
        (1.0 - 0.5 * phi / (0.5 * phi).tan()) / phi2
    };
    let t_x_w = theta.cross(omega);
    omega - 0.5 * t_x_w + c * theta.cross(&t_x_w)
}

/// Preallocated stage buffers of the Runge-Kutta steps.
#[derive(Debug, Clone)]
pub struct Integrator {
    /// Stage rates `k_s` in tangent coordinates.
    k: Vec<DVector<f64>>,
    /// Tangent increment `δ`.
    delta: DVector<f64>,
    /// The retracted stage state.
    stage: State,
}

impl Integrator {
    /// Buffers for `system` (up to seven stages).
    pub fn new(system: &System) -> Self {
        let n = system.n_joints();
        let dim = n + 6 + system.nv();
        Self {
            k: vec![DVector::zeros(dim); 7],
            delta: DVector::zeros(dim),
            stage: State::at_rest(
                DVector::zeros(n),
                Vector3::zeros(),
                nalgebra::Matrix3::identity(),
            ),
        }
    }
}

/// `out = base ⊕ δ`: `q₀ + Δq`, `x₀ + Δx`, `exp(θ) R₀`, `v₀ + Δv`.
fn retract(base: &State, delta: &DVector<f64>, out: &mut State) {
    let n = base.q.len();
    let nv = base.v.len();
    out.q.copy_from(&base.q);
    out.q += delta.rows(0, n);
    out.p_WO = base.p_WO + delta.fixed_rows::<3>(n);
    let theta: Vector3<f64> = delta.fixed_rows::<3>(n + 3).into_owned();
    out.R_WO = spatial::so3::exp(&theta) * base.R_WO;
    out.v.copy_from(&base.v);
    out.v += delta.rows(n + 6, nv);
}

/// One step of `tableau` from `(t, state)` with step `h` (negative to go back), in place.
/// Returns the embedded error vector's scaled RMS norm for `(rtol, atol)` if the tableau has
/// one, else 0. On error `state` is left unchanged.
///
/// With `start_evaluated`, `ws` already holds [`evaluate`] at `(t, state)`: the first stage
/// (`c_1 = 0`, `δ = 0`, so exactly that state) reuses its accelerations.
#[allow(clippy::too_many_arguments)]
fn rk_step(
    system: &System,
    ws: &mut Workspace,
    integ: &mut Integrator,
    tableau: &Tableau,
    state: &mut State,
    t: f64,
    h: f64,
    tol: (f64, f64),
    start_evaluated: bool,
) -> Result<f64, SimError> {
    let n = system.n_joints();
    let nv = n + 6;
    for s in 0..tableau.c.len() {
        integ.delta.fill(0.0);
        for (j, &a) in tableau.a[s].iter().enumerate() {
            if a != 0.0 {
                integ.delta.axpy(h * a, &integ.k[j], 1.0);
            }
        }
        retract(state, &integ.delta, &mut integ.stage);
        let accel = if s == 0 && start_evaluated {
            &ws.accel
        } else {
            evaluate(system, ws, &integ.stage, t + tableau.c[s] * h)?
        };
        let theta: Vector3<f64> = integ.delta.fixed_rows::<3>(n + 3).into_owned();
        let k = &mut integ.k[s];
        k.rows_mut(0, n + 3).copy_from(&integ.stage.v.rows(0, n + 3));
        k.fixed_rows_mut::<3>(n + 3).copy_from(&dexp_inv(&theta, &integ.stage.omega_WO()));
        k.rows_mut(n + 6, nv).copy_from(accel);
    }
    // Error estimate first: it needs the start state.
    let mut err_norm = 0.0;
    if !tableau.b_embedded.is_empty() {
        integ.delta.fill(0.0);
        for (j, (&b, &be)) in tableau.b.iter().zip(tableau.b_embedded).enumerate() {
            integ.delta.axpy(h * (b - be), &integ.k[j], 1.0);
        }
        let (rtol, atol) = tol;
        let scale = |i: usize| -> f64 {
            // Attitude coordinates compare with |R| = 1.
            let y = if i < n {
                state.q[i]
            } else if i < n + 3 {
                state.p_WO[i - n]
            } else if i < n + 6 {
                1.0
            } else {
                state.v[i - n - 6]
            };
            atol + rtol * y.abs()
        };
        let sum: f64 = (0..integ.delta.len()).map(|i| (integ.delta[i] / scale(i)).powi(2)).sum();
        err_norm = (sum / integ.delta.len() as f64).sqrt();
    }
    integ.delta.fill(0.0);
    for (j, &b) in tableau.b.iter().enumerate() {
        if b != 0.0 {
            integ.delta.axpy(h * b, &integ.k[j], 1.0);
        }
    }
    retract(state, &integ.delta, &mut integ.stage);
    std::mem::swap(state, &mut integ.stage);
    state.R_WO = spatial::so3::project_to_rotation(&state.R_WO);
    Ok(err_norm)
}

/// One classical RK4 step of size `h` on the group (negative `h` integrates backwards).
pub fn rk4_step(
    system: &System,
    ws: &mut Workspace,
    integ: &mut Integrator,
    state: &mut State,
    t: f64,
    h: f64,
) -> Result<(), SimError> {
    rk_step(system, ws, integ, &RK4, state, t, h, (0.0, 1.0), false).map(|_| ())
}

/// Fixed-step RK4 from `t0` to `t_end` with step `dt`, calling `record(t, state, ws)` at the
/// start and after every `record_every` steps (the workspace then holds the evaluation at that
/// state: accelerations, multipliers, contacts). Returns the final time.
///
/// On a fault event the run stops with the error (its time says when); `state` holds the last
/// state reached and everything recorded so far stays with the caller.
#[allow(clippy::too_many_arguments)]
pub fn simulate<F>(
    system: &System,
    ws: &mut Workspace,
    integ: &mut Integrator,
    state: &mut State,
    t0: f64,
    t_end: f64,
    dt: f64,
    record_every: usize,
    mut record: F,
) -> Result<f64, SimError>
where
    F: FnMut(f64, &State, &Workspace),
{
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SimError::InvalidParameter { name: "time step", value: dt, expected: "> 0" });
    }
    let every = record_every.max(1);
    let steps = ((t_end - t0) / dt - 1e-9).ceil().max(0.0) as usize;
    let mut t = t0;
    for step in 0..steps {
        // RK4's first stage, and the workspace of a record.
        evaluate(system, ws, state, t)?;
        if step.is_multiple_of(every) {
            record(t, state, ws);
        }
        rk_step(system, ws, integ, &RK4, state, t, dt, (0.0, 1.0), true)?;
        t = t0 + (step + 1) as f64 * dt;
    }
    if steps.is_multiple_of(every) {
        evaluate(system, ws, state, t)?;
        record(t, state, ws);
    }
    Ok(t)
}

/// Error control of [`simulate_adaptive`].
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

/// Dormand-Prince 5(4) with error control from `t0` to `t_end`, on the group like [`simulate`];
/// records at `t0`, every `record_interval` and at `t_end` (steps are shortened to hit them).
/// The error of a trial step is the RMS of `δ_i / (atol + rtol |y_i|)` over the tangent
/// coordinates (attitude scaled by 1). A fault inside a rejected trial step shrinks the step;
/// one that persists down to `h_min` ends the run. Returns the final time and the number of
/// accepted steps. Allocates one trial state per call.
#[allow(clippy::too_many_arguments)]
pub fn simulate_adaptive<F>(
    system: &System,
    ws: &mut Workspace,
    integ: &mut Integrator,
    state: &mut State,
    t0: f64,
    t_end: f64,
    settings: &AdaptiveSettings,
    record_interval: f64,
    mut record: F,
) -> Result<(f64, usize), SimError>
where
    F: FnMut(f64, &State, &Workspace),
{
    let s = settings;
    let positive =
        [("rtol", s.rtol), ("h_initial", s.h_initial), ("h_min", s.h_min), ("h_max", s.h_max)];
    for (name, value) in positive.into_iter().chain([("record interval", record_interval)]) {
        if !(value.is_finite() && value > 0.0) {
            return Err(SimError::InvalidParameter { name, value, expected: "> 0" });
        }
    }
    let eps = 1e-12 * (t_end - t0).abs().max(1.0);
    let mut trial = state.clone();
    let (mut t, mut h, mut accepted) = (t0, s.h_initial.min(s.h_max), 0);
    let mut next_record = t0;
    loop {
        if t >= next_record - eps {
            evaluate(system, ws, state, t)?;
            record(t, state, ws);
            next_record += record_interval;
        }
        if t >= t_end - eps {
            return Ok((t, accepted));
        }
        let h_try = h.min(next_record.min(t_end) - t);
        trial.clone_from(state);
        match rk_step(
            system,
            ws,
            integ,
            &DORMAND_PRINCE,
            &mut trial,
            t,
            h_try,
            (s.rtol, s.atol),
            false,
        ) {
            Ok(err) if err <= 1.0 => {
                std::mem::swap(state, &mut trial);
                t += h_try;
                accepted += 1;
                let grow = if err > 0.0 { 0.9 * err.powf(-0.2) } else { 5.0 };
                h = (h_try * grow.clamp(0.2, 5.0)).min(s.h_max);
            }
            Ok(err) => h = h_try * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0),
            // A trial step can overshoot into an invalid state; retry smaller.
            Err(_) if h_try > s.h_min => h = h_try * 0.25,
            Err(e) => return Err(e),
        }
        if h < s.h_min {
            return Err(SimError::StepSizeUnderflow { t, h });
        }
    }
}
