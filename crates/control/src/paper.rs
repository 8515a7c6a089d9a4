//! The paper's sensory-feedback law `u = u_s + u_o` (eqs. 16-19) and its gains (Table II).

use nalgebra::{DVector, Matrix3, Vector3};
use softgrasp_contact::FingertipKinematics;
use softgrasp_record::ColumnGroup;
use softgrasp_spatial::so3::{attitude_error, is_rotation};

use crate::nominal::{PAPER_COLUMNS, nominal_forces};
use crate::{
    AttitudeTrajectory, ControlError, ControlInput, Controller, EnergyTerms, PlantState,
    attitude_coupling_power, attitude_potential, fingertip_centroid, grasp_gain, grasp_potential,
};

/// Gains of the paper's law (Table II) and the fingertip radii it needs for `A_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperGains {
    /// Nominal desired grasping force `f_d`, N.
    pub desired_force: f64,
    /// Fingertip radii `r_j`, m (one per finger), for `A_s = f_d / Σ_j r_j`.
    pub fingertip_radii: Vec<f64>,
    /// Diagonal of the joint damping `C`, N·m·s/rad (one per joint).
    pub joint_damping: Vec<f64>,
    /// Attitude gain `K_o`.
    pub attitude_gain: f64,
    /// Desired attitude `R_d` (world from object); with an [`AttitudeTrajectory`], its value at
    /// `t = 0`.
    pub R_d: Matrix3<f64>,
}

impl PaperGains {
    /// Table II's damping for the 5-DOF arm and the 5-, 4- and 4-DOF fingers, in that order.
    pub const TABLE_II_JOINT_DAMPING: [f64; 18] = [
        0.1673, 0.1085, 0.1225, 0.0463, 0.0295, // C_a
        0.01010, 0.01095, 0.01310, 0.00535, 0.00165, // C_1
        0.00780, 0.01300, 0.00530, 0.00165, // C_2
        0.01065, 0.01300, 0.00530, 0.00165, // C_3
    ];

    /// Table II (`f_d = 10 N`, `K_o = 0.24`, its damping) for three fingertips of Table I's
    /// radius 0.07 m, with the desired attitude `R_d` (which the paper does not give).
    pub fn table_ii(R_d: Matrix3<f64>) -> Self {
        Self {
            desired_force: 10.0,
            fingertip_radii: vec![0.070; 3],
            joint_damping: Self::TABLE_II_JOINT_DAMPING.to_vec(),
            attitude_gain: 0.24,
            R_d,
        }
    }

    /// Checks every gain; an error names the field (and index) as spelled in this struct:
    /// `f_d` and `K_o` finite and `≥ 0`, at least one radius, radii finite and `> 0`, damping
    /// finite and `≥ 0`, `R_d` a rotation.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |name, index, value, expected| {
            Err(ControlError::InvalidGain { name, index, value, expected })
        };
        if !(self.desired_force.is_finite() && self.desired_force >= 0.0) {
            return bad("desired_force", None, self.desired_force, "finite, >= 0");
        }
        if !(self.attitude_gain.is_finite() && self.attitude_gain >= 0.0) {
            return bad("attitude_gain", None, self.attitude_gain, "finite, >= 0");
        }
        if self.fingertip_radii.is_empty() {
            return bad("fingertip_radii", None, 0.0, "at least one finger");
        }
        if let Some((i, &r)) =
            self.fingertip_radii.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r > 0.0))
        {
            return bad("fingertip_radii", Some(i), r, "finite, > 0");
        }
        if let Some((i, &c)) =
            self.joint_damping.iter().enumerate().find(|(_, c)| !(c.is_finite() && **c >= 0.0))
        {
            return bad("joint_damping", Some(i), c, "finite, >= 0");
        }
        if !is_rotation(&self.R_d, 1e-9) {
            return Err(ControlError::NotARotation);
        }
        Ok(())
    }
}

/// Which terms of eq. (19) are applied; a switched-off term is computed as zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    /// Grasping `A_s Σ_j J_0jᵀ (x_d - x_0j)` (eq. 16).
    pub grasp: bool,
    /// Damping `-C q̇` (eq. 16).
    pub damping: bool,
    /// Attitude regulation `u_o` (eq. 18).
    pub attitude: bool,
}

impl Terms {
    /// All three terms: the paper's law.
    pub const ALL: Self = Self { grasp: true, damping: true, attitude: true };
}

impl Default for Terms {
    fn default() -> Self {
        Self::ALL
    }
}

