//! Closed-loop simulation of a multi-fingered hand-arm grasping a polyhedral object with soft
//! hemispherical fingertips under rolling contact, after Kawamura, Tahara, Kurazume and
//! Hasegawa, "Sensory Feedback Attitude Control for a Grasped Object by a Multi-Fingered
//! Hand-Arm System" (eqs. 13-38), with the conventions and errata of the model notes.
//!
//! Pinocchio style: an immutable [`System`] (robot [`multibody::Model`], fingertip frames,
//! [`contact::ContactModel`], the paper's [`control::PaperController`], solver settings) and a
//! preallocated [`Workspace`]; plain functions fill the workspace.
//!
//! - [`State`]: `(q, x, R; q̇, ẋ, ω)`, `R` on SO(3), `ω` in world coordinates.
//! - [`evaluate`]: one closed-loop evaluation — kinematics, contacts (`A`, `Ȧ v`, `f_i`, twist),
//!   control torque, and the constrained dynamics `M v̇ + h = τ - Aᵀ λ`,
//!   `A v̇ = -Ȧ v - α A v`, by Cholesky of `M` and of the Schur complement `A M⁻¹ Aᵀ` (faer).
//!   Allocates nothing.
//! - [`rk4_step`], [`simulate`]: fixed-step RK4 on the group (`R ← exp(θ) R`, `θ` from
//!   `dexp⁻¹`, stage by stage) with a recording callback; the tableau-generic step also carries
//!   [`DORMAND_PRINCE`] for [`simulate_adaptive`].
//! - [`diagnostics`]: `E = ½vᵀMv + V_s + V_o + P`, every dissipation term, `D`, the exact
//!   power balance, `Δλ` from eqs. (36)-(38) and from the accelerations, `|A v|`, attitude
//!   error.
//! - [`SimError`]: setup errors and the fault events that stop a run (contact lost, contact off
//!   its face, singular KKT system, non-finite state), each with its time.
//!
//! ```
//! use contact::{ContactModel, Fingertip, Polyhedron, RigidObject};
//! use control::{PaperController, PaperGains, Terms};
//! use multibody::Model;
//! use nalgebra::{DVector, Matrix3, Vector3};
//! use softgrasp_sim::{Diagnostics, Integrator, State, System, Workspace, diagnostics, simulate};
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
//! let system = System::new(model, fingers, contact, controller)?;
//! let (mut ws, mut integ) = (Workspace::new(&system), Integrator::new(&system));
//!
//! // Fingertip centres 6 cm from the faces: 1 cm deformation, f = k (r - Δr)² = 10 N each.
//! let mut state = State::at_rest(DVector::zeros(2), Vector3::zeros(), Matrix3::identity());
//! let mut diag = Diagnostics::new(&system);
//! diagnostics(&system, &mut ws, &state, 0.0, &mut diag)?;
//! let e0 = diag.energy;
//! assert!((ws.contact.contacts[0].normal_force - 10.0).abs() < 1e-9);
//!
//! let mut samples = 0;
//! simulate(&system, &mut ws, &mut integ, &mut state, 0.0, 0.05, 1e-4, 50, |_, _, _| samples += 1)?;
//! assert_eq!(samples, 11);
//! diagnostics(&system, &mut ws, &state, 0.05, &mut diag)?;
//! assert!(diag.energy <= e0); // K_o = 0: E cannot rise (model notes §5)
//! assert!(diag.constraint_residual < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod diagnostics;
mod dynamics;
mod error;
mod integrate;
mod state;
mod system;

pub use diagnostics::{Diagnostics, compute_diagnostics, compute_energy, diagnostics};
pub use dynamics::{Workspace, evaluate};
pub use error::{KktBlock, SimError};
pub use integrate::{
    AdaptiveSettings, DORMAND_PRINCE, Integrator, RK4, Tableau, dexp_inv, rk4_step, simulate,
    simulate_adaptive,
};
pub use state::State;
pub use system::{DEFAULT_BAUMGARTE, DEFAULT_PIVOT_TOLERANCE, Finger, System};
