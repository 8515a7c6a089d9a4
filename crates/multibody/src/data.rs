//! Preallocated scratch of every algorithm: made once per model, reused without allocation.

use crate::Model;
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, Vector6};
use spatial::{Force, Inertia, Motion, Transform};

/// Results and workspaces of the algorithms, one entry per body.
///
/// Body quantities are expressed in the body's own frame.
#[derive(Clone, Debug)]
pub struct Data {
    /// `X_PB`: placement of each body in its parent body (world for root bodies).
    pub x_parent: Vec<Transform>,
    /// `X_WB`: placement of each body in the world.
    pub x_world: Vec<Transform>,
    /// Spatial velocity of each body.
    pub velocity: Vec<Motion>,
    /// Spatial acceleration of each body (bias acceleration after
    /// [`crate::forward_kinematics_velocity`]).
    pub acceleration: Vec<Motion>,
    /// Spatial force transmitted by each joint (RNEA).
    pub force: Vec<Force>,
    /// Composite rigid-body inertias in world coordinates (CRBA).
    pub composite: Vec<Inertia>,
    /// Articulated-body inertias and bias forces in world coordinates, and the joint terms
    /// `U`, `D`, `u` and world velocities and accelerations (ABA).
    pub articulated: Vec<Matrix6<f64>>,
    pub articulated_bias: Vec<Force>,
    pub(crate) aba_u_vec: Vec<Vector6<f64>>,
    pub(crate) aba_d: Vec<f64>,
    pub(crate) aba_u: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
    pub(crate) aba_v: Vec<Motion>,
    pub(crate) aba_a: Vec<Motion>,
    /// Each joint's motion subspace in world coordinates, at the world origin (CRBA, ABA,
    /// joint Jacobians).
    pub subspace_world: Vec<Motion>,
    /// Joint-space mass matrix `H(q)` (CRBA), both triangles filled.
    pub mass_matrix: DMatrix<f64>,
    /// Joint torques (RNEA, nonlinear effects).
    pub tau: DVector<f64>,
    /// Joint accelerations (ABA).
    pub ddq: DVector<f64>,
    /// World Jacobian of every joint: column `i` is joint `i`'s motion subspace in world
    /// coordinates, at the world origin.
    pub joint_jacobian: Matrix6xX<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nb = model.nv();
        Self {
            x_parent: vec![Transform::identity(); nb],
            x_world: vec![Transform::identity(); nb],
            velocity: vec![Motion::zeros(); nb],
            acceleration: vec![Motion::zeros(); nb],
            force: vec![Force::zeros(); nb],
            composite: vec![Inertia::zeros(); nb],
            articulated: vec![Matrix6::zeros(); nb],
            articulated_bias: vec![Force::zeros(); nb],
            aba_u_vec: vec![Vector6::zeros(); nb],
            aba_d: vec![0.0; nb],
            aba_u: vec![0.0; nb],
            aba_c: vec![Motion::zeros(); nb],
            aba_v: vec![Motion::zeros(); nb],
            aba_a: vec![Motion::zeros(); nb],
            subspace_world: vec![Motion::zeros(); nb],
            mass_matrix: DMatrix::zeros(nb, nb),
            tau: DVector::zeros(nb),
            ddq: DVector::zeros(nb),
            joint_jacobian: Matrix6xX::zeros(nb),
        }
    }
}
