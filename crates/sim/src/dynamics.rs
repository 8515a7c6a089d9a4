//! One closed-loop evaluation: kinematics → contacts → control → constrained dynamics.

use nalgebra::{DVector, Matrix3, Vector3};
use softgrasp_contact::{
    ContactData, FingertipKinematics, ObjectState, check_contacts, compute_contacts,
};
use softgrasp_control::{ControlInput, Controller};
use softgrasp_multibody::Data;

use crate::kkt::Kkt;
use crate::sensor::SensorState;
use crate::{Fault, SimError, State, System};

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
    /// The attitude the controller was given: the true `R`, or the sensor's
    /// ([`System::with_sensor`]) in a [`crate::Simulator`], which runs the sensor's clock; a
    /// plain [`evaluate`] on a workspace of its own gives the true `R`.
    pub measured_attitude: Matrix3<f64>,
    /// Control torque `u` (eq. 19 for the paper's law), n.
    pub control: DVector<f64>,
    /// Gravity compensation `u_g` added to `u` ([`System::with_gravity_compensation`]; zero
    /// without), n.
    pub compensation: DVector<f64>,
    /// The disturbance pulses' force and torque on the object at the evaluated time, world.
    pub disturbance_force_W: Vector3<f64>,
    /// The pulses' torque on the object at the evaluated time, N·m, world.
    pub disturbance_torque_W: Vector3<f64>,
    /// The object's inertia in world axes, `I_W = R Ī Rᵀ` (the last block of
    /// `M = blockdiag(H, m I₃, I_W)`; `H` is `multibody.mass_matrix`).
    pub inertia_W: Matrix3<f64>,
    /// Bias `h`: `(½Ḣ + S) q̇` (+ gravity), `-m g`, `ω × I ω` (n+6).
    pub bias: DVector<f64>,
    /// Applied generalized force `τ = (u + u_g, F_d, τ_d) - h - contact normal and twist
    /// terms` (n+6).
    pub applied: DVector<f64>,
    /// Accelerations `v̇ = (q̈, ẍ, ω̇)` (n+6).
    pub accel: DVector<f64>,
    /// Multipliers `λ = (λ_1X, λ_1Z, λ_2X, ...)` (2N), entering as `M v̇ = τ - Aᵀ λ`.
    pub lambda: DVector<f64>,
    /// Constraint residual `A v` (2N).
    pub constraint_velocity: DVector<f64>,
    /// `Ȧ v + α A v` (2N).
    constraint_rate: DVector<f64>,
    /// The constrained solve's buffers.
    kkt: Kkt,
    /// The attitude sensor's samples, with one.
    sensor: Option<SensorState>,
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
        Self {
            multibody: Data::new(system.model()),
            fingertips: vec![FingertipKinematics::zeros(n); system.fingers().len()],
            contact: ContactData::new(system.contact(), n),
            object: ObjectState::at_rest(Vector3::zeros(), Matrix3::identity()),
            measured_attitude: Matrix3::identity(),
            control: DVector::zeros(n),
            compensation: DVector::zeros(n),
            disturbance_force_W: Vector3::zeros(),
            disturbance_torque_W: Vector3::zeros(),
            inertia_W: Matrix3::identity(),
            bias: DVector::zeros(nv),
            applied: DVector::zeros(nv),
            accel: DVector::zeros(nv),
            lambda: DVector::zeros(nc),
            constraint_velocity: DVector::zeros(nc),
            constraint_rate: DVector::zeros(nc),
            kkt: Kkt::new(system),
            sensor: system.sensor().map(|s| SensorState::new(*s)),
        }
    }

    /// Starts the attitude sensor over at `t` with attitude `R_WO`, with room for steps up to
    /// `h_max` long; nothing without a sensor.
    pub(crate) fn start_sensor(&mut self, t: f64, R_WO: &Matrix3<f64>, h_max: f64) {
        if let Some(sensor) = self.sensor.as_mut() {
            sensor.reserve_for_step(h_max);
            sensor.reset(t, R_WO);
        }
    }

    /// The sensor's samples due over an accepted step from `(t0, R0)` to `(t1, R1)`; returns
    /// whether one is delivered by `t1` already (the evaluation at `t1` must then be redone).
    pub(crate) fn sample_sensor(
        &mut self,
        (t0, R0): (f64, &Matrix3<f64>),
        (t1, R1): (f64, &Matrix3<f64>),
    ) -> bool {
        let Some(sensor) = self.sensor.as_mut() else { return false };
        let before = sensor.read(t1);
        sensor.sample(t0, R0, t1, R1);
        sensor.read(t1) != before
    }

    /// `out ← M x` with `M = blockdiag(H, m I₃, I_W)` at the evaluated state.
    pub fn mass_product(&self, mass: f64, x: &DVector<f64>, out: &mut DVector<f64>) {
        let n = self.multibody.mass_matrix.nrows();
        out.rows_mut(0, n).gemv(1.0, &self.multibody.mass_matrix, &x.rows(0, n), 0.0);
        for k in 0..3 {
            out[n + k] = mass * x[n + k];
        }
        let w = self.inertia_W * x.fixed_rows::<3>(n + 3);
        out.fixed_rows_mut::<3>(n + 3).copy_from(&w);
    }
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
///    `A v̇ = -Ȧ v - α A v`: `M = Lᵀ L` along the kinematic tree, `Y = L⁻ᵀ Aᵀ`, the Schur
///    complement `S = Yᵀ Y`, `S λ = Yᵀ L⁻ᵀ τ̃ + Ȧ v + α A v`, `v̇ = L⁻¹ (L⁻ᵀ τ̃ - Y λ)`.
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
    state.check_dimensions(n)?;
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
    // The attitude the controller sees: the sensor's last delivery once a simulator has
    // started it, else exact (a one-off evaluation, the linearization).
    ws.measured_attitude = ws.sensor.as_ref().and_then(|s| s.read(t)).unwrap_or(state.R_WO);
    let input =
        ControlInput { t, q, q_dot: qd, fingertips: &ws.fingertips, R_WO: ws.measured_attitude };
    controller
        .torques(&input, ws.control.as_mut_slice())
        .map_err(|e| SimError::from_control(t, e))?;

    // Gravity compensation u_g = g(q) - (m̂/N) Σ_i J_0iᵀ g (docs/model.md §12).
    if let Some(object_mass) = system.compensated_object_mass() {
        softgrasp_multibody::gravity_torques(
            model,
            &ws.multibody,
            g,
            ws.compensation.as_mut_slice(),
        )
        .map_err(size_error)?;
        let share = g * (-object_mass / system.n_fingers() as f64);
        for tip in &ws.fingertips {
            ws.compensation.gemv_tr(1.0, &tip.jacobian_linear, &share, 1.0);
        }
    }
    (ws.disturbance_force_W, ws.disturbance_torque_W) = system.disturbance_at(t);

    // h, with I_W = R Ī Rᵀ.
    let object = system.contact().object();
    let m = object.mass();
    ws.inertia_W = state.R_WO * object.inertia_O() * state.R_WO.transpose();
    ws.bias.rows_mut(0, n).copy_from(&ws.multibody.tau);
    let omega = state.omega_WO();
    ws.bias.fixed_rows_mut::<3>(n).copy_from(&(-m * g));
    ws.bias.fixed_rows_mut::<3>(n + 3).copy_from(&omega.cross(&(ws.inertia_W * omega)));

    // τ̃ = (u + u_g, F_d, τ_d) - h - Σ(normal terms) - Σ ∂T/∂v.
    for c in 0..nv {
        let input = match c {
            c if c < n => ws.control[c] + ws.compensation[c],
            c if c < n + 3 => ws.disturbance_force_W[c - n],
            c => ws.disturbance_torque_W[c - n - 3],
        };
        ws.applied[c] = input
            - ws.bias[c]
            - ws.contact.normal_generalized_force[c]
            - ws.contact.twist_generalized_force[c];
    }

    // A v, and the constraint rate Ȧ v + α A v.
    let a = &ws.contact.constraint_rows;
    a.mul_to(&state.v, &mut ws.constraint_velocity);
    ws.constraint_rate.copy_from(&ws.contact.constraint_rate);
    ws.constraint_rate.axpy(system.baumgarte(), &ws.constraint_velocity, 1.0);

    // M v̇ = τ̃ - Aᵀ λ with A v̇ = -(Ȧ v + α A v).
    ws.kkt.solve(
        model,
        &mut ws.multibody,
        (m, &state.R_WO),
        &ws.applied,
        a,
        &ws.constraint_rate,
        (&mut ws.accel, &mut ws.lambda),
        (system.pivot_tolerance(), t),
    )?;
    Ok(&ws.accel)
}
