//! Local stability of a grasp equilibrium: the closed loop of eqs. (13)-(19) linearized at
//! rest, its eigenvalues, its zero modes and the critical attitude gain.
//!
//! # Coordinates and steps
//!
//! A state is `(q, x, R; v)`, `v = (q̇, ẋ, ω)`, `ω` in world coordinates ([`State`]). Near a
//! base state the local coordinates are `δ = (δq, δx, θ, δv)` (`2(n+6)` of them) with
//! `R = exp(θ) R₀`, the integrators' retraction, and the closed-loop vector field is
//! `f(δ) = (q̇, ẋ, dexp⁻¹_θ ω, v̇)` with `v̇` from [`evaluate`] ([`crate::dexp_inv`]). At rest
//! (`v = 0`) its Jacobian is `A_lin = [[0, I], [K, D]]`, `K = ∂v̇/∂(δq, δx, θ)`,
//! `D = ∂v̇/∂v`.
//!
//! 1. [`find_equilibrium`]: Gauss-Newton with minimum-norm steps on `(δq, δx, θ)` at `v = 0`
//!    until `v̇ = 0`, from a nearly converged state; it reports the residual, the iterations,
//!    the attitude error `|log(R R_dᵀ)|` and the rank deficiency of `K` (the dimension of the
//!    family of equilibria through the point, with a basis of its tangent).
//! 2. [`linearize`] / [`linearize_checked`]: `A_lin` by central differences of [`evaluate`]
//!    (the checked one at `h` and `h/2`, Richardson-combined, with their relative difference),
//!    the constraint Jacobian `G = ∂(A v)/∂δ` and the restriction to the constraint manifold.
//! 3. [`Spectrum`]: the eigenvalues ([`eigenvalues`], faer's eigen solver) classified as
//!    [`ModeKind::Zero`], [`ModeKind::Baumgarte`] or [`ModeKind::Dynamic`], with
//!    [`Spectrum::spectral_abscissa`] over the dynamic ones; [`Linearization::mode`] gives a
//!    mode's eigenvectors, to perturb along it and to read its amplitude.
//! 4. [`stability`] (1-3 in one call) and [`critical_gain`]: bisection on a gain for the zero
//!    crossing of the spectral abscissa.
//!
//! # Baumgarte modes: `2N` eigenvalues at `-α`
//!
//! The rolling constraints `A v = 0` (eq. 8, `2N` rows) are enforced as
//! `A v̇ = -Ȧ v - α A v`, so `d(A v)/dt = -α A v` holds exactly along every motion, on the
//! constraint manifold or off it. Linearized: `G A_lin = -α G`, the `2N` rows of `G` (at rest
//! `G = [0, A]`) are left eigenvectors of `A_lin` for `-α`. These modes measure drift off the
//! manifold, not physics. Their complement `ker G`, the tangent space of the state manifold
//! `{(q, x, R, v) : A(q, x, R) v = 0}` at rest (configuration tangent ⊕ `null(A)`, dimension
//! `2(n+6) - 2N`), is invariant; with an orthonormal basis `T` of it,
//! [`Linearization::reduced`] `= Tᵀ A_lin T` carries the physical motion, and the spectrum of
//! `A_lin` is that of the restriction plus `2N` times `-α`. [`Spectrum::new`] classifies by
//! exactly this: every eigenvalue of the restriction takes the nearest eigenvalue of `A_lin`,
//! and the `2N` left over are the Baumgarte modes (tested: they sit at `-α` to 1e-11 and move
//! with `α` while the restriction's spectrum does not).
//!
//! # Zero modes: the family of equilibria
//!
//! A zero eigenvalue of the restriction has an eigenvector `(δc, 0)` with `K δc = 0`: a
//! configuration displacement that stays at rest, a tangent of the set of equilibria. So the
//! number of zero modes equals the family's dimension `dim ker K` when the zero eigenvalue is
//! semisimple; numerically it is (two-finger grasp: 7 and 7; paper geometry: 13 and 13), and
//! no Jordan block shows: the zero eigenvalues sit at `1e-13` (two-finger) to `1e-8` (paper)
//! of `max|λ|`, the size of the difference error, not its square root (which a perturbed
//! 2 × 2 block would give), and far below the smallest dynamic `|λ|` (`1e-3`, `1e-4`).
//!
//! *A lower bound from the rolling constraints.* At rest `M v̇ = τ(c) - Aᵀ λ` with the `2N`
//! multipliers `λ` (the tangential contact forces of eqs. 13-15) free: rest needs only
//! `τ(c) ∈ range Aᵀ(c)`, `n + 6 - 2N` conditions on `n + 6` coordinates, so the equilibria form
//! a family of dimension at least `2N` (equivalently `rank K ≤ n + 6 - 2N`, as `v̇ ∈ null(A)`
//! at rest). This is *not* "every configuration reachable by rolling is an equilibrium":
//! most rolling directions change the forces (two-finger grasp: 3 of its 8 rolling-admissible
//! directions are neutral; paper geometry: 7 of 18), and several neutral directions need slip
//! (they are not admissible velocities). The families found are larger than `2N` because the
//! forces are invariant under whole groups of displacements:
//!
//! *Two-finger test grasp* (`tests/common`: `n = 6`, `N = 2`, `2N = 4`; 7 zero modes):
//! - 3 — fingertips and object translated together: `V_s` depends only on the fingertip
//!   separation and `P` (eq. 12) on the tip-to-face distances `Δr_i` (not rolling-admissible:
//!   a three-joint fingertip turns as its centre moves, so its contact point slips);
//! - 2 — the object sliding within the planes of its two parallel faces: every `Δr_i` and
//!   normal is unchanged (needs slip);
//! - 1 — the object's spin about the line through both contacts, the contact normal: the faces
//!   turn in their planes, and no joint axis of these fingers has a component along it, so
//!   `u_o` of eq. (18) cannot act on it (`J_Ωᵀ e = 0`); the twist about a contact normal has
//!   only the viscous term of eq. (10), no stiffness;
//! - 1 — a turn of the object about the yaw axes together with both yaw joints, along which the
//!   attitude torque `K_o J_Ωᵀ Σ r_k × r_kd` on the yaw joints is balanced at rest: equilibria
//!   with `R ≠ R_d` (for `R_d` turned 0.01 rad about that axis Newton finds rest 0.0101 rad
//!   from it; about the contact line, 0.0100). The rest attitude is not unique.
//!
//! *Paper geometry* (`scenarios/paper_converging.toml`: `n = 18`, `N = 3`, `2N = 6`; 13 zero
//! modes, with Table II's and the converging gains alike):
//! - 9 — self-motions of the arm-hand with the fingertip centres and the object fixed: at the
//!   equilibrium the contact forces are normal (`|λ| ≈ 5e-12 N`) and `u_o = 0` with zero
//!   `q`-derivative at `R = R_d`, so nothing depends on `q` beyond `x_0i` to first order; 3 of
//!   them (the fingertips' twists about their contact normals) are rolling-admissible;
//! - 3 — fingertips and object translated together;
//! - 1 — the object sliding along the prism axis, the one direction parallel to all three
//!   faces.
//!
//! Whole-grasp rotations are not neutral there, and the family spans no attitude direction (the
//! attitude rows of its tangent are below 1e-7): `R = R_d` is locally the only rest attitude.
//! Newton from the end of the converged run (error 3.8e-4 rad) lands 7e-13 rad from `R_d`.
//!
//! # What the paper geometry gives (`crates/scenario/examples/stability.rs`)
//!
//! At the equilibrium refined from the converged run: `K_o = 0.024` with 10x damping has
//! spectral abscissa `-0.0955/s` (a real mode; a perturbation along it decays at the rate
//! measured in simulation to 1e-4); Table II (`K_o = 0.24`, 1x damping) has `+4.26/s`
//! (`4.26 ± 13.1i`, and `3.08 ± 9.35i`): the equilibrium at `R = R_d` is locally unstable, an
//! oscillatory (Hopf-type) instability. It needs `K_o`: without the attitude term
//! `dE/dt ≤ 0` (model notes §5), so it is consistent with the sign-indefinite `D` of eq. (25)
//! outweighing the damping. The critical
//! gain is `K_o* = 0.0161` at 1x damping and `0.0972` at 10x, crossing at `±3.01i` and
//! `±9.82i`.

