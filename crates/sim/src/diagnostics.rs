//! Energy, dissipation and nominal external forces at a state (eqs. 25-38, model notes §5).

use nalgebra::DVector;

use crate::{SimError, State, System, Workspace, evaluate};

/// Diagnostics of the closed loop at one state; made once by [`Diagnostics::new`], filled by
/// [`diagnostics`].
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Time of the state.
    pub t: f64,
    /// `K = ½ vᵀ M v` (eq. 11).
    pub kinetic_energy: f64,
    /// `V_s = (A_s/2) Σ_i ||x_0i - x_d||²` (eq. 29, errata 5).
    pub grasp_potential: f64,
    /// `V_o = N K_o (3 - tr(R_dᵀ R))` (eq. 30).
    pub attitude_potential: f64,
    /// `P = Σ_i k (r_i - Δr_i)³ / 3` (eq. 12).
    pub elastic_energy: f64,
    /// Potential of gravity on robot and object (0 with gravity off).
    pub gravity_potential: f64,
    /// `E = K + V_s + V_o + P` (+ gravity potential).
    pub energy: f64,
    /// `q̇ᵀ C q̇`.
    pub joint_damping_power: f64,
    /// `Σ_i b_i (C_iYᵀ(ω - ω_i))²` (eq. 25's `T_i`, errata 6).
    pub twist_power: f64,
    /// `Σ_i ξ_i Δṙ_i²`.
    pub normal_damping_power: f64,
    /// `D = K_o Σ_i (ω_i - ω)ᵀ B` (model notes §5); no sign.
    pub attitude_cross_power: f64,
    /// The exact power balance: `dE/dt = -(q̇ᵀCq̇ + Σ b_i s_i² + Σ ξ_i Δṙ_i² + D)`, valid where
    /// `A v = 0`.
    pub energy_rate: f64,
    /// `(Δλ_q, Δλ_x, Δλ_ω)` (n+6) from eqs. (36)-(38) as printed, with errata 1-2.
    pub delta_lambda_printed: DVector<f64>,
    /// `(Δλ_q, Δλ_x, Δλ_ω) = -(M v̇ + h + blockdiag(C, 0, 0) v + Σ ∂T_i/∂v)` from the computed
    /// accelerations (model notes §5).
    pub delta_lambda_dynamics: DVector<f64>,
    /// Constraint residual `|A v|`.
    pub constraint_residual: f64,
    /// Attitude error angle `|log(R R_dᵀ)|`, rad.
    pub attitude_error: f64,
    /// Scratch `M v`.
    scratch: DVector<f64>,
}

impl Diagnostics {
    /// Buffers for `system`.
    pub fn new(system: &System) -> Self {
        let nv = system.nv();
        Self {
            t: 0.0,
            kinetic_energy: 0.0,
            grasp_potential: 0.0,
            attitude_potential: 0.0,
            elastic_energy: 0.0,
            gravity_potential: 0.0,
            energy: 0.0,
            joint_damping_power: 0.0,
            twist_power: 0.0,
            normal_damping_power: 0.0,
            attitude_cross_power: 0.0,
            energy_rate: 0.0,
            delta_lambda_printed: DVector::zeros(nv),
            delta_lambda_dynamics: DVector::zeros(nv),
            constraint_residual: 0.0,
            attitude_error: 0.0,
            scratch: DVector::zeros(nv),
        }
    }

    /// `|Δλ_printed - Δλ_dynamics|∞`.
    pub fn delta_lambda_mismatch(&self) -> f64 {
        (&self.delta_lambda_printed - &self.delta_lambda_dynamics).amax()
    }
}

/// Evaluates the closed loop at `state` and fills `out` ([`evaluate`] then
/// [`compute_diagnostics`]). Allocates nothing.
pub fn diagnostics(
    system: &System,
    ws: &mut Workspace,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) -> Result<(), SimError> {
    evaluate(system, ws, state, t)?;
    compute_diagnostics(system, ws, state, t, out);
    Ok(())
}

