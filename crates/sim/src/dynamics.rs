//! One closed-loop evaluation: kinematics → contacts → control → constrained dynamics.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::{MatMut, Par};
use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, U3, Vector3};
use softgrasp_contact::{
    ContactData, FingertipKinematics, ObjectState, check_contacts, compute_contacts,
};
use softgrasp_control::{ControlInput, Controller};
use softgrasp_multibody::Data;

use crate::{Fault, KktBlock, SimError, State, System};

/// Preallocated buffers for [`evaluate`], made once per [`System`]; after a call its public
/// fields describe the evaluated state.
pub struct Workspace {
    /// Multibody scratch (placements, velocities, `H`, `h`).
    pub multibody: Data,
    /// Fingertip kinematics `x_0i`, `J_0i`, `J_Ωi`, biases.
    pub fingertips: Vec<FingertipKinematics>,
    /// Contact frames, forces, `A`, `Ȧ v`, generalized contact forces.
    pub contact: ContactData,
    /// The object part of the state.
    pub object: ObjectState,
    /// The attitude the controller was given (the true `R`).
    pub measured_attitude: Matrix3<f64>,
    /// Control torque `u` (eq. 19 for the paper's law), n.
    pub control: DVector<f64>,
    /// Generalized mass matrix `M = blockdiag(H, m I₃, R Ī Rᵀ)` (n+6)².
    pub mass: DMatrix<f64>,
    /// Bias `h`: `(½Ḣ + S) q̇` (+ gravity), `-m g`, `ω × I ω` (n+6).
    pub bias: DVector<f64>,
    /// Applied generalized force `τ = (u, 0, 0) - h - contact normal and twist terms` (n+6).
    pub applied: DVector<f64>,
    /// Accelerations `v̇ = (q̈, ẍ, ω̇)` (n+6).
    pub accel: DVector<f64>,
    /// Multipliers `λ = (λ_1X, λ_1Z, λ_2X, ...)` (2N), entering as `M v̇ = τ - Aᵀ λ`.
    pub lambda: DVector<f64>,
    /// Constraint residual `A v` (2N).
    pub constraint_velocity: DVector<f64>,
    /// Cholesky factor of `M`, block by block.
    mass_factor: MassFactor,
    /// `M⁻¹ Aᵀ` (n+6 × 2N).
    minv_at: DMatrix<f64>,
    /// `A M⁻¹ Aᵀ`, then its Cholesky factor.
    schur: DMatrix<f64>,
    /// faer scratch.
    stack: MemBuffer,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("accel", &self.accel)
            .field("lambda", &self.lambda)
            .field("control", &self.control)
            .finish_non_exhaustive()
    }
}

impl Workspace {
    /// Buffers for `system`.
    pub fn new(system: &System) -> Self {
        let n = system.n_joints();
        let nv = n + 6;
        let nc = 2 * system.n_fingers();
        let req = cholesky_scratch(n).or(cholesky_scratch(nc)).or(solve_scratch(n.max(nc), nc));
        Self {
            multibody: Data::new(system.model()),
            fingertips: vec![FingertipKinematics::zeros(n); system.fingers().len()],
            contact: ContactData::new(system.contact(), n),
            object: ObjectState::at_rest(Vector3::zeros(), Matrix3::identity()),
            measured_attitude: Matrix3::identity(),
            control: DVector::zeros(n),
            mass: DMatrix::zeros(nv, nv),
            bias: DVector::zeros(nv),
            applied: DVector::zeros(nv),
            accel: DVector::zeros(nv),
            lambda: DVector::zeros(nc),
            constraint_velocity: DVector::zeros(nc),
            mass_factor: MassFactor {
                joint: DMatrix::zeros(n, n),
                mass: 1.0,
                inertia: Cholesky::new_unchecked(Matrix3::identity()),
            },
            minv_at: DMatrix::zeros(nv, nc),
            schur: DMatrix::zeros(nc, nc),
            stack: MemBuffer::new(req),
        }
    }
}

fn cholesky_scratch(dim: usize) -> StackReq {
    llt::factor::cholesky_in_place_scratch::<f64>(dim, Par::Seq, Default::default())
}