use std::ops::Range;

use nalgebra::{Complex, DMatrix, DVector, Vector3};
use softgrasp_control::Controller;
use softgrasp_spatial::so3;

use crate::integrate::retract;
use crate::{SimError, State, System, Workspace, dexp_inv, evaluate};

/// Default central-difference step of [`linearize`] and [`find_equilibrium`] (rad, m, rad/s,
/// m/s alike).
pub const DEFAULT_STEP: f64 = 1e-6;

/// Default relative tolerance of [`Spectrum::new`]: an eigenvalue of the restriction with
/// `|λ| ≤ 1e-6 max|λ|` is a zero mode.
pub const DEFAULT_ZERO_TOLERANCE: f64 = 1e-6;

/// Settings of [`find_equilibrium`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumSettings {
    /// Converged when `‖v̇‖₂` at `v = 0` is at most this (rad/s² and m/s² alike).
    pub tolerance: f64,
    /// Newton steps before the iteration gives up.
    pub max_iterations: usize,
    /// Central-difference step of the equilibrium Jacobian `∂v̇/∂(q, x, θ)`.
    pub step: f64,
    /// Singular values of that Jacobian below `rank_tolerance · σ_max` count as zero: in the
    /// minimum-norm step and in [`Equilibrium::family_dimension`].
    pub rank_tolerance: f64,
    /// Put `R` at the controller's desired attitude `R_d` and keep it there: Newton on
    /// `(q, x)` only, for the equilibrium of the family with `R = R_d` (if there is one near
    /// the guess).
    pub hold_attitude: bool,
}

impl Default for EquilibriumSettings {
    /// `‖v̇‖ ≤ 1e-9`, 50 iterations, step [`DEFAULT_STEP`], rank tolerance `1e-8`, attitude
    /// free.
    fn default() -> Self {
        Self {
            tolerance: 1e-9,
            max_iterations: 50,
            step: DEFAULT_STEP,
            rank_tolerance: 1e-8,
            hold_attitude: false,
        }
    }
}

impl EquilibriumSettings {
    fn validate(&self) -> Result<(), SimError> {
        for (name, value) in [
            ("equilibrium tolerance", self.tolerance),
            ("difference step", self.step),
            ("rank tolerance", self.rank_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidParameter { name, value, expected: "finite, > 0" });
            }
        }
        Ok(())
    }
}