/// Fills the energies, the dissipation terms, `D` and the predicted `dE/dt` of `out` (not Δλ,
/// the constraint residual or the attitude error) from a workspace that [`evaluate`] has just
/// filled at `state`: the part of [`compute_diagnostics`] an energy balance needs at every
/// step. Allocates nothing.
pub fn compute_energy(
    system: &System,
    ws: &Workspace,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) {
    let n = system.n_joints();
    let gains = system.controller().gains();
    let (a_s, k_o) = (system.grasp_gain(), gains.attitude_gain);
    let tips = ws.fingertips.as_slice();
    let omega = state.omega_WO();
    out.t = t;

    // Energies (eqs. 11, 12, 29, 30).
    out.scratch.gemv(1.0, &ws.mass, &state.v, 0.0);
    out.kinetic_energy = 0.5 * state.v.dot(&out.scratch);
    out.grasp_potential = control::grasp_potential(a_s, tips);
    out.attitude_potential = control::attitude_potential(k_o, tips.len(), &state.R_WO, &gains.R_d);
    out.elastic_energy = ws.contact.elastic_energy();
    let g = system.gravity();
    // -gᵀ Σ m_i p_WCi over the bodies (placements from evaluate's CRBA), and the object's.
    let model = system.model();
    let robot: f64 = (0..n)
        .map(|i| {
            let (x_WB, inertia) = (&ws.multibody.x_world[i], &model.inertias[i]);
            -g.dot(&(x_WB.rotation * inertia.first_moment + x_WB.translation * inertia.mass))
        })
        .sum();
    out.gravity_potential = robot - system.contact().object().mass() * g.dot(&state.p_WO);
    out.energy = out.kinetic_energy
        + out.grasp_potential
        + out.attitude_potential
        + out.elastic_energy
        + out.gravity_potential;

    // Dissipation and the indefinite term (eq. 25 done exactly).
    out.joint_damping_power =
        (0..n).map(|i| gains.joint_damping[i] * state.v[i] * state.v[i]).sum();
    out.twist_power = ws.contact.twist_power();
    out.normal_damping_power = ws.contact.normal_damping_power();
    out.attitude_cross_power =
        control::attitude_coupling_power(k_o, tips, &omega, &state.R_WO, &gains.R_d);
    out.energy_rate = -(out.joint_damping_power
        + out.twist_power
        + out.normal_damping_power
        + out.attitude_cross_power);
}

/// Fills `out` from a workspace that [`evaluate`] has just filled at the same `state` (as the
/// recorder of [`crate::simulate`] receives it). Allocates nothing.
pub fn compute_diagnostics(
    system: &System,
    ws: &Workspace,
    state: &State,
    t: f64,
    out: &mut Diagnostics,
) {
    compute_energy(system, ws, state, t, out);
    let n = system.n_joints();
    let nv = n + 6;
    let gains = system.controller().gains();
    let (a_s, k_o) = (system.grasp_gain(), gains.attitude_gain);
    let tips = ws.fingertips.as_slice();
    let x_d = control::fingertip_centroid(tips);
    let b = -spatial::so3::attitude_error(&state.R_WO, &gains.R_d);

    // Δλ from the dynamics: -(M v̇ + h + C̃ v + Σ ∂T/∂v).
    out.scratch.gemv(1.0, &ws.mass, &ws.accel, 0.0);
    for c in 0..nv {
        let damping = if c < n { gains.joint_damping[c] * state.v[c] } else { 0.0 };
        out.delta_lambda_dynamics[c] =
            -(out.scratch[c] + ws.bias[c] + damping + ws.contact.twist_generalized_force[c]);
    }

    // Δλ from eqs. (36)-(38) with Δf_i, Δλ_iX, Δλ_iZ of eq. (23) (errata 1, 2).
    let dl = &mut out.delta_lambda_printed;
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

    out.constraint_residual = ws.constraint_velocity.norm();
    out.attitude_error = spatial::so3::log(&(state.R_WO * gains.R_d.transpose())).norm();
}
