//! Energy, dissipation and nominal external forces at a state (eqs. 25-38, docs/model.md §5).

use nalgebra::DVector;
use softgrasp_control::{ControlInput, Controller, EnergyTerms, PaperController};

use crate::{SimError, State, System, Workspace, evaluate};

/// Diagnostics of the closed loop at one state; made once by [`Diagnostics::new`], filled by
/// [`diagnostics`] or [`compute_diagnostics`].
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Time of the state.
    pub t: f64,
    /// `K = ½ vᵀ M v` (eq. 11).
    pub kinetic_energy: f64,
    /// `P = Σ_i k (r_i - Δr_i)³ / 3` (eq. 12).
    pub elastic_energy: f64,
    /// Potential of gravity on robot and object (0 with gravity off).
    pub gravity_potential: f64,
    /// The potential of the gravity compensation, `V_g = -V_robot(q) + m̂ gᵀ x̄` with `x̄` the
    /// fingertip centroid (`q̇ᵀ u_g = -dV_g/dt`; 0 without compensation).
    pub compensation_potential: f64,
    /// `E = K + V_c + P` (+ gravity potential + `V_g`), with `V_c` the potentials the
    /// controller stores (`V_s + V_o` for the paper's law, eqs. 29-30).
    pub energy: f64,
    /// Power the controller dissipates (`q̇ᵀ C q̇` for the paper's law).
    pub control_dissipation: f64,
    /// `Σ_i b_i (C_iYᵀ(ω - ω_i))²` (eq. 25's `T_i`, docs/model.md errata 6).
    pub twist_power: f64,
    /// `Σ_i ξ_i Δṙ_i²`.
    pub normal_damping_power: f64,
    /// The rest of the controller's power, of either sign: `D = K_o Σ_i (ω_i - ω)ᵀ B` for the
    /// paper's law (docs/model.md §5), `-q̇ᵀ u` for a controller that declares no potential.
    pub control_other_power: f64,
    /// Power of the disturbance pulses on the object, `F_dᵀ ẋ + τ_dᵀ ω`.
    pub disturbance_power: f64,
    /// The exact power balance: `dE/dt = -(dissipation + Σ b_i s_i² + Σ ξ_i Δṙ_i² + other) +
    /// disturbance power`, valid where `A v = 0` and the controller sees the true attitude.
    pub energy_rate: f64,
    /// `|(λ_iX, λ_iZ)| / f_i` per finger: the smallest friction coefficient that holds contact
    /// `i` without slipping (infinite where `f_i ≤ 0` and the tangential force is not zero).
    pub friction_ratio: Vec<f64>,
    /// `μ_i f_i - |(λ_iX, λ_iZ)|` per finger, N (empty without friction coefficients).
    pub slip_margin: Vec<f64>,
    /// Nominal external forces (eqs. 35-38), for the paper's law only.
    pub nominal_forces: Option<NominalForces>,
    /// Constraint residual `|A v|`.
    pub constraint_residual: f64,
    /// Attitude error angle `|log(R R_dᵀ)|` (rad), for a controller with a desired attitude.
    pub attitude_error: Option<f64>,
    /// Scratch `M v`.
    scratch: DVector<f64>,
}

/// `Δλ_∞ = (Δλ_q, Δλ_x, Δλ_ω)` (n+6) of eqs. (35)-(38) two ways.
#[derive(Debug, Clone, PartialEq)]
pub struct NominalForces {
    /// From eqs. (36)-(38) as printed, with docs/model.md errata 1-2.
    pub printed: DVector<f64>,
    /// `-(M v̇ + h + blockdiag(C, 0, 0) v + Σ ∂T_i/∂v)` from the computed accelerations (model
    /// notes §5).
    pub dynamics: DVector<f64>,
}

impl NominalForces {
    /// `|printed - dynamics|∞`.
    pub fn mismatch(&self) -> f64 {
        self.printed.iter().zip(&self.dynamics).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }
}

impl Diagnostics {
    /// Buffers for `system` under `controller`.
    pub fn new<C: Controller + ?Sized>(system: &System, controller: &C) -> Self {
        let nv = system.n_generalized();
        Self {
            t: 0.0,
            kinetic_energy: 0.0,
            elastic_energy: 0.0,
            gravity_potential: 0.0,
            compensation_potential: 0.0,
            energy: 0.0,
            control_dissipation: 0.0,
            twist_power: 0.0,
            normal_damping_power: 0.0,
            control_other_power: 0.0,
            disturbance_power: 0.0,
            energy_rate: 0.0,
            friction_ratio: vec![0.0; system.n_fingers()],
            slip_margin: vec![0.0; system.friction().map_or(0, <[f64]>::len)],
            nominal_forces: controller.paper().map(|_| NominalForces {
                printed: DVector::zeros(nv),
                dynamics: DVector::zeros(nv),
            }),
            constraint_residual: 0.0,
            attitude_error: controller.desired_attitude(0.0).map(|_| 0.0),
            scratch: DVector::zeros(nv),
        }
    }
}