fn solve_scratch(dim: usize, cols: usize) -> StackReq {
    llt::solve::solve_in_place_scratch::<f64>(dim, cols, Par::Seq)
}

/// A faer view of a column-major nalgebra matrix.
fn view_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = m.shape();
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

fn col_mut(v: &mut DVector<f64>) -> MatMut<'_, f64> {
    let r = v.len();
    MatMut::from_column_major_slice_mut(v.as_mut_slice(), r, 1)
}

/// In-place Cholesky `m = L Lᵀ` (lower triangle); `Err(())` if not positive definite.
fn factor(m: &mut DMatrix<f64>, stack: &mut MemBuffer) -> Result<(), ()> {
    llt::factor::cholesky_in_place(
        view_mut(m),
        Default::default(),
        Par::Seq,
        MemStack::new(stack),
        Default::default(),
    )
    .map(|_| ())
    .map_err(|_| ())
}

/// The pivot-ratio test on the squared pivots `l_ii²` of a Cholesky factor `L`: their
/// smallest over largest must reach `tol`.
fn check_pivots(
    pivots: impl Iterator<Item = f64>,
    tol: f64,
    t: f64,
    block: KktBlock,
) -> Result<(), SimError> {
    let (lo, hi) =
        pivots.map(|l| l * l).fold((f64::INFINITY, 0.0_f64), |(lo, hi), p| (lo.min(p), hi.max(p)));
    let ratio = lo / hi;
    // NaN pivots fail the comparison too.
    if ratio >= tol {
        Ok(())
    } else {
        Err(SimError::fault(
            t,
            Fault::SingularKkt { block, pivot_ratio: if ratio.is_nan() { 0.0 } else { ratio } },
        ))
    }
}

/// The diagonal of a square matrix.
fn diagonal(l: &DMatrix<f64>) -> impl Iterator<Item = f64> + '_ {
    (0..l.nrows()).map(|i| l[(i, i)])
}

/// Cholesky factor `L = blockdiag(L_H, √m I₃, L_I)` of the block-diagonal
/// `M = blockdiag(H, m I₃, R Ī Rᵀ)` (docs/model.md §2): `H` by faer, the 3 × 3 blocks in
/// closed form.
struct MassFactor {
    /// `L_H` (lower triangle), n × n.
    joint: DMatrix<f64>,
    /// The object's mass `m`.
    mass: f64,
    /// `L_I L_Iᵀ = R Ī Rᵀ`.
    inertia: Cholesky<f64, U3>,
}

impl MassFactor {
    /// Factors `M`, with the pivot-ratio test over all the pivots of `L`.
    fn factor(
        &mut self,
        h: &DMatrix<f64>,
        mass: f64,
        inertia_W: &Matrix3<f64>,
        stack: &mut MemBuffer,
        (tol, t): (f64, f64),
    ) -> Result<(), SimError> {
        let singular = SimError::fault(
            t,
            Fault::SingularKkt { block: KktBlock::MassMatrix, pivot_ratio: 0.0 },
        );
        self.joint.copy_from(h);
        factor(&mut self.joint, stack).map_err(|()| singular.clone())?;
        self.mass = mass;
        self.inertia = Cholesky::new(*inertia_W).ok_or(singular)?;
        let l_i = self.inertia.l_dirty();
        let object = [mass.sqrt(); 3].into_iter().chain((0..3).map(|k| l_i[(k, k)]));
        check_pivots(diagonal(&self.joint).chain(object), tol, t, KktBlock::MassMatrix)
    }

    /// `B ← M⁻¹ B` in place for every column of the column-major `(n+6) × c` matrix `b`.
    fn solve_in_place(&self, b: &mut [f64], stack: &mut MemBuffer) {
        let n = self.joint.nrows();
        let nv = n + 6;
        let cols = b.len() / nv;
        solve(&self.joint, MatMut::from_column_major_slice_with_stride_mut(b, n, cols, nv), stack);
        for col in b.chunks_exact_mut(nv) {
            col[n..n + 3].iter_mut().for_each(|x| *x /= self.mass);
            let w = self.inertia.solve(&Vector3::from_column_slice(&col[n + 3..]));
            col[n + 3..].copy_from_slice(w.as_slice());
        }
    }
}

