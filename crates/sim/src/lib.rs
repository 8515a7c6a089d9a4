//! Closed-loop simulation of a multi-fingered hand-arm grasping a polyhedral object with soft
//! hemispherical fingertips under rolling contact, after Kawamura, Tahara, Kurazume and
//! Hasegawa, "Sensory Feedback Attitude Control for a Grasped Object by a Multi-Fingered
//! Hand-Arm System" (eqs. 13-38), with the conventions and errata of `docs/model.md`.
//!
//! Pinocchio style: an immutable [`System`] (robot [`softgrasp_multibody::Model`], fingertip
//! frames, [`softgrasp_contact::ContactModel`], solver settings), any
//! [`softgrasp_control::Controller`], and a preallocated [`Workspace`]; plain functions fill
//! the workspace, and a [`Simulator`] holds them all with the state and steps them.
//!
//! - [`State`]: `(q, x, R; q̇, ẋ, ω)`, `R` on SO(3), `ω` in world coordinates.
//! - [`evaluate`]: one closed-loop evaluation — kinematics, contacts (`A`, `Ȧ v`, `f_i`, twist),
//!   control torque, and the constrained dynamics `M v̇ + h = τ - Aᵀ λ`,
//!   `A v̇ = -Ȧ v - α A v`, by the factorization `M = Lᵀ L` along the kinematic tree and a
//!   Cholesky factorization (nalgebra's) of the Schur complement `A M⁻¹ Aᵀ`.
//!   Allocates nothing.
//! - [`Simulator`]: [`Simulator::step`] and [`Simulator::run_until`] with an observer, by
//!   fixed-step RK4, Dormand-Prince 5(4) or the linearly implicit Rosenbrock-W method
//!   [`ROS34PW2`] on the group (`R ← exp(θ) R`, `θ` from [`dexp_inv`], stage by stage;
//!   [`Integration`]). Allocates nothing per step.
//! - [`diagnostics`]: `E = ½vᵀMv + V_c + P` (`V_c` the controller's potentials), every
//!   dissipation term, the exact power balance, `|A v|`, attitude error; [`plant_state`],
//!   what a controller's own diagnostic columns read (`Δλ` of eqs. 36-38 for the paper's
//!   law).
//! - Local stability by linearization: [`find_equilibrium`] (a rest state, minimum-norm
//!   Gauss-Newton, with the dimension of its family of equilibria), [`linearize()`] /
//!   [`linearize_checked`] (the closed-loop Jacobian in the integrators' local coordinates, by
//!   central differences, restricted to the constraint manifold), [`Spectrum`] (zero, Baumgarte
//!   and dynamic modes, [`Spectrum::spectral_abscissa`]), [`stability`] and [`critical_gain`];
//!   the zero modes explained and the paper geometry's numbers are in [`mod@linearize`].
//! - [`SimError`]: setup errors, and the fault events that stop a run
//!   ([`SimError::Fault`]: contact lost, contact off its face, singular KKT system, non-finite
//!   state), each with its time.
//!
//! ```
//! use softgrasp_sim::contact::{ContactModel, Fingertip, Polyhedron, RigidObject};
//! use softgrasp_sim::control::{PaperController, PaperGains, Terms};
//! use softgrasp_sim::multibody::Model;
//! use softgrasp_sim::nalgebra::{DVector, Matrix3, Vector3};
//! use softgrasp_sim::{Diagnostics, Integration, Simulator, State, System, compute_diagnostics};
//! use std::ops::ControlFlow;
//!
//! // Two opposing prismatic fingers along y pinch a 0.1 m cube (faces at ±0.05 m).
//! let finger = |name: &str, y: f64, axis: f64| format!(
//!     r#"<joint name="{name}" type="prismatic"><parent link="world"/><child link="{name}_tip"/>
//!        <origin xyz="0 {y} 0"/><axis xyz="0 {axis} 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
//!        <link name="{name}_tip"><inertial><mass value="0.1"/>
//!        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>"#);
//! let urdf = format!(r#"<robot name="pinch"><link name="world"/>{}{}</robot>"#,
//!     finger("left", -0.11, 1.0), finger("right", 0.11, -1.0));
//! let model = Model::from_urdf_str(&urdf, "pinch.urdf")?;
//! let fingers = System::finger_frames(&model, &["left_tip", "right_tip"])?;
//! let planes: Vec<(Vector3<f64>, f64)> = [Vector3::x(), Vector3::y(), Vector3::z()]
//!     .iter().flat_map(|n| [(-n, 0.05), (*n, 0.05)]).collect();
//! let object = RigidObject::with_uniform_density(Polyhedron::from_planes(&planes)?, 0.05)?;
//! // Face 2 has normal -y (finger "left"), face 3 normal +y.
//! let contact = ContactModel::new(object, vec![Fingertip::paper(2), Fingertip::paper(3)])?;
//! let gains = PaperGains {
//!     desired_force: 10.0, fingertip_radii: vec![0.07; 2], joint_damping: vec![2.0; 2],
//!     attitude_gain: 0.0, R_d: Matrix3::identity(),
//! };
//! let controller = PaperController::new(gains, Terms::ALL)?;
//! let system = System::new(model, fingers, contact)?;
//!
//! // Fingertip centres 6 cm from the faces: 1 cm deformation, f = k (r - Δr)² = 10 N each.
//! let start = State::at_rest(DVector::zeros(2), Vector3::zeros(), Matrix3::identity());
//! let mut sim = Simulator::new(system, controller, Integration::Rk4 { step: 1e-4 }, start, 0.0)?;
//! assert!((sim.workspace().contact.contacts[0].normal_force - 10.0).abs() < 1e-9);
//! let mut diag = Diagnostics::new(sim.system(), sim.controller());
//! let energy = |sim: &Simulator<PaperController>, diag: &mut Diagnostics| {
//!     compute_diagnostics(sim.system(), sim.workspace(), sim.controller(), sim.state(), sim.t(), diag);
//!     diag.energy
//! };
//! let e0 = energy(&sim, &mut diag);
//!
//! let mut steps = 0;
//! sim.run_until(0.05, |_| { steps += 1; ControlFlow::Continue(()) })?;
//! assert_eq!(steps, 500);
//! assert!(energy(&sim, &mut diag) <= e0); // K_o = 0: E cannot rise (docs/model.md)
//! assert!(diag.constraint_residual < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod diagnostics;
mod dynamics;
mod error;
mod integrate;
mod kkt;
pub mod linearize;
mod rosenbrock;
mod sensor;
mod simulator;
mod state;
mod system;