/// Evaluates the closed loop at `state` and fills `out` ([`evaluate`] then
/// [`compute_diagnostics`]). Allocates nothing.
pub fn diagnostics<C: Controller + ?Sized>(
    system: &System,
    ws: &mut Workspace,
    controller: &mut C,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) -> Result<(), SimError> {
    evaluate(system, ws, controller, state, t)?;
    compute_diagnostics(system, ws, controller, state, t, out);
    Ok(())
}

/// Fills the energies, the dissipation terms and the predicted `dE/dt` of `out` (not Δλ, the
/// constraint residual or the attitude error) from a workspace that [`evaluate`] has just
/// filled at `state`: the part of [`compute_diagnostics`] an energy balance needs at every
/// step. Allocates nothing.
pub fn compute_energy<C: Controller + ?Sized>(
    system: &System,
    ws: &Workspace,
    controller: &C,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) {
    let n = system.n_joints();
    out.t = t;

    // K (eq. 11), then the controller's potentials (eqs. 29-30 for the paper's law).
    ws.mass_product(system.contact().object().mass(), &state.v, &mut out.scratch);
    out.kinetic_energy = 0.5 * state.v.dot(&out.scratch);
    let input = ControlInput {
        t,
        q: &state.q.as_slice()[..n],
        q_dot: &state.v.as_slice()[..n],
        fingertips: &ws.fingertips,
        R_WO: ws.measured_attitude,
    };
    // -0 is the exact additive identity (it keeps the sign of a -0 term).
    let mut terms = EnergyTerms { energy: out.kinetic_energy, dissipation: -0.0, other: -0.0 };
    controller.energy(&input, ws.control.as_slice(), &state.omega_WO(), &mut terms);

    // P (eq. 12) and gravity: -gᵀ Σ m_b p_WCb over every body (placements from evaluate; the
    // workspace's multibody data is the system model's, so its size is right).
    out.elastic_energy = ws.contact.elastic_energy();
    let g = system.gravity();
    let robot = softgrasp_multibody::gravity_potential(system.model(), &ws.multibody, g)
        .unwrap_or(f64::NAN);
    out.gravity_potential = robot - system.contact().object().mass() * g.dot(&state.p_WO);
    out.compensation_potential = system.compensated_object_mass().map_or(0.0, |m| {
        -robot + m * g.dot(&softgrasp_control::fingertip_centroid(&ws.fingertips))
    });
    out.energy =
        terms.energy + out.elastic_energy + out.gravity_potential + out.compensation_potential;

    // Dissipation and the rest of the power (eq. 25 done exactly).
    out.control_dissipation = terms.dissipation;
    out.twist_power = ws.contact.twist_power();
    out.normal_damping_power = ws.contact.normal_damping_power();
    out.control_other_power = terms.other;
    out.disturbance_power = ws.disturbance_force_W.dot(&state.v.fixed_rows::<3>(n))
        + ws.disturbance_torque_W.dot(&state.omega_WO());
    out.energy_rate = out.disturbance_power
        - (out.control_dissipation
            + out.twist_power
            + out.normal_damping_power
            + out.control_other_power);
}

/// Fills the friction ratios and slip margins of `out` from a workspace that [`evaluate`] has
/// just filled. Allocates nothing.
pub fn compute_friction(system: &System, ws: &Workspace, out: &mut Diagnostics) {
    for (i, c) in ws.contact.contacts.iter().enumerate() {
        let tangential = ws.lambda[2 * i].hypot(ws.lambda[2 * i + 1]);
        // No normal force (f = k s² - ξ Δṙ can reach 0 as a contact is lost): no μ holds it.
        out.friction_ratio[i] = match (c.normal_force > 0.0, tangential > 0.0) {
            (true, _) => tangential / c.normal_force,
            (false, true) => f64::INFINITY,
            (false, false) => 0.0,
        };
        if let Some(mu) = system.friction() {
            out.slip_margin[i] = mu[i] * c.normal_force - tangential;
        }
    }
}