/// A rest state of the closed loop found by [`find_equilibrium`].
#[derive(Debug, Clone)]
pub struct Equilibrium {
    /// The configuration `(q, x, R)`, at rest (`v = 0`).
    pub state: State,
    /// The time the controller was evaluated at.
    pub t: f64,
    /// `‖v̇‖₂` at the guess (with its velocities set to zero).
    pub initial_residual: f64,
    /// `‖v̇‖₂` at the equilibrium.
    pub residual: f64,
    /// Newton steps taken.
    pub iterations: usize,
    /// `|log(R R_dᵀ)|` (rad) for a controller with a desired attitude
    /// ([`Controller::desired_attitude`]).
    pub attitude_error: Option<f64>,
    /// Singular values, descending, of the equilibrium Jacobian `∂v̇/∂(δq, δx, θ)` at
    /// `v = 0` (`R = exp(θ) R_eq`).
    pub singular_values: DVector<f64>,
    /// Its rank deficiency `n + 6 - rank`: the dimension of the family of equilibria through
    /// this one (the configurations near it that are at rest too).
    pub family_dimension: usize,
    /// An orthonormal basis (`(n+6) × family_dimension`) of the family's tangent, in the
    /// coordinates `(δq, δx, θ)`.
    pub family_tangent: DMatrix<f64>,
}

/// The closed-loop vector field `ẋ = f(x)` in the local coordinates `δ = (δq, δx, θ, δv)` of a
/// base state (`R = exp(θ) R₀`, as the integrators retract), with its own workspace.
struct Field<'a, C: ?Sized> {
    system: &'a System,
    controller: &'a mut C,
    ws: Workspace,
    t: f64,
    /// `δ`, set by the caller before [`Field::eval`].
    delta: DVector<f64>,
    /// `base ⊕ δ`.
    point: State,
    /// `f(δ) = (q̇, ẋ, dexp⁻¹_θ ω, v̇)`.
    rate: DVector<f64>,
}

impl<'a, C: Controller + ?Sized> Field<'a, C> {
    fn new(system: &'a System, controller: &'a mut C, t: f64) -> Self {
        let n = system.n_joints();
        let dim = 2 * (n + 6);
        Self {
            ws: Workspace::new(system),
            system,
            controller,
            t,
            delta: DVector::zeros(dim),
            point: State::at_rest(
                DVector::zeros(n),
                Vector3::zeros(),
                nalgebra::Matrix3::identity(),
            ),
            rate: DVector::zeros(dim),
        }
    }

    /// `f(δ)` into `self.rate`; the workspace then holds the evaluation at `base ⊕ δ` (its
    /// `constraint_velocity` is `A v` there).
    fn eval(&mut self, base: &State) -> Result<(), SimError> {
        let n = self.system.n_joints();
        let nv = n + 6;
        retract(base, &self.delta, &mut self.point);
        let accel = evaluate(self.system, &mut self.ws, self.controller, &self.point, self.t)?;
        self.rate.rows_mut(nv, nv).copy_from(accel);
        self.rate.rows_mut(0, n + 3).copy_from(&self.point.v.rows(0, n + 3));
        let theta: Vector3<f64> = self.delta.fixed_rows::<3>(n + 3).into_owned();
        let rate = dexp_inv(&theta, &self.point.omega_WO());
        self.rate.fixed_rows_mut::<3>(n + 3).copy_from(&rate);
        Ok(())
    }

    /// `v̇` at `base` itself.
    fn accel_at(&mut self, base: &State) -> Result<DVector<f64>, SimError> {
        self.delta.fill(0.0);
        self.eval(base)?;
        let nv = self.system.n_generalized();
        Ok(self.rate.rows(nv, nv).into_owned())
    }

    /// Central differences at `base` with step `h` of `f` and of `A v` along the coordinates
    /// `columns` of `δ`: `(∂f/∂δ_cols, ∂(A v)/∂δ_cols)`.
    fn jacobian(
        &mut self,
        base: &State,
        columns: Range<usize>,
        h: f64,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), SimError> {
        let dim = self.delta.len();
        let nc = 2 * self.system.n_fingers();
        let mut jac = DMatrix::zeros(dim, columns.len());
        let mut cjac = DMatrix::zeros(nc, columns.len());
        for (k, j) in columns.enumerate() {
            self.delta.fill(0.0);
            self.delta[j] = h;
            self.eval(base)?;
            jac.set_column(k, &self.rate);
            cjac.set_column(k, &self.ws.constraint_velocity);
            self.delta[j] = -h;
            self.eval(base)?;
            let mut col = jac.column_mut(k);
            col -= &self.rate;
            col /= 2.0 * h;
            let mut col = cjac.column_mut(k);
            col -= &self.ws.constraint_velocity;
            col /= 2.0 * h;
        }
        self.delta.fill(0.0);
        Ok((jac, cjac))
    }
}

/// The same state at rest.
fn at_rest(state: &State) -> State {
    let mut s = state.clone();
    s.v.fill(0.0);
    s
}

/// `-J⁺ r` over the singular values above `rank_tolerance · σ_max` (the minimum-norm
/// Gauss-Newton step).
fn min_norm_step(
    svd: &nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>,
    r: &DVector<f64>,
    tol: f64,
) -> DVector<f64> {
    let (u, v_t) = (svd.u.as_ref().expect("U computed"), svd.v_t.as_ref().expect("Vᵀ computed"));
    let s_max = svd.singular_values.max();
    let mut coef = u.transpose() * r;
    for (c, &s) in coef.iter_mut().zip(svd.singular_values.iter()) {
        *c = if s > tol * s_max { -*c / s } else { 0.0 };
    }
    v_t.transpose() * coef
}

