//! Linearly implicit steps: Rosenbrock-W methods on `Rⁿ × R³ × SO(3) × R^{n+6}`.
//!
//! Raised joint damping makes a grasp stiff: fast real eigenvalues (`-C/H`) that limit RK4 to
//! short steps while the motion of interest is slow (a settling phase with ten times the
//! damping needs RK4 at 1 ms; this method settles it at 10 ms, docs/performance.md). A
//! Rosenbrock method solves one linear system per stage with `W = I - γ h J` instead of
//! evaluating more often; a *W*-method keeps its order for any matrix `J`, so `J` is a
//! finite-difference Jacobian of the vector field computed now and then and reused over many
//! steps, and `W` is factored once per `J`. (On the lightly damped contact vibration, the
//! eigenvalues near `-5 ± 170i` 1/s of the paper's grasp, it damps the vibration that RK4
//! follows, and loses to RK4 at the paper run's accuracy.)
//!
//! The stage equations (Hairer and Wanner, *Solving ODEs II*, §IV.7, eq. 7.4, without the
//! `∂f/∂t` term, which a W-method may drop), in the tangent coordinates `δ` at the step's
//! start ([`crate::integrate`]):
//!
//! `W k_s = h f(δ_s) + h J Σ_{j<s} γ_sj k_j`,  `δ_s = Σ_{j<s} α_sj k_j`,
//! `δ(h) = Σ_s b_s k_s`,
//!
//! with `f(δ) = (q̇, ẋ, dexp⁻¹_θ ω, v̇)` at `base ⊕ δ` and time `t + (Σ_j α_sj) h`.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::{Mat, Par};
use nalgebra::{DMatrix, DVector};

use softgrasp_control::Controller;

use crate::integrate::{Stepper, retract, tangent_rate};
use crate::{Fault, SimError, State, evaluate};

/// A Rosenbrock-W method: `γ`, the strictly lower `α_sj` and `γ_sj`, the weights `b_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WTableau {
    /// The diagonal `γ` of `W = I - γ h J`.
    pub gamma: f64,
    /// Stage coefficients `α_sj`, row `s` of length `s`.
    pub alpha: &'static [&'static [f64]],
    /// Coupling coefficients `γ_sj`, row `s` of length `s`.
    pub gamma_coupling: &'static [&'static [f64]],
    /// Weights `b_s`.
    pub b: &'static [f64],
    /// Order for any `J`.
    pub order: u32,
}

/// ROS34PW2 (Rang and Angermann, BIT 45 (2005) 761-787, Table 4.2 coefficients): four
/// stages, order 3 for any `J`, L-stable and stiffly accurate (`b` is the last row of
/// `α, γ`).
pub const ROS34PW2: WTableau = WTableau {
    gamma: 4.358_665_215_084_59e-1,
    alpha: &[
        &[],
        &[8.717_330_430_169_18e-1],
        &[8.445_706_001_536_942e-1, -1.129_906_423_648_418_5e-1],
        &[0.0, 0.0, 1.0],
    ],
    gamma_coupling: &[
        &[],
        &[-8.717_330_430_169_18e-1],
        &[-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2],
        &[2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 5.452_602_553_351_021e-1],
    ],
    b: &[
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        1.545_260_255_335_102,
        4.358_665_215_084_59e-1,
    ],
    order: 3,
};

/// Steps between Jacobians of [`crate::Integration::Rosenbrock`] unless a caller says
/// otherwise (docs/performance.md).
pub const DEFAULT_JACOBIAN_STEPS: usize = 25;

/// Relative difference step of the Jacobian's forward differences, per tangent coordinate
/// (`ε max(1, |y|)`, about the square root of the machine epsilon).
const DIFFERENCE_STEP: f64 = 1e-7;

/// The W-method's buffers: the Jacobian, `W`'s LU factors and the stage rates (the stage
/// increments are the `Stepper`'s `k`).
pub(crate) struct Linear {
    /// `J ≈ ∂f/∂δ`, `dim × dim`, from the last refresh.
    jacobian: DMatrix<f64>,
    /// `W = I - γ h J`'s LU factors (unit lower `L` below the diagonal, `U` on and above).
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// The step `h` `W` was formed for (0: none yet).
    h_factored: f64,
    /// faer's scratch for the factorization and the solves.
    scratch: MemBuffer,
    /// `f` at the step's start, and one stage's `f`.
    f_start: DVector<f64>,
    f_stage: DVector<f64>,
    /// `Σ γ_sj k_j`.
    coupling: DVector<f64>,
}