/// Solves `L Lᵀ x = b` in place for every column of `b`.
fn solve(l: &DMatrix<f64>, b: MatMut<'_, f64>, stack: &mut MemBuffer) {
    let (r, c) = l.shape();
    let l = faer::MatRef::from_column_major_slice(l.as_slice(), r, c);
    llt::solve::solve_in_place(l, b, Par::Seq, MemStack::new(stack));
}

/// Fills `ws.fingertips` from the multibody kinematics: `x_0i`, `ẋ_0i`, `ω_i`,
/// `J_0i`, `J_Ωi`, `J̇_0i q̇`, `J̇_Ωi q̇` (docs/model.md §1).
/// Needs [`softgrasp_multibody::forward_kinematics_velocity`] (or the fused
/// [`softgrasp_multibody::kinematics_and_dynamics`]) at `(q, q̇)` in `ws.multibody`.
fn fingertip_kinematics(system: &System, ws: &mut Workspace) -> Result<(), SimError> {
    let model = system.model();
    for (finger, tip) in system.fingers().iter().zip(ws.fingertips.iter_mut()) {
        let data = &ws.multibody;
        tip.p_W = softgrasp_multibody::frame_placement(model, data, finger.frame)
            .act_point(&finger.p_FC_F);
        softgrasp_multibody::point_jacobian(
            model,
            data,
            finger.frame,
            &finger.p_FC_F,
            &mut tip.jacobian_linear,
            &mut tip.jacobian_angular,
        )
        .map_err(size_error)?;
        (tip.v_W, tip.omega_W) =
            softgrasp_multibody::point_velocity(model, data, finger.frame, &finger.p_FC_F);
        (tip.bias_linear, tip.bias_angular) =
            softgrasp_multibody::point_bias_acceleration(model, data, finger.frame, &finger.p_FC_F);
    }
    Ok(())
}

/// A multibody argument-size error as a [`SimError`].
fn size_error(e: softgrasp_multibody::SizeError) -> SimError {
    SimError::DimensionMismatch { what: e.argument, expected: e.expected, found: e.found }
}