/// Refines a nearly converged state (the end of a run that came to rest, say) to an
/// equilibrium of the closed loop: a configuration `(q, x, R)` where, at rest, the constrained
/// accelerations of eqs. (13)-(15) vanish, `v̇ = evaluate(...) = 0`.
///
/// Gauss-Newton on the configuration in local coordinates `(δq, δx, θ)`, `R = exp(θ) R`, with
/// the Jacobian `∂v̇/∂(δq, δx, θ)` by central differences and **minimum-norm** steps (truncated
/// pseudo-inverse): the equilibria form a family (see the module docs), so the Jacobian is rank
/// deficient and the step heads for the nearest point of the family (to first order). Each step is halved until the
/// residual falls (up to 30 times; a step into an invalid contact state counts as not falling).
/// The velocities of `guess` are ignored.
///
/// Errors: bad settings or state size; a fault at the guess; [`SimError::NotConverged`] when `‖v̇‖₂` does not
/// reach `settings.tolerance` within `settings.max_iterations` steps or a step cannot reduce it;
/// with [`EquilibriumSettings::hold_attitude`], [`SimError::InvalidParameter`] for a controller
/// without a desired attitude.
pub fn find_equilibrium<C: Controller + ?Sized>(
    system: &System,
    controller: &mut C,
    guess: &State,
    t: f64,
    settings: &EquilibriumSettings,
) -> Result<Equilibrium, SimError> {
    settings.validate()?;
    guess.check_dimensions(system.n_joints())?;
    let nq = system.n_generalized();
    let r_d = controller.desired_attitude(t);
    let mut state = at_rest(guess);
    // The Newton unknowns: (δq, δx, θ), or (δq, δx) with R held at R_d.
    let free = if settings.hold_attitude {
        state.R_WO = r_d.ok_or(SimError::InvalidParameter {
            name: "hold_attitude",
            value: 1.0,
            expected: "a controller with a desired attitude",
        })?;
        nq - 3
    } else {
        nq
    };
    let mut field = Field::new(system, controller, t);
    let mut r = field.accel_at(&state)?;
    let initial_residual = r.norm();
    let mut iterations = 0;
    let mut full_step = DVector::zeros(2 * nq);
    let mut trial = state.clone();
    while r.norm() > settings.tolerance {
        let not_converged = SimError::NotConverged {
            what: "equilibrium Newton iteration",
            iterations,
            residual: r.norm(),
        };
        if iterations == settings.max_iterations {
            return Err(not_converged);
        }
        let (jac, _) = field.jacobian(&state, 0..free, settings.step)?;
        let svd = jac.rows(nq, nq).into_owned().svd(true, true);
        let step = min_norm_step(&svd, &r, settings.rank_tolerance);
        let mut scale = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            full_step.rows_mut(0, free).copy_from(&(scale * &step));
            retract(&state, &full_step, &mut trial);
            match field.accel_at(&trial) {
                Ok(rt) if rt.norm() < r.norm() => {
                    std::mem::swap(&mut state, &mut trial);
                    r = rt;
                    accepted = true;
                    break;
                }
                _ => scale *= 0.5,
            }
        }
        if !accepted {
            return Err(not_converged);
        }
        iterations += 1;
    }
    // The family's tangent from the Jacobian at the equilibrium, Richardson-extrapolated from
    // steps h and h/2 so that its zero singular values stand out.
    let h = settings.step;
    let (jac_h, _) = field.jacobian(&state, 0..nq, h)?;
    let (jac_h2, _) = field.jacobian(&state, 0..nq, 0.5 * h)?;
    let jac = (4.0 * jac_h2.rows(nq, nq) - jac_h.rows(nq, nq)) / 3.0;
    let svd = jac.svd(true, true);
    let s_max = svd.singular_values.max();
    let rank = svd.singular_values.iter().filter(|&&s| s > settings.rank_tolerance * s_max).count();
    let v_t = svd.v_t.as_ref().expect("Vᵀ computed");
    let family_tangent = v_t.rows(rank, nq - rank).transpose();
    Ok(Equilibrium {
        attitude_error: r_d.map(|r_d| so3::log(&(state.R_WO * r_d.transpose())).norm()),
        state,
        t,
        initial_residual,
        residual: r.norm(),
        iterations,
        singular_values: svd.singular_values.clone(),
        family_dimension: nq - rank,
        family_tangent,
    })
}

