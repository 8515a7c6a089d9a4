//! The [`Controller`] trait: what a controller sees, what it returns, and what it tells the
//! energy balance.

use nalgebra::{Matrix3, Vector3};
use softgrasp_contact::FingertipKinematics;

use softgrasp_record::ColumnGroup;

use crate::{ControlError, PlantState};

/// What a controller may see at time `t`: the joint state, the fingertip kinematics and the
/// measured object attitude. Nothing about the object's mass, shape, position or contact
/// forces.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Time, s.
    pub t: f64,
    /// Joint angles `q` (n).
    pub q: &'a [f64],
    /// Joint velocities `q̇` (n).
    pub q_dot: &'a [f64],
    /// Kinematics of each fingertip (Jacobians with n columns).
    pub fingertips: &'a [FingertipKinematics],
    /// Measured object attitude `R` (world from object).
    pub R_WO: Matrix3<f64>,
}

/// A controller's part of the energy balance `dE/dt = -(dissipation) - ...` (docs/model.md §5),
/// filled by [`Controller::energy`].
///
/// With `V_c` the potentials the controller stores and `u` its torques, the terms satisfy
/// `q̇ᵀ u = -dV_c/dt - dissipation - other` along every motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyTerms {
    /// The total energy so far: the simulator puts the kinetic energy here, the controller
    /// adds each potential it stores (`V_s`, then `V_o` for the paper's law).
    pub energy: f64,
    /// Power the controller dissipates, `≥ 0` (`q̇ᵀ C q̇` for the paper's law).
    pub dissipation: f64,
    /// The rest of the power it takes out of the system, of either sign (`D` for the paper's
    /// law; `-q̇ᵀ u` for a controller that declares no potential).
    pub other: f64,
}

/// A joint-torque controller.
///
/// Only [`Controller::torques`] is required. The other methods feed the diagnostics, with
/// defaults that suit any controller: no stored potential (the energy `E` is then kinetic,
/// elastic and gravitational only, and the controller's power `q̇ᵀu` enters the balance as
/// [`EnergyTerms::other`]), no desired attitude, and no diagnostic columns of its own.
pub trait Controller {
    /// Writes the joint torques `u` (length n) for `input`.
    fn torques(&mut self, input: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError>;

    /// Adds this controller's terms to the energy balance at `input`, where it returned `u`;
    /// `omega_W` is the object's true angular velocity (world frame).
    fn energy(
        &self,
        input: &ControlInput<'_>,
        u: &[f64],
        omega_W: &Vector3<f64>,
        terms: &mut EnergyTerms,
    ) {
        let _ = omega_W;
        terms.other -= input.q_dot.iter().zip(u).map(|(qd, u)| qd * u).sum::<f64>();
    }

    /// The attitude `R_d` the controller regulates the object to at time `t`, if any (for the
    /// record's desired attitude and attitude error).
    fn desired_attitude(&self, t: f64) -> Option<Matrix3<f64>> {
        let _ = t;
        None
    }

    /// The record's columns this controller adds (its diagnostics), in record order; none
    /// unless it declares some. Each group's [`ColumnGroup::presence`] is
    /// [`Presence::Controller`](softgrasp_record::Presence::Controller).
    fn diagnostic_columns(&self) -> &[ColumnGroup] {
        &[]
    }

    /// Writes the values of [`Controller::diagnostic_columns`] at `plant` into `out`, one per
    /// column name in order (`out.len()` is their count for the plant's joints and fingers).
    /// Called for every recorded row, never for the torques: the diagnostics may read the
    /// true state and the contact forces. Must not allocate (a run's rows allocate nothing).
    fn diagnostics(&self, plant: &PlantState<'_>, out: &mut [f64]) {
        let _ = plant;
        out.fill(f64::NAN);
    }
}