/// Evaluates the closed loop of `system` and `controller` at `state` and time `t`, and returns
/// the accelerations `v̇ = (q̈, ẍ, ω̇)`. Allocates nothing (if the controller does not).
///
/// 1. multibody kinematics and the fingertip Jacobians and biases;
/// 2. contacts (eqs. 2-10): frames, `Δr_i`, forces `f_i`, rolling rows `A` (eq. 8), `Ȧ v`,
///    twist terms; checked against the model's validity (`0 < Δr_i < r_i`, contact point on
///    its face);
/// 3. the control torque `u` of the controller (eqs. 16-19 for the paper's law), which sees
///    time, joint state, fingertip kinematics and the object attitude only;
/// 4. the constrained dynamics of eqs. (13)-(15), `M v̇ + h = τ - Aᵀ λ` (docs/model.md §2), with
///    `A v̇ = -Ȧ v - α A v`: Cholesky `M = L Lᵀ`, `Y = M⁻¹ Aᵀ`, the Schur complement
///    `S = A Y`, `S λ = A M⁻¹ τ̃ + Ȧ v + α A v` and `v̇ = M⁻¹ τ̃ - Y λ`.
///
/// Errors (fault events at `t`): a non-finite state or result, a contact outside the model's
/// validity, a singular `M` or `S`.
pub fn evaluate<'w, C: Controller + ?Sized>(
    system: &System,
    ws: &'w mut Workspace,
    controller: &mut C,
    state: &State,
    t: f64,
) -> Result<&'w DVector<f64>, SimError> {
    let n = system.n_joints();
    let nv = n + 6;
    if state.q.len() != n || state.v.len() != nv {
        return Err(SimError::DimensionMismatch {
            what: "state",
            expected: n,
            found: state.q.len(),
        });
    }
    if !state.is_finite() {
        return Err(SimError::fault(t, Fault::NonFinite { what: "state" }));
    }
    let q = state.q.as_slice();
    let qd = &state.v.as_slice()[..n];

    // H, h and the kinematics on one set of placements.
    let model = system.model();
    let g = system.gravity();
    softgrasp_multibody::kinematics_and_dynamics(model, &mut ws.multibody, q, qd, g)
        .map_err(size_error)?;
    fingertip_kinematics(system, ws)?;
    ws.object = state.object_state();
    compute_contacts(system.contact(), &mut ws.contact, &ws.object, &ws.fingertips)
        .map_err(SimError::Contact)?;
    check_contacts(system.contact(), &ws.contact, system.face_margin())
        .map_err(|e| SimError::fault(t, Fault::Contact(e)))?;
    ws.measured_attitude = state.R_WO;
    let input =
        ControlInput { t, q, q_dot: qd, fingertips: &ws.fingertips, R_WO: ws.measured_attitude };
    controller
        .torques(&input, ws.control.as_mut_slice())
        .map_err(|e| SimError::from_control(t, e))?;

    // M = blockdiag(H, m I, R Ī Rᵀ) (off-diagonal blocks stay zero) and h.
    ws.mass.view_mut((0, 0), (n, n)).copy_from(&ws.multibody.mass_matrix);
    let object = system.contact().object();
    let m = object.mass();
    let inertia_W = state.R_WO * object.inertia_O() * state.R_WO.transpose();
    for k in 0..3 {
        ws.mass[(n + k, n + k)] = m;
    }
    ws.mass.fixed_view_mut::<3, 3>(n + 3, n + 3).copy_from(&inertia_W);
    ws.bias.rows_mut(0, n).copy_from(&ws.multibody.tau);
    let omega = state.omega_WO();
    ws.bias.fixed_rows_mut::<3>(n).copy_from(&(-m * g));
    ws.bias.fixed_rows_mut::<3>(n + 3).copy_from(&omega.cross(&(inertia_W * omega)));

    // τ̃ = (u, 0, 0) - h - Σ(normal terms) - Σ ∂T/∂v.
    for c in 0..nv {
        let u = if c < n { ws.control[c] } else { 0.0 };
        ws.applied[c] = u
            - ws.bias[c]
            - ws.contact.normal_generalized_force[c]
            - ws.contact.twist_generalized_force[c];
    }

    // Unconstrained accelerations and Y = M⁻¹ Aᵀ.
    let tol = system.pivot_tolerance();
    let mf = &mut ws.mass_factor;
    mf.factor(&ws.multibody.mass_matrix, m, &inertia_W, &mut ws.stack, (tol, t))?;
    ws.accel.copy_from(&ws.applied);
    mf.solve_in_place(ws.accel.as_mut_slice(), &mut ws.stack);
    let a = &ws.contact.constraint_rows;
    a.transpose_to(&mut ws.minv_at);
    mf.solve_in_place(ws.minv_at.as_mut_slice(), &mut ws.stack);

    // S λ = A v̇_free + Ȧ v + α A v.
    a.mul_to(&ws.minv_at, &mut ws.schur);
    a.mul_to(&state.v, &mut ws.constraint_velocity);
    a.mul_to(&ws.accel, &mut ws.lambda);
    ws.lambda += &ws.contact.constraint_rate;
    ws.lambda.axpy(system.baumgarte(), &ws.constraint_velocity, 1.0);
    let singular = SimError::fault(
        t,
        Fault::SingularKkt { block: KktBlock::SchurComplement, pivot_ratio: 0.0 },
    );
    factor(&mut ws.schur, &mut ws.stack).map_err(|()| singular)?;
    check_pivots(diagonal(&ws.schur), tol, t, KktBlock::SchurComplement)?;
    solve(&ws.schur, col_mut(&mut ws.lambda), &mut ws.stack);
    ws.accel.gemv(-1.0, &ws.minv_at, &ws.lambda, 1.0);

    if !ws.accel.iter().chain(ws.lambda.iter()).all(|c| c.is_finite()) {
        return Err(SimError::fault(t, Fault::NonFinite { what: "accelerations" }));
    }
    Ok(&ws.accel)
}