/// The closed loop linearized at a state: `δ̇ = A_lin δ` in the local coordinates
/// `δ = (δq, δx, θ, δv)` of [`linearize`].
#[derive(Debug, Clone)]
pub struct Linearization {
    /// The expansion point (an equilibrium, for the spectral statements of the module docs).
    pub state: State,
    /// Its time.
    pub t: f64,
    /// `A_lin = ∂f/∂δ` (`2(n+6)` square), `f = (q̇, ẋ, dexp⁻¹_θ ω, v̇)`.
    pub jacobian: DMatrix<f64>,
    /// `G = ∂(A v)/∂δ` (`2N × 2(n+6)`): the rolling constraints of eq. (8) linearized; at
    /// `v = 0` it is `[0, A]`.
    pub constraint_jacobian: DMatrix<f64>,
    /// An orthonormal basis `T` (`2(n+6) × (2(n+6) - 2N)`) of `ker G`, the tangent space of the
    /// state manifold `{(q, x, R, v) : A v = 0}` at the expansion point.
    pub tangent_basis: DMatrix<f64>,
    /// `Tᵀ A_lin T`: the linearization restricted to that manifold.
    pub reduced: DMatrix<f64>,
    /// `‖f‖₂` at the expansion point: 0 at an equilibrium (to its residual).
    pub rate: f64,
    /// The difference step.
    pub step: f64,
    /// From [`linearize_checked`]: `max|A_h - A_{h/2}| / max|A_lin|`, the entrywise
    /// difference of the central differences at steps `h` and `h/2`; `None` from
    /// [`linearize`].
    pub discrepancy: Option<f64>,
    /// The Baumgarte gain `α` of the system.
    pub baumgarte: f64,
    n_joints: usize,
}

impl Linearization {
    /// The state dimension `2(n+6)` of `δ`.
    pub fn dim(&self) -> usize {
        self.jacobian.nrows()
    }

    /// The configuration dimension `n + 6` of `(δq, δx, θ)`.
    pub fn n_config(&self) -> usize {
        self.n_joints + 6
    }

    /// `K = ∂v̇/∂(δq, δx, θ)`, the lower left block of `A_lin`: at an equilibrium, the
    /// Jacobian whose kernel is the tangent of the family of equilibria.
    pub fn equilibrium_jacobian(&self) -> DMatrix<f64> {
        let nc = self.n_config();
        self.jacobian.view((nc, 0), (nc, nc)).into_owned()
    }

    /// `max|A_lin T - T (Tᵀ A_lin T)| / max|A_lin|`: how far `ker G` is from invariant (0
    /// at an equilibrium up to the difference error, since `d(A v)/dt = -α A v`).
    pub fn invariance_residual(&self) -> f64 {
        let t = &self.tangent_basis;
        (&self.jacobian * t - t * &self.reduced).amax() / self.jacobian.amax()
    }

    /// `state ⊕ δ`: `q + δq`, `x + δx`, `exp(θ) R`, `v + δv`.
    pub fn perturbed(&self, delta: &DVector<f64>) -> State {
        let mut out = self.state.clone();
        retract(&self.state, delta, &mut out);
        out
    }

    /// The local coordinates `δ` of `other` (inverse of [`Linearization::perturbed`], with
    /// `θ = log(R_other Rᵀ)`).
    pub fn coordinates(&self, other: &State) -> DVector<f64> {
        let n = self.n_joints;
        let mut d = DVector::zeros(self.dim());
        d.rows_mut(0, n).copy_from(&(&other.q - &self.state.q));
        d.fixed_rows_mut::<3>(n).copy_from(&(other.p_WO - self.state.p_WO));
        let theta = so3::log(&(other.R_WO * self.state.R_WO.transpose()));
        d.fixed_rows_mut::<3>(n + 3).copy_from(&theta);
        d.rows_mut(n + 6, n + 6).copy_from(&(&other.v - &self.state.v));
        d
    }
}

/// A simple eigenvalue of the restriction to the constraint manifold with its eigenvectors,
/// in the full coordinates `δ` (see [`Linearization::mode`]).
#[derive(Debug, Clone)]
pub struct Mode {
    /// The eigenvalue `λ`.
    pub eigenvalue: Complex<f64>,
    /// The right eigenvector `u` (`A_lin u = λ u`, `u ∈ ker G`), its largest entry 1.
    pub shape: DVector<Complex<f64>>,
    /// The left eigenvector `w` on the manifold, `wᵀ u = 1` and `wᵀ u' = 0` for the other
    /// eigenvectors `u'` in `ker G`.
    pub left: DVector<Complex<f64>>,
}

impl Mode {
    /// The mode's amplitude `wᵀ δ` in a displacement `δ` on the manifold. Along the
    /// linearization from `δ(0) = ε Re u` it is `ε e^{λt}` for a real `λ` and `½ ε e^{λt}`
    /// for a complex one: `|wᵀ δ(t)|` decays (or grows) like `e^{Re λ t}`.
    pub fn amplitude(&self, delta: &DVector<f64>) -> Complex<f64> {
        self.left.iter().zip(delta.iter()).map(|(w, d)| w * d).sum()
    }

    /// `ε Re u`: a real displacement that excites this mode (and its conjugate) only.
    pub fn perturbation(&self, epsilon: f64) -> DVector<f64> {
        self.shape.map(|c| epsilon * c.re)
    }
}

/// Eigenvalues and right eigenvectors (columns).
type Eigen = (Vec<Complex<f64>>, DMatrix<Complex<f64>>);

/// Eigen decomposition of a real square matrix: eigenvalues and right eigenvectors.
fn eigen(m: &DMatrix<f64>) -> Result<Eigen, SimError> {
    let f = faer::Mat::<f64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let e = f.eigen().map_err(|_| SimError::NotConverged {
        what: "eigen decomposition",
        iterations: 0,
        residual: f64::NAN,
    })?;
    let (u, s) = (e.U(), e.S().column_vector());
    let values = (0..m.nrows()).map(|i| s[i]).collect();
    Ok((values, DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| u[(i, j)])))
}