/// The values of the two artificial potentials at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Potentials {
    /// `V_s = (A_s/2) Σ_i ||x_0i - x_d||²`.
    pub grasp: f64,
    /// `V_o = N K_o (3 - tr(R_dᵀ R))`.
    pub attitude: f64,
}

/// The paper's law `u = u_s + u_o` (eq. 19) with
/// `u_s = A_s Σ_j J_0jᵀ (x_d - x_0j) - C q̇` (eqs. 16-17, `A_s = f_d / Σ_j r_j`) and
/// `u_o = K_o Σ_j J_Ωjᵀ Σ_k (r_k × r_kd)` (eq. 18).
///
/// Each term is kept in its own buffer for logging; nothing is allocated after construction.
#[derive(Debug, Clone)]
pub struct PaperController {
    gains: PaperGains,
    terms: Terms,
    trajectory: AttitudeTrajectory,
    grasp_gain: f64,
    grasp: DVector<f64>,
    damping: DVector<f64>,
    attitude: DVector<f64>,
    centroid: Vector3<f64>,
    attitude_error: Vector3<f64>,
}

impl PaperController {
    /// A controller for `gains.joint_damping.len()` joints and `gains.fingertip_radii.len()`
    /// fingers. Errors: those of [`PaperGains::validate`].
    pub fn new(gains: PaperGains, terms: Terms) -> Result<Self, ControlError> {
        gains.validate()?;
        let n = gains.joint_damping.len();
        Ok(Self {
            grasp_gain: grasp_gain(gains.desired_force, &gains.fingertip_radii),
            gains,
            terms,
            trajectory: AttitudeTrajectory::Constant,
            grasp: DVector::zeros(n),
            damping: DVector::zeros(n),
            attitude: DVector::zeros(n),
            centroid: Vector3::zeros(),
            attitude_error: Vector3::zeros(),
        })
    }

    /// With `R_d` moving along `trajectory` from the gains' `R_d` (errors: those of
    /// [`AttitudeTrajectory::validate`]).
    pub fn with_trajectory(mut self, trajectory: AttitudeTrajectory) -> Result<Self, ControlError> {
        trajectory.validate(&self.gains.R_d)?;
        self.trajectory = trajectory;
        Ok(self)
    }

    /// The gains.
    pub fn gains(&self) -> &PaperGains {
        &self.gains
    }

    /// How `R_d` moves.
    pub fn trajectory(&self) -> &AttitudeTrajectory {
        &self.trajectory
    }

    /// `(R_d(t), ω_d(t))`.
    pub fn desired(&self, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
        self.trajectory.at(&self.gains.R_d, t)
    }

    /// The terms switched on.
    pub fn terms(&self) -> Terms {
        self.terms
    }

    /// Switches terms on or off.
    pub fn set_terms(&mut self, terms: Terms) {
        self.terms = terms;
    }

    /// Number of joints `n`.
    pub fn n_joints(&self) -> usize {
        self.gains.joint_damping.len()
    }

    /// Number of fingers `N`.
    pub fn n_fingers(&self) -> usize {
        self.gains.fingertip_radii.len()
    }

    /// `A_s = f_d / Σ_j r_j`.
    pub fn grasp_gain(&self) -> f64 {
        self.grasp_gain
    }

    /// Last grasping term `A_s Σ_j J_0jᵀ (x_d - x_0j)`.
    pub fn grasp_term(&self) -> &DVector<f64> {
        &self.grasp
    }

    /// Last damping term `-C q̇`.
    pub fn damping_term(&self) -> &DVector<f64> {
        &self.damping
    }

    /// Last attitude term `u_o` (eq. 18).
    pub fn attitude_term(&self) -> &DVector<f64> {
        &self.attitude
    }

    /// Last centroid `x_d` (eq. 17).
    pub fn centroid(&self) -> &Vector3<f64> {
        &self.centroid
    }

    /// Last attitude error `Σ_k r_k × r_kd = -B` (eqs. 18, 23).
    pub fn attitude_error(&self) -> &Vector3<f64> {
        &self.attitude_error
    }

    /// The potentials `V_s` and `V_o` of the law at the given fingertip positions and attitude,
    /// at time `t` (for `R_d(t)`).
    pub fn potentials(
        &self,
        fingertips: &[FingertipKinematics],
        R_WO: &Matrix3<f64>,
        t: f64,
    ) -> Potentials {
        let (r_d, _) = self.desired(t);
        Potentials {
            grasp: grasp_potential(self.grasp_gain, fingertips),
            attitude: attitude_potential(self.gains.attitude_gain, fingertips.len(), R_WO, &r_d),
        }
    }

