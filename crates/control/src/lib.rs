//! Sensory-feedback grasp and attitude control of a grasped object (Kawamura, Tahara, Kurazume
//! and Hasegawa, eqs. 16-19).
//!
//! A [`Controller`] turns a [`ControlInput`] (time, joint state `q`, `q̇`, the fingertip
//! kinematics [`softgrasp_contact::FingertipKinematics`] and the **measured object attitude `R` only**)
//! into joint torques. It never sees the object's mass, shape, position or contact forces.
//! Its optional [`Controller::energy`] tells the simulator's energy balance which potentials it
//! stores and which power it dissipates; a controller that declares nothing still gets an exact
//! balance, with its power `q̇ᵀu` as an input. Its optional [`Controller::diagnostic_columns`]
//! and [`Controller::diagnostics`] add columns of its own to the record, computed at each
//! row from the [`PlantState`] (the true state and contact forces, which its torques never
//! see): the simulator and the record know controllers by this trait alone.
//!
//! [`PaperController`] is the paper's law `u = u_s + u_o`:
//! - stable grasping (eqs. 16-17): `u_s = A_s Σ_j J_0jᵀ (x_d - x_0j) - C q̇`,
//!   `x_d = (1/N) Σ_i x_0i`, `A_s = f_d / Σ_j r_j`;
//! - attitude regulation (eq. 18): `u_o = K_o Σ_j J_Ωjᵀ Σ_k (r_k × r_kd)`,
//!   with `Σ_k r_k × r_kd = -B` of eq. (23).
//!
//! Its diagnostic columns ([`PAPER_COLUMNS`]) are the nominal external forces `Δλ_∞` of eqs.
//! (35)-(38), computed two ways. Its three terms (grasp, damping, attitude) live in separate buffers and can be switched off
//! with [`Terms`]. The potentials [`grasp_potential`] `V_s` and [`attitude_potential`] `V_o`, and
//! the coupling power [`attitude_coupling_power`] `D`, serve the energy identity of the model
//! notes §5: the grasping part of `u_s` is `-∂V_s/∂q`, and `q̇ᵀ u_o = -dV_o/dt - D`.
//!
//! ```
//! use softgrasp_control::nalgebra::{Matrix3, Matrix3xX, Vector3};
//! use softgrasp_control::{
//!     ControlInput, Controller, FingertipKinematics, PaperController, PaperGains, Terms,
//! };
//!
//! // Two fingers on one joint each (n = 2): fingertip centres 0.2 m apart along x, each moved
//! // along x by its own joint.
//! let mut gains = PaperGains::table_ii(Matrix3::identity());
//! gains.fingertip_radii = vec![0.07; 2];
//! gains.joint_damping = vec![0.01; 2];
//! let mut controller = PaperController::new(gains, Terms::ALL)?;
//!
//! let mut tips = [FingertipKinematics::zeros(2), FingertipKinematics::zeros(2)];
//! tips[0].p_W = Vector3::new(-0.1, 0.0, 0.0);
//! tips[0].jacobian_linear = Matrix3xX::from_column_slice(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
//! tips[1].p_W = Vector3::new(0.1, 0.0, 0.0);
//! tips[1].jacobian_linear = Matrix3xX::from_column_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
//!
//! let input = ControlInput {
//!     t: 0.0, q: &[0.0, 0.0], q_dot: &[0.0, 0.0], fingertips: &tips, R_WO: Matrix3::identity(),
//! };
//! let mut u = [0.0; 2];
//! controller.torques(&input, &mut u)?;
//! // A_s = 10 N / 0.14 m; each fingertip is pushed 0.1 m toward the centroid: ±7.14 N.
//! assert!((u[0] - 10.0 / 0.14 * 0.1).abs() < 1e-12);
//! assert!((u[1] + 10.0 / 0.14 * 0.1).abs() < 1e-12);
//! assert_eq!(controller.attitude_term().norm(), 0.0); // R = R_d
//! # Ok::<(), softgrasp_control::ControlError>(())
//! ```

mod controller;
mod error;
mod nominal;
mod paper;
mod plant;
mod potentials;
mod trajectory;

pub use controller::{ControlInput, Controller, EnergyTerms};
pub use error::ControlError;
pub use nalgebra;
pub use nominal::{DELTA_LAMBDA_Q, DELTA_LAMBDA_W, DELTA_LAMBDA_X, DL_MISMATCH, PAPER_COLUMNS};
pub use paper::{PaperController, PaperGains, Potentials, Terms};
pub use plant::PlantState;
pub use potentials::{
    attitude_coupling_power, attitude_potential, fingertip_centroid, grasp_gain, grasp_potential,
};
/// The fingertips' kinematics a [`ControlInput`] carries (from softgrasp-contact).
pub use softgrasp_contact::FingertipKinematics;
/// The record's column groups a controller declares, how they repeat and when they are
/// present (from softgrasp-record).
pub use softgrasp_record::{ColumnGroup, Presence, Repeat};
pub use trajectory::{AttitudeTrajectory, MAX_WAYPOINT_RATE, MAX_WAYPOINT_TURN};

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctest;