/// The eigenvector of `m` for its eigenvalue nearest `lambda`, and that eigenvalue.
fn nearest_eigenvector(
    m: &DMatrix<f64>,
    lambda: Complex<f64>,
) -> Result<(Complex<f64>, DVector<Complex<f64>>), SimError> {
    let (values, vectors) = eigen(m)?;
    let k = (0..values.len())
        .min_by(|&i, &j| (values[i] - lambda).norm().total_cmp(&(values[j] - lambda).norm()))
        .ok_or(SimError::DimensionMismatch { what: "matrix", expected: 1, found: 0 })?;
    Ok((values[k], vectors.column(k).into_owned()))
}

impl Linearization {
    /// The mode of the restriction [`Linearization::reduced`] whose eigenvalue is nearest
    /// `eigenvalue` (from [`Spectrum::eigenvalues`], say), with its right and left
    /// eigenvectors mapped to full coordinates through [`Linearization::tangent_basis`]. Meant
    /// for simple eigenvalues (not the zero modes, which may be repeated).
    pub fn mode(&self, eigenvalue: Complex<f64>) -> Result<Mode, SimError> {
        let (lambda, u) = nearest_eigenvector(&self.reduced, eigenvalue)?;
        // Left: (Tᵀ A T)ᵀ w = λ w.
        let (_, w) = nearest_eigenvector(&self.reduced.transpose(), lambda)?;
        let t = self.tangent_basis.map(|x| Complex::new(x, 0.0));
        let mut shape = &t * u;
        let big = shape.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm()));
        shape /= big.unwrap_or(Complex::new(1.0, 0.0));
        let mut left = &t * w;
        let norm: Complex<f64> = left.iter().zip(shape.iter()).map(|(a, b)| a * b).sum();
        left /= norm;
        Ok(Mode { eigenvalue: lambda, shape, left })
    }
}

/// The closed loop linearized at `state` by central differences with step `step`: the
/// Jacobian `A_lin` of `δ̇ = f(δ)`, `δ = (δq, δx, θ, δv)`, `R = exp(θ) R_eq`,
/// `f = (q̇, ẋ, dexp⁻¹_θ ω, v̇)` (the integrators' coordinates), `v̇` from [`evaluate`]
/// (eqs. 13-19 with the Baumgarte-stabilized eq. 8); and its restriction to the constraint
/// manifold (see [`Linearization`]). `4(n+6) + 1` evaluations.
///
/// Errors: a bad step or state size; a fault at a difference point (a state at the edge of the contact
/// model's validity); a constraint Jacobian of rank below `2N`.
pub fn linearize<C: Controller + ?Sized>(
    system: &System,
    controller: &mut C,
    state: &State,
    t: f64,
    step: f64,
) -> Result<Linearization, SimError> {
    let (jac, cjac, rate) = differences(system, controller, state, t, step)?;
    assemble(system, state, t, step, jac, cjac, rate, None)
}

/// [`linearize`] at steps `h = step` and `h/2`, combined by Richardson extrapolation
/// (`(4 A_{h/2} - A_h) / 3`, fourth order), with [`Linearization::discrepancy`] the relative
/// difference of the two.
pub fn linearize_checked<C: Controller + ?Sized>(
    system: &System,
    controller: &mut C,
    state: &State,
    t: f64,
    step: f64,
) -> Result<Linearization, SimError> {
    let (jac_h, cjac_h, rate) = differences(system, controller, state, t, step)?;
    let (jac_h2, cjac_h2, _) = differences(system, controller, state, t, 0.5 * step)?;
    let jac = (4.0 * &jac_h2 - &jac_h) / 3.0;
    let cjac = (4.0 * &cjac_h2 - &cjac_h) / 3.0;
    let discrepancy = (&jac_h - &jac_h2).amax() / jac.amax();
    assemble(system, state, t, step, jac, cjac, rate, Some(discrepancy))
}

type Differences = (DMatrix<f64>, DMatrix<f64>, f64);

fn differences<C: Controller + ?Sized>(
    system: &System,
    controller: &mut C,
    state: &State,
    t: f64,
    step: f64,
) -> Result<Differences, SimError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(SimError::InvalidParameter {
            name: "difference step",
            value: step,
            expected: "finite, > 0",
        });
    }
    state.check_dimensions(system.n_joints())?;
    let mut field = Field::new(system, controller, t);
    field.eval(state)?;
    let rate = field.rate.norm();
    let dim = field.delta.len();
    let (jac, cjac) = field.jacobian(state, 0..dim, step)?;
    Ok((jac, cjac, rate))
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    system: &System,
    state: &State,
    t: f64,
    step: f64,
    jacobian: DMatrix<f64>,
    constraint_jacobian: DMatrix<f64>,
    rate: f64,
    discrepancy: Option<f64>,
) -> Result<Linearization, SimError> {
    let dim = jacobian.nrows();
    let nc = constraint_jacobian.nrows();
    // ker G from the projector I - G⁺G (eigenvalues 1 on ker G, 0 on its complement).
    let g_pinv = constraint_jacobian
        .clone()
        .svd(true, true)
        .pseudo_inverse(1e-12 * constraint_jacobian.amax())
        .map_err(|_| SimError::NotConverged {
            what: "constraint Jacobian SVD",
            iterations: 0,
            residual: f64::NAN,
        })?;
    let projector = DMatrix::identity(dim, dim) - g_pinv * &constraint_jacobian;
    let eig = projector.symmetric_eigen();
    let keep: Vec<usize> = (0..dim).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
    if keep.len() != dim - nc {
        return Err(SimError::DimensionMismatch {
            what: "tangent space of the constraint manifold",
            expected: dim - nc,
            found: keep.len(),
        });
    }
    let tangent_basis = eig.eigenvectors.select_columns(&keep);
    let reduced = tangent_basis.transpose() * &jacobian * &tangent_basis;
    Ok(Linearization {
        state: state.clone(),
        t,
        jacobian,
        constraint_jacobian,
        tangent_basis,
        reduced,
        rate,
        step,
        discrepancy,
        baumgarte: system.baumgarte(),
        n_joints: system.n_joints(),
    })
}