    fn check(&self, input: &ControlInput<'_>, u: &[f64]) -> Result<(), ControlError> {
        let n = self.n_joints();
        let mismatch =
            |what, expected, found| Err(ControlError::DimensionMismatch { what, expected, found });
        if input.q.len() != n {
            return mismatch("joint angles", n, input.q.len());
        }
        if input.q_dot.len() != n {
            return mismatch("joint velocities", n, input.q_dot.len());
        }
        if u.len() != n {
            return mismatch("torque output", n, u.len());
        }
        if input.fingertips.len() != self.n_fingers() {
            return mismatch("fingertip kinematics", self.n_fingers(), input.fingertips.len());
        }
        for tip in input.fingertips {
            for jac in [&tip.jacobian_linear, &tip.jacobian_angular] {
                if jac.ncols() != n {
                    return mismatch("fingertip Jacobian columns", n, jac.ncols());
                }
            }
        }
        if !input.R_WO.iter().all(|c| c.is_finite()) {
            return Err(ControlError::NonFinite { what: "measured attitude" });
        }
        Ok(())
    }
}

impl Controller for PaperController {
    fn torques(&mut self, input: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError> {
        self.check(input, u)?;
        let n = self.n_joints();
        self.centroid = fingertip_centroid(input.fingertips);
        self.attitude_error = attitude_error(&input.R_WO, &self.desired(input.t).0);
        self.grasp.fill(0.0);
        self.attitude.fill(0.0);
        for tip in input.fingertips {
            let e = self.centroid - tip.p_W;
            for c in 0..n {
                if self.terms.grasp {
                    self.grasp[c] += self.grasp_gain * tip.jacobian_linear.column(c).dot(&e);
                }
                if self.terms.attitude {
                    self.attitude[c] += self.gains.attitude_gain
                        * tip.jacobian_angular.column(c).dot(&self.attitude_error);
                }
            }
        }
        for c in 0..n {
            self.damping[c] = if self.terms.damping {
                -self.gains.joint_damping[c] * input.q_dot[c]
            } else {
                0.0
            };
            u[c] = self.grasp[c] + self.damping[c] + self.attitude[c];
        }
        Ok(())
    }

    /// `E += V_s + V_o`, dissipation `q̇ᵀ C q̇`, other `D = K_o Σ_i (ω_i - ω)ᵀ B` (docs/model.md
    /// §5), each only while its term is on: `q̇ᵀ u = -d(V_s + V_o)/dt - q̇ᵀ C q̇ - D`. With a
    /// moving `R_d(t)`, `V_o` depends on time: `dV_o/dt = N K_o (ω - ω_d)ᵀ B`, so other also
    /// holds the tracking power `N K_o ω_dᵀ B` (docs/model.md §12).
    fn energy(
        &self,
        input: &ControlInput<'_>,
        _u: &[f64],
        omega_W: &Vector3<f64>,
        terms: &mut EnergyTerms,
    ) {
        let (tips, k_o) = (input.fingertips, self.gains.attitude_gain);
        let (r_d, omega_d) = self.desired(input.t);
        if self.terms.grasp {
            terms.energy += grasp_potential(self.grasp_gain, tips);
        }
        if self.terms.attitude {
            terms.energy += attitude_potential(k_o, tips.len(), &input.R_WO, &r_d);
            // D + N K_o ω_dᵀB = K_o Σ_i (ω_i - (ω - ω_d))ᵀB.
            let relative = omega_W - omega_d;
            terms.other += attitude_coupling_power(k_o, tips, &relative, &input.R_WO, &r_d);
        }
        if self.terms.damping {
            let c = &self.gains.joint_damping;
            terms.dissipation +=
                (0..c.len()).map(|i| c[i] * input.q_dot[i] * input.q_dot[i]).sum::<f64>();
        }
    }

    fn desired_attitude(&self, t: f64) -> Option<Matrix3<f64>> {
        Some(self.desired(t).0)
    }

    /// `Δλ_q`, `Δλ_x`, `Δλ_ω` of eqs. (35)-(38) and their mismatch ([`PAPER_COLUMNS`]).
    fn diagnostic_columns(&self) -> &[ColumnGroup] {
        PAPER_COLUMNS
    }

    fn diagnostics(&self, plant: &PlantState<'_>, out: &mut [f64]) {
        nominal_forces(self, plant, out);
    }
}