impl Linear {
    pub(crate) fn new(dim: usize) -> Self {
        let req = StackReq::any_of(&[
            faer::linalg::lu::partial_pivoting::factor::lu_in_place_scratch::<usize, f64>(
                dim,
                dim,
                Par::Seq,
                Default::default(),
            ),
            faer::linalg::lu::partial_pivoting::solve::solve_in_place_scratch::<usize, f64>(
                dim,
                1,
                Par::Seq,
            ),
        ]);
        Self {
            jacobian: DMatrix::zeros(dim, dim),
            lu: Mat::zeros(dim, dim),
            perm: vec![0; dim],
            perm_inv: vec![0; dim],
            h_factored: 0.0,
            scratch: MemBuffer::new(req),
            f_start: DVector::zeros(dim),
            f_stage: DVector::zeros(dim),
            coupling: DVector::zeros(dim),
        }
    }

    /// Forms and factors `W = I - γ h J`. Errors if `W` is singular or not finite.
    fn factor(&mut self, gamma_h: f64, h: f64, t: f64) -> Result<(), SimError> {
        let dim = self.jacobian.nrows();
        for j in 0..dim {
            for i in 0..dim {
                let identity = if i == j { 1.0 } else { 0.0 };
                self.lu[(i, j)] = identity - gamma_h * self.jacobian[(i, j)];
            }
        }
        let stack = MemStack::new(&mut self.scratch);
        faer::linalg::lu::partial_pivoting::factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        if (0..dim).any(|i| !(self.lu[(i, i)].is_finite() && self.lu[(i, i)] != 0.0)) {
            self.h_factored = 0.0;
            let what = "a pivot of the Rosenbrock matrix I - gamma h J (zero or infinite)";
            return Err(SimError::fault(t, Fault::NonFinite { what }));
        }
        self.h_factored = h;
        Ok(())
    }

    /// The next step recomputes `J` (and refactors `W`).
    pub(crate) fn invalidate(&mut self) {
        self.h_factored = 0.0;
    }

    /// `x ← W⁻¹ x`.
    fn solve(&mut self, x: &mut DVector<f64>) {
        let dim = self.lu.nrows();
        let x = faer::MatMut::from_column_major_slice_mut(x.as_mut_slice(), dim, 1);
        let perm = PermRef::new_checked(&self.perm, &self.perm_inv, dim);
        let stack = MemStack::new(&mut self.scratch);
        faer::linalg::lu::partial_pivoting::solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            x,
            Par::Seq,
            stack,
        );
    }
}

impl<C: Controller> Stepper<C> {
    /// One step of the W-method `tableau` from `(t, state)` with step `h`, in place, with the
    /// buffers `lin`; the workspace holds [`evaluate`] at `(t, state)` on entry. With
    /// `refresh` (or without a Jacobian yet) `J` is first recomputed at the start state by
    /// forward differences (`2(n+6)` evaluations); `W` is refactored whenever `J` or `h`
    /// changes. On error `state` is left unchanged.
    pub(crate) fn w_step(
        &mut self,
        lin: &mut Linear,
        tableau: &WTableau,
        state: &mut State,
        (t, h): (f64, f64),
        refresh: bool,
    ) -> Result<(), SimError> {
        let n = self.system.n_joints();
        // f at the start: the first stage's (δ = 0, the evaluated state).
        self.delta.fill(0.0);
        tangent_rate(n, &self.delta, state, &self.ws.accel, &mut lin.f_start);
        if refresh || lin.h_factored == 0.0 {
            self.jacobian(lin, state, t)?;
            lin.factor(tableau.gamma * h, h, t)?;
        } else if lin.h_factored != h {
            lin.factor(tableau.gamma * h, h, t)?;
        }
        for s in 0..tableau.b.len() {
            // δ_s = Σ α_sj k_j, and f there (the start's for the first stage).
            if s == 0 {
                lin.f_stage.copy_from(&lin.f_start);
            } else {
                self.delta.fill(0.0);
                for (j, &a) in tableau.alpha[s].iter().enumerate() {
                    if a != 0.0 {
                        self.delta.axpy(a, &self.k[j], 1.0);
                    }
                }
                retract(state, &self.delta, &mut self.stage);
                let c: f64 = tableau.alpha[s].iter().sum();
                evaluate(&self.system, &mut self.ws, &mut self.controller, &self.stage, t + c * h)?;
                tangent_rate(n, &self.delta, &self.stage, &self.ws.accel, &mut lin.f_stage);
            }
            // W k_s = h f_s + h J Σ γ_sj k_j.
            lin.coupling.fill(0.0);
            for (j, &g) in tableau.gamma_coupling[s].iter().enumerate() {
                lin.coupling.axpy(g, &self.k[j], 1.0);
            }
            let k = &mut self.k[s];
            k.copy_from(&lin.f_stage);
            k.gemv(h, &lin.jacobian, &lin.coupling, h);
            lin.solve(k);
        }
        // δ(h) = Σ b_s k_s, retracted.
        self.delta.fill(0.0);
        for (j, &b) in tableau.b.iter().enumerate() {
            self.delta.axpy(b, &self.k[j], 1.0);
        }
        retract(state, &self.delta, &mut self.stage);
        std::mem::swap(state, &mut self.stage);
        state.R_WO = softgrasp_spatial::so3::project_to_rotation(&state.R_WO);
        Ok(())
    }