/// Eigenvalues of a real square matrix (faer's real Schur / eigen solver), sorted by
/// descending real part, then descending imaginary part.
fn eig(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, SimError> {
    let f = faer::Mat::<f64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let mut values = f.eigenvalues().map_err(|_| SimError::NotConverged {
        what: "eigenvalue solver",
        iterations: 0,
        residual: f64::NAN,
    })?;
    values.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(values)
}

/// The eigenvalues of `A_lin` (all `2(n+6)`, in full coordinates), sorted by descending real
/// part (then descending imaginary part). Errors: the eigen solver did not converge.
pub fn eigenvalues(lin: &Linearization) -> Result<Vec<Complex<f64>>, SimError> {
    eig(&lin.jacobian)
}

/// What an eigenvalue of `A_lin` stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeKind {
    /// A neutral direction (`|λ|` below the zero tolerance): tangent to the family of
    /// equilibria.
    Zero,
    /// A constraint direction, `λ = -α`: the decay `d(A v)/dt = -α A v` of the Baumgarte
    /// stabilization, off the constraint manifold.
    Baumgarte,
    /// A mode of the physical motion on the constraint manifold.
    Dynamic,
}

/// The spectrum of a [`Linearization`], classified.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Eigenvalues of `A_lin`, sorted as by [`eigenvalues`].
    pub eigenvalues: Vec<Complex<f64>>,
    /// The kind of each.
    pub kinds: Vec<ModeKind>,
    /// Eigenvalues of the restriction `Tᵀ A_lin T` to the constraint manifold, sorted alike.
    pub reduced: Vec<Complex<f64>>,
    /// `max|λ|` over `A_lin`.
    pub scale: f64,
    /// The absolute zero tolerance: the relative one times [`Spectrum::scale`].
    pub zero_tolerance: f64,
    /// The Baumgarte gain `α`.
    pub baumgarte: f64,
    /// `max |λ + α|` over the [`ModeKind::Baumgarte`] eigenvalues.
    pub baumgarte_deviation: f64,
    /// `max |λ_full - λ_reduced|` over the eigenvalues of `A_lin` matched to those of the
    /// restriction (each eigenvalue of the restriction takes the nearest unmatched one).
    pub restriction_mismatch: f64,
}

impl Spectrum {
    /// Classifies the eigenvalues of `lin` with the relative zero tolerance `zero_tolerance`
    /// (e.g. [`DEFAULT_ZERO_TOLERANCE`]).
    ///
    /// The restriction to the constraint manifold carries the physical motion; `A_lin` has
    /// its eigenvalues and `2N` more, at `-α` (on the quotient by the manifold's tangent,
    /// `G A_lin = -α G`). So each eigenvalue of the restriction is matched to the nearest
    /// unmatched eigenvalue of `A_lin`; the `2N` left over are the Baumgarte modes, and a
    /// matched one is a zero mode if `|λ| ≤ zero_tolerance · max|λ|`, else dynamic.
    pub fn new(lin: &Linearization, zero_tolerance: f64) -> Result<Self, SimError> {
        let eigenvalues = eigenvalues(lin)?;
        let reduced = eig(&lin.reduced)?;
        let scale = eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let tol = zero_tolerance * scale;
        let mut kinds = vec![ModeKind::Baumgarte; eigenvalues.len()];
        let mut matched = vec![false; eigenvalues.len()];
        let mut restriction_mismatch: f64 = 0.0;
        for r in &reduced {
            let best = (0..eigenvalues.len())
                .filter(|&i| !matched[i])
                .min_by(|&i, &j| {
                    (eigenvalues[i] - r).norm().total_cmp(&(eigenvalues[j] - r).norm())
                })
                .expect("A_lin has more eigenvalues than its restriction");
            matched[best] = true;
            restriction_mismatch = restriction_mismatch.max((eigenvalues[best] - r).norm());
            kinds[best] =
                if eigenvalues[best].norm() <= tol { ModeKind::Zero } else { ModeKind::Dynamic };
        }
        let alpha = lin.baumgarte;
        let baumgarte_deviation = eigenvalues
            .iter()
            .zip(&kinds)
            .filter(|(_, k)| **k == ModeKind::Baumgarte)
            .map(|(l, _)| (l + alpha).norm())
            .fold(0.0, f64::max);
        Ok(Self {
            eigenvalues,
            kinds,
            reduced,
            scale,
            zero_tolerance: tol,
            baumgarte: alpha,
            baumgarte_deviation,
            restriction_mismatch,
        })
    }

    /// How many eigenvalues are of `kind`.
    pub fn count(&self, kind: ModeKind) -> usize {
        self.kinds.iter().filter(|k| **k == kind).count()
    }