pub use diagnostics::{
    Diagnostics, compute_diagnostics, compute_energy, compute_friction, diagnostics, plant_state,
};
pub use dynamics::{Workspace, evaluate};
pub use error::{Fault, KktBlock, SimError};
pub use integrate::{DORMAND_PRINCE, RK4, Tableau, dexp_inv};
pub use linearize::{
    CriticalGain, DEFAULT_STEP, DEFAULT_ZERO_TOLERANCE, Equilibrium, EquilibriumSettings,
    Linearization, Mode, ModeKind, Spectrum, Stability, StabilitySettings, critical_gain,
    eigenvalues, find_equilibrium, linearize, linearize_checked, stability,
};
pub use nalgebra;
pub use rosenbrock::{DEFAULT_JACOBIAN_STEPS, ROS34PW2, WTableau};
pub use sensor::MAX_SAMPLES_IN_FLIGHT;
pub use simulator::{AdaptiveSettings, Integration, Simulator};
/// The contact model a [`System`] is built from (a user's version is then the same).
pub use softgrasp_contact as contact;
/// The controllers a [`Simulator`] runs.
pub use softgrasp_control as control;
/// The robot's model a [`System`] is built from.
pub use softgrasp_multibody as multibody;
pub use state::State;
pub use system::{
    DEFAULT_BAUMGARTE, DEFAULT_PIVOT_TOLERANCE, Disturbance, Finger, SensorSettings, System,
};
