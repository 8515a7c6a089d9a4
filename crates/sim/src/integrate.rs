//! Explicit Runge-Kutta steps on `Rⁿ × R³ × SO(3) × R^{n+6}`.
//!
//! A step works in the tangent coordinates `δ = (Δq, Δx, θ, Δv)` at the step's start, retracted
//! by `q = q₀ + Δq`, `x = x₀ + Δx`, `R = exp(θ) R₀`, `v = v₀ + Δv` (Munthe-Kaas). With `ω` in
//! world coordinates, `Ṙ = [ω]× R` gives `θ̇ = dexp⁻¹_θ ω`, so every stage is a point of the
//! group and the scheme keeps the order of its Butcher tableau.

use nalgebra::{DVector, Vector3};

use softgrasp_control::Controller;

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

/// What a Runge-Kutta step works on: the system, its controller, the evaluation workspace and
/// the preallocated stage buffers.
pub(crate) struct Stepper<C> {
    pub(crate) system: System,
    pub(crate) controller: C,
    pub(crate) ws: Workspace,
    /// Stage rates `k_s` in tangent coordinates (up to seven stages); the Rosenbrock method's
    /// stage increments.
    pub(crate) k: Vec<DVector<f64>>,
    /// Tangent increment `δ`.
    pub(crate) delta: DVector<f64>,
    /// The retracted stage state.
    pub(crate) stage: State,
}

impl<C: Controller> Stepper<C> {
    pub(crate) fn new(system: System, controller: C) -> Self {
        let n = system.n_joints();
        let dim = n + 6 + system.n_generalized();
        Self {
            ws: Workspace::new(&system),
            k: vec![DVector::zeros(dim); 7],
            delta: DVector::zeros(dim),
            stage: State::at_rest(
                DVector::zeros(n),
                Vector3::zeros(),
                nalgebra::Matrix3::identity(),
            ),
            system,
            controller,
        }
    }

    /// [`evaluate`] at `(t, state)` into the workspace.
    pub(crate) fn evaluate(&mut self, state: &State, t: f64) -> Result<(), SimError> {
        evaluate(&self.system, &mut self.ws, &mut self.controller, state, t).map(|_| ())
    }

    /// One step of `tableau` from `(t, state)` with step `h` (negative to go back), in place.
    /// Returns the embedded error vector's scaled RMS norm for `(rtol, atol)` if the tableau
    /// has one, else 0. On error `state` is left unchanged.
    ///
    /// With `start_evaluated`, the workspace already holds [`evaluate`] at `(t, state)`: the
    /// first stage (`c_1 = 0`, `δ = 0`, so exactly that state) reuses its accelerations.
    pub(crate) fn rk_step(
        &mut self,
        tableau: &Tableau,
        state: &mut State,
        (t, h): (f64, f64),
        (rtol, atol): (f64, f64),
        start_evaluated: bool,
    ) -> Result<f64, SimError> {
        let n = self.system.n_joints();
        for s in 0..tableau.c.len() {
            self.delta.fill(0.0);
            for (j, &a) in tableau.a[s].iter().enumerate() {
                if a != 0.0 {
                    self.delta.axpy(h * a, &self.k[j], 1.0);
                }
            }
            retract(state, &self.delta, &mut self.stage);
            if !(s == 0 && start_evaluated) {
                let t_s = t + tableau.c[s] * h;
                evaluate(&self.system, &mut self.ws, &mut self.controller, &self.stage, t_s)?;
            }
            tangent_rate(n, &self.delta, &self.stage, &self.ws.accel, &mut self.k[s]);
        }
        // Error estimate first: it needs the start state.
        let mut err_norm = 0.0;
        if !tableau.b_embedded.is_empty() {
            self.delta.fill(0.0);
            for (j, (&b, &be)) in tableau.b.iter().zip(tableau.b_embedded).enumerate() {
                self.delta.axpy(h * (b - be), &self.k[j], 1.0);
            }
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
            let sum: f64 = (0..self.delta.len()).map(|i| (self.delta[i] / scale(i)).powi(2)).sum();
            err_norm = (sum / self.delta.len() as f64).sqrt();
        }
        self.delta.fill(0.0);
        for (j, &b) in tableau.b.iter().enumerate() {
            if b != 0.0 {
                self.delta.axpy(h * b, &self.k[j], 1.0);
            }
        }
        retract(state, &self.delta, &mut self.stage);
        std::mem::swap(state, &mut self.stage);
        state.R_WO = softgrasp_spatial::so3::project_to_rotation(&state.R_WO);
        Ok(err_norm)
    }
}

/// The vector field in tangent coordinates, `(q̇, ẋ, dexp⁻¹_θ ω, v̇)`, at the stage
/// `stage = base ⊕ δ` with accelerations `accel` there, into `out`.
pub(crate) fn tangent_rate(
    n: usize,
    delta: &DVector<f64>,
    stage: &State,
    accel: &DVector<f64>,
    out: &mut DVector<f64>,
) {
    let theta: Vector3<f64> = delta.fixed_rows::<3>(n + 3).into_owned();
    out.rows_mut(0, n + 3).copy_from(&stage.v.rows(0, n + 3));
    out.fixed_rows_mut::<3>(n + 3).copy_from(&dexp_inv(&theta, &stage.omega_WO()));
    out.rows_mut(n + 6, n + 6).copy_from(accel);
}

/// `out = base ⊕ δ`: `q₀ + Δq`, `x₀ + Δx`, `exp(θ) R₀`, `v₀ + Δv`.
pub(crate) fn retract(base: &State, delta: &DVector<f64>, out: &mut State) {
    let n = base.q.len();
    let nv = base.v.len();
    out.q.copy_from(&base.q);
    out.q += delta.rows(0, n);
    out.p_WO = base.p_WO + delta.fixed_rows::<3>(n);
    let theta: Vector3<f64> = delta.fixed_rows::<3>(n + 3).into_owned();
    out.R_WO = softgrasp_spatial::so3::exp(&theta) * base.R_WO;
    out.v.copy_from(&base.v);
    out.v += delta.rows(n + 6, nv);
}