    /// The eigenvalues of `kind`, in the order of [`Spectrum::eigenvalues`].
    pub fn of_kind(&self, kind: ModeKind) -> impl Iterator<Item = Complex<f64>> + '_ {
        self.eigenvalues.iter().zip(&self.kinds).filter(move |(_, k)| **k == kind).map(|(l, _)| *l)
    }

    /// The largest real part among the [`ModeKind::Dynamic`] eigenvalues (`-∞` if there are
    /// none): negative means the equilibrium is locally asymptotically stable up to its
    /// neutral directions (exponentially attracting to its family of equilibria).
    pub fn spectral_abscissa(&self) -> f64 {
        self.of_kind(ModeKind::Dynamic).map(|l| l.re).fold(f64::NEG_INFINITY, f64::max)
    }

    /// `(max |λ|` over the zero modes, `min |λ|` over the dynamic modes`)`: a wide gap means a
    /// clear classification.
    pub fn zero_gap(&self) -> (f64, f64) {
        let zero = self.of_kind(ModeKind::Zero).map(|l| l.norm()).fold(0.0, f64::max);
        let dynamic =
            self.of_kind(ModeKind::Dynamic).map(|l| l.norm()).fold(f64::INFINITY, f64::min);
        (zero, dynamic)
    }
}

/// Settings of [`stability`] and [`critical_gain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilitySettings {
    /// Of the equilibrium refinement.
    pub equilibrium: EquilibriumSettings,
    /// Difference step of [`linearize_checked`].
    pub step: f64,
    /// Relative zero tolerance of [`Spectrum::new`].
    pub zero_tolerance: f64,
}

impl Default for StabilitySettings {
    fn default() -> Self {
        Self {
            equilibrium: EquilibriumSettings::default(),
            step: DEFAULT_STEP,
            zero_tolerance: DEFAULT_ZERO_TOLERANCE,
        }
    }
}

/// An equilibrium, the linearization there and its spectrum.
#[derive(Debug, Clone)]
pub struct Stability {
    /// The equilibrium found by [`find_equilibrium`].
    pub equilibrium: Equilibrium,
    /// The closed loop linearized there ([`linearize_checked`]).
    pub linearization: Linearization,
    /// The spectrum of that linearization.
    pub spectrum: Spectrum,
}

/// [`find_equilibrium`] from `guess`, [`linearize_checked`] there and [`Spectrum::new`].
pub fn stability<C: Controller + ?Sized>(
    system: &System,
    controller: &mut C,
    guess: &State,
    t: f64,
    settings: &StabilitySettings,
) -> Result<Stability, SimError> {
    let equilibrium = find_equilibrium(system, controller, guess, t, &settings.equilibrium)?;
    let linearization =
        linearize_checked(system, controller, &equilibrium.state, t, settings.step)?;
    let spectrum = Spectrum::new(&linearization, settings.zero_tolerance)?;
    Ok(Stability { equilibrium, linearization, spectrum })
}

/// The result of [`critical_gain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalGain {
    /// The midpoint of the final bracket.
    pub gain: f64,
    /// The final bracket `(stable side, unstable side)`.
    pub bracket: (f64, f64),
    /// The spectral abscissa at the two ends of the final bracket.
    pub abscissa: (f64, f64),
    /// How many gains were analysed.
    pub evaluations: usize,
}

/// The gain at which the equilibrium loses (or gains) local stability: bisection on
/// `k ∈ bracket` for the zero crossing of [`Spectrum::spectral_abscissa`], each `k` analysed
/// by [`stability`] of the system, controller and guess that `build(k)` returns (e.g. the
/// paper's law with `K_o = k`, eq. 18). The abscissa must change sign over `bracket`; the
/// bisection stops when the bracket is narrower than `relative_tolerance · |gain|` (or after
/// 60 halvings).
///
/// Errors: those of `build` and [`stability`]; [`SimError::InvalidParameter`] when the
/// abscissa has the same sign at both ends.
pub fn critical_gain<C: Controller>(
    mut build: impl FnMut(f64) -> Result<(System, C, State), SimError>,
    bracket: (f64, f64),
    relative_tolerance: f64,
    settings: &StabilitySettings,
) -> Result<CriticalGain, SimError> {
    let mut evaluations = 0;
    let mut abscissa = |k: f64| -> Result<f64, SimError> {
        let (system, mut controller, guess) = build(k)?;
        evaluations += 1;
        Ok(stability(&system, &mut controller, &guess, 0.0, settings)?.spectrum.spectral_abscissa())
    };
    let (mut a, mut b) = bracket;
    let (mut fa, mut fb) = (abscissa(a)?, abscissa(b)?);
    if fa.signum() == fb.signum() {
        return Err(SimError::InvalidParameter {
            name: "gain bracket (spectral abscissa at its low end)",
            value: fa,
            expected: "a sign change of the spectral abscissa over the bracket",
        });
    }
    // Keep `a` on the stable side.
    if fa > 0.0 {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    for _ in 0..60 {
        let mid = 0.5 * (a + b);
        if (b - a).abs() <= relative_tolerance * mid.abs() {
            break;
        }
        let fm = abscissa(mid)?;
        if fm < 0.0 {
            (a, fa) = (mid, fm);
        } else {
            (b, fb) = (mid, fm);
        }
    }
    Ok(CriticalGain { gain: 0.5 * (a + b), bracket: (a, b), abscissa: (fa, fb), evaluations })
}