    /// `J = ∂f/∂δ` at `(t, state)` by forward differences, column `j` from `f` at
    /// `state ⊕ ε_j e_j`; `lin.f_start` holds `f(0)`.
    fn jacobian(&mut self, lin: &mut Linear, state: &State, t: f64) -> Result<(), SimError> {
        let n = self.system.n_joints();
        let dim = lin.jacobian.ncols();
        for j in 0..dim {
            let scale = match j {
                j if j < n => state.q[j].abs(),
                j if j < n + 3 => state.p_WO[j - n].abs(),
                j if j < n + 6 => 0.0,
                j => state.v[j - n - 6].abs(),
            };
            let eps = DIFFERENCE_STEP * scale.max(1.0);
            self.delta.fill(0.0);
            self.delta[j] = eps;
            retract(state, &self.delta, &mut self.stage);
            evaluate(&self.system, &mut self.ws, &mut self.controller, &self.stage, t)?;
            tangent_rate(n, &self.delta, &self.stage, &self.ws.accel, &mut lin.f_stage);
            let mut column = lin.jacobian.column_mut(j);
            column.copy_from(&lin.f_stage);
            column -= &lin.f_start;
            column /= eps;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The order conditions up to 3 (Hairer and Wanner, Table IV.7.1, with `β = α + γ`), and
    /// `Σ b α = 1/2`, `Σ b α_sj α_j = 1/6`, `Σ b α_sj β_j = Σ b β_sj α_j = 1/6 - γ/2`, which a
    /// W-method needs besides (any `J`).
    #[test]
    fn ros34pw2_meets_its_order_conditions() {
        let t = ROS34PW2;
        let s = t.b.len();
        let alpha = |i: usize, j: usize| if j < i { t.alpha[i][j] } else { 0.0 };
        let beta =
            |i: usize, j: usize| if j < i { t.alpha[i][j] + t.gamma_coupling[i][j] } else { 0.0 };
        let a_row: Vec<f64> = (0..s).map(|i| (0..s).map(|j| alpha(i, j)).sum()).collect();
        let b_row: Vec<f64> = (0..s).map(|i| (0..s).map(|j| beta(i, j)).sum()).collect();
        let dot = |f: &dyn Fn(usize) -> f64| (0..s).map(|i| t.b[i] * f(i)).sum::<f64>();
        let g = t.gamma;
        let conditions = [
            (dot(&|_| 1.0), 1.0),
            (dot(&|i| b_row[i]), 0.5 - g),
            (dot(&|i| a_row[i] * a_row[i]), 1.0 / 3.0),
            (dot(&|i| (0..s).map(|j| beta(i, j) * b_row[j]).sum()), 1.0 / 6.0 - g + g * g),
            (dot(&|i| a_row[i]), 0.5),
            (dot(&|i| (0..s).map(|j| alpha(i, j) * a_row[j]).sum()), 1.0 / 6.0),
            (dot(&|i| (0..s).map(|j| alpha(i, j) * b_row[j]).sum()), 1.0 / 6.0 - g / 2.0),
            (dot(&|i| (0..s).map(|j| beta(i, j) * a_row[j]).sum()), 1.0 / 6.0 - g / 2.0),
        ];
        for (k, (value, expected)) in conditions.into_iter().enumerate() {
            assert!((value - expected).abs() < 1e-15, "condition {k}: {value} vs {expected}");
        }
        // Stiffly accurate: the weights are the last row of α + γ (with γ on the diagonal).
        for j in 0..s {
            let last = beta(s - 1, j) + if j == s - 1 { g } else { 0.0 };
            assert!((t.b[j] - last).abs() < 1e-15);
        }
    }
}