/// Fills `out` from a workspace that [`evaluate`] has just filled at the same `state` (as a
/// [`crate::Simulator`] holds it after every step). Allocates nothing.
pub fn compute_diagnostics<C: Controller + ?Sized>(
    system: &System,
    ws: &Workspace,
    controller: &C,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) {
    compute_energy(system, ws, controller, state, t, out);
    compute_friction(system, ws, out);
    if let (Some(paper), Some(forces)) = (controller.paper(), out.nominal_forces.as_mut()) {
        nominal_forces(system, ws, paper, (state, t), forces, &mut out.scratch);
    }
    out.constraint_residual = ws.constraint_velocity.norm();
    out.attitude_error = controller
        .desired_attitude(t)
        .map(|r_d| softgrasp_spatial::so3::log(&(state.R_WO * r_d.transpose())).norm());
}

/// `Δλ_∞` of the paper's law two ways (eqs. 35-38, docs/model.md §5).
fn nominal_forces(
    system: &System,
    ws: &Workspace,
    paper: &PaperController,
    (state, t): (&State, f64),
    out: &mut NominalForces,
    scratch: &mut DVector<f64>,
) {
    let n = system.n_joints();
    let nv = n + 6;
    let gains = paper.gains();
    // A term switched off contributes nothing: its gain is zero in eqs. (23), (36)-(38).
    let terms = paper.terms();
    let a_s = if terms.grasp { paper.grasp_gain() } else { 0.0 };
    let k_o = if terms.attitude { gains.attitude_gain } else { 0.0 };
    let damping_on = terms.damping;
    let tips = ws.fingertips.as_slice();
    let x_d = softgrasp_control::fingertip_centroid(tips);
    let b = -softgrasp_spatial::so3::attitude_error(&state.R_WO, &paper.desired(t).0);

    // Δλ from the dynamics: -(M v̇ + h + C̃ v + Σ ∂T/∂v).
    ws.mass_product(system.contact().object().mass(), &ws.accel, scratch);
    for c in 0..nv {
        let damping = if c < n && damping_on { gains.joint_damping[c] * state.v[c] } else { 0.0 };
        out.dynamics[c] =
            -(scratch[c] + ws.bias[c] + damping + ws.contact.twist_generalized_force[c]);
    }

    // Δλ from eqs. (36)-(38) with Δf_i, Δλ_iX, Δλ_iZ of eq. (23) (docs/model.md errata 1, 2).
    let dl = &mut out.printed;
    dl.fill(0.0);
    for (i, (tip, c)) in ws.fingertips.iter().zip(&ws.contact.contacts).enumerate() {
        let (cx, cy, cz) = (
            c.frame_W.column(0).into_owned(),
            c.frame_W.column(1).into_owned(),
            c.frame_W.column(2).into_owned(),
        );
        let d = x_d - tip.p_W;
        let k_dr = k_o / c.delta_r;
        let df = c.normal_force - a_s * cy.dot(&d);
        let dlx = ws.lambda[2 * i] + a_s * cx.dot(&d) + k_dr * cz.dot(&b);
        let dlz = ws.lambda[2 * i + 1] + a_s * cz.dot(&d) - k_dr * cx.dot(&b);
        // X_iᵀ Δλ_iX + Z_iᵀ Δλ_iZ over all of (q, x, ω).
        let a = &ws.contact.constraint_rows;
        for col in 0..nv {
            dl[col] += a[(2 * i, col)] * dlx + a[(2 * i + 1, col)] * dlz;
        }
        let b_x_cy = b.cross(&cy);
        let mut dq = dl.rows_mut(0, n);
        // (36): J_0ᵀ C_Y Δf + A J_Ωᵀ (x_i - x_0i) × (x_d - x_0i)
        //       + K_o (C_Yᵀ B) J_Ωᵀ C_Y - (K_o/Δr) J_0ᵀ (B × C_Y).
        dq.gemv_tr(1.0, &tip.jacobian_linear, &(cy * df - b_x_cy * k_dr), 1.0);
        let w = (cy * c.delta_r).cross(&d) * a_s + cy * (k_o * cy.dot(&b));
        dq.gemv_tr(1.0, &tip.jacobian_angular, &w, 1.0);
        // (37): -Δf C_Y - (A (x_d - x_0i) - (K_o/Δr) B × C_Y).
        let push = d * a_s - b_x_cy * k_dr;
        let dx = -cy * df - push;
        // (38): -(C_Y × (x - x_0i)) Δf + (x - x_i) × (A (x_d - x_0i) - (K_o/Δr) B × C_Y).
        let dw = -cy.cross(&(state.p_WO - tip.p_W)) * df + (state.p_WO - c.point_W).cross(&push);
        for k in 0..3 {
            dl[n + k] += dx[k];
            dl[n + 3 + k] += dw[k];
        }
    }
}
