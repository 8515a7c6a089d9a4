//! URDF-loaded rigid multibody dynamics for softgrasp.
//!
//! An immutable [`Model`] is loaded from a URDF; a [`Data`] holds every buffer the algorithms
//! need, allocated once, so that no algorithm allocates. Algorithms are plain functions in the
//! Pinocchio style, `algo(&model, &mut data, ...)`, each following Featherstone's recursive
//! formulation with body-local spatial vectors:
//!
//! | function | computes |
//! |---|---|
//! | [`forward_kinematics`] | body placements `X_WB` |
//! | [`forward_kinematics_velocity`] | placements, body velocities and `J̇ q̇` bias accelerations |
//! | [`point_jacobian`], [`point_velocity`], [`point_bias_acceleration`] | world-aligned kinematics of a point fixed on a link (the paper's `J_0i`, `J_Ωi`, `J̇ q̇`) |
//! | [`joint_jacobians`] | the 6 x nv world Jacobian of every joint |
//! | [`crba`] | the joint-space mass matrix `H(q)` |
//! | [`rnea`], [`nonlinear_effects`] | inverse dynamics `τ = H q̈ + h(q, q̇)` and the bias `h` |
//! | [`aba`] | forward dynamics `q̈ = H⁻¹ (τ - h)` |
//! | [`kinematics_and_dynamics`] | `forward_kinematics_velocity`, `H` and `h` on one set of placements |
//! | [`kinetic_energy`], [`potential_energy`], [`gravity_potential`] | energies (the last from the placements already in `data`) |
//!
//! Every algorithm that takes vectors checks their sizes (also in release builds) and returns
//! a [`SizeError`] naming the argument instead of panicking.
//!
//! Joints: revolute, continuous and prismatic ones are degrees of freedom (one coordinate
//! each, in the order of [`Model::joint_names`]); fixed joints merge their child link into the
//! parent body, and every link stays a [`Frame`] that can be queried. A `<mimic>` joint moves
//! a body ([`BodyId`]) but is no coordinate: its value is `multiplier · q[master] + offset`
//! ([`Model::mimics`]), so bodies can outnumber coordinates. Loading checks every number's
//! range; doubtful inertias load with [`Model::warnings`] unless [`LoadOptions::strict`].
//!
//! ```
//! use softgrasp_multibody::nalgebra::Vector3;
//! use softgrasp_multibody::{self as mb, Data, Model};
//!
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="rod"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
//!     <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="rod"/>
//!     <axis xyz="0 1 0"/></joint>
//! </robot>"#;
//! let model = Model::from_urdf_str(urdf, "pendulum.urdf")?;
//! let mut data = Data::new(&model);
//! let q = [0.3];
//! // A point mass 0.5 m below the hinge: H = m l².
//! let h = mb::crba(&model, &mut data, &q)?;
//! assert!((h[(0, 0)] - 0.5).abs() < 1e-12);
//! // Gravity torque m g l sin(q), opposing the deflection.
//! let g = Vector3::new(0.0, 0.0, -9.81);
//! let tau = mb::nonlinear_effects(&model, &mut data, &q, &[0.0], &g)?;
//! assert!((tau[0] - 2.0 * 9.81 * 0.5 * 0.3f64.sin()).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cholesky;
mod data;
mod dynamics;
mod error;
mod kinematics;
mod model;
mod urdf;

pub use cholesky::{
    FactorError, NotPositiveDefinite, factor_mass_matrix, mass_factor_dense, mass_factor_diagonal,
    mass_factor_solve, mass_factor_solve_transposed, mass_matrix_solve,
};
pub use data::Data;
pub use dynamics::{
    aba, crba, gravity_potential, gravity_torques, kinematics_and_dynamics, kinetic_energy,
    nonlinear_effects, potential_energy, rnea,
};
pub use error::{ForwardError, ModelError, SizeError};
pub use kinematics::{
    forward_kinematics, forward_kinematics_velocity, frame_placement, joint_jacobians,
    point_bias_acceleration, point_jacobian, point_velocity,
};
pub use model::{BodyId, Frame, FrameId, JointInfo, JointKind, JointLimits, MimicJoint, Model};
/// The nalgebra the API takes and returns (so that a user's types are the same).
pub use nalgebra;
/// Largest `|q_i|` a front end's dynamics query accepts (rad or m): the command line's
/// `softgrasp dynamics` and the Python package's `Model` apply these bounds.
pub const MAX_Q: f64 = 1e4;
/// Largest `|v_i|` a dynamics query accepts (rad/s or m/s).
pub const MAX_V: f64 = 1e4;
/// Largest `|a_i|` a dynamics query accepts (rad/s² or m/s²).
pub const MAX_A: f64 = 1e6;
/// Largest `|τ_i|` a dynamics query accepts (N·m or N).
pub const MAX_TAU: f64 = 1e10;

pub use urdf::{
    INERTIA_FLOOR_M2, LoadOptions, MAX_ANGLE, MAX_INERTIA, MAX_LENGTH, MAX_LINKS, MAX_MASS,
    MAX_MULTIPLIER, MAX_RATE, MAX_URDF_BYTES, MAX_XML_DEPTH,
};
