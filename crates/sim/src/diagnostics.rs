//! Energy, dissipation and friction at a state (eqs. 25-30, docs/model.md §5), and the plant
//! state a controller's diagnostics read.

use nalgebra::DVector;
use softgrasp_control::{ControlInput, Controller, EnergyTerms, PlantState};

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
    /// Constraint residual `|A v|`.
    pub constraint_residual: f64,
    /// Attitude error angle `|log(R R_dᵀ)|` (rad), for a controller with a desired attitude.
    pub attitude_error: Option<f64>,
    /// Scratch `M v`.
    scratch: DVector<f64>,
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
    out.constraint_residual = ws.constraint_velocity.norm();
    out.attitude_error = controller
        .desired_attitude(t)
        .map(|r_d| softgrasp_spatial::so3::log(&(state.R_WO * r_d.transpose())).norm());
}

/// The plant at `state` for a controller's [`Controller::diagnostics`], from a workspace that
/// [`evaluate`] has just filled there; `inertial_force` (n + 6) receives `M v̇`. Allocates
/// nothing (but to resize an `inertial_force` of another length).
pub fn plant_state<'a>(
    system: &System,
    ws: &'a Workspace,
    state: &'a State,
    t: f64,
    inertial_force: &'a mut DVector<f64>,
) -> PlantState<'a> {
    let n = system.n_joints();
    if inertial_force.len() != n + 6 {
        *inertial_force = DVector::zeros(n + 6);
    }
    ws.mass_product(system.contact().object().mass(), &ws.accel, inertial_force);
    PlantState {
        input: ControlInput {
            t,
            q: &state.q.as_slice()[..n],
            q_dot: &state.v.as_slice()[..n],
            fingertips: &ws.fingertips,
            R_WO: ws.measured_attitude,
        },
        u: ws.control.as_slice(),
        v: &state.v,
        p_WO: state.p_WO,
        R_WO: state.R_WO,
        lambda: &ws.lambda,
        contact: &ws.contact,
        inertial_force,
        bias: &ws.bias,
    }
}
