//! Preallocated scratch of every algorithm: made once per model, reused without allocation.

use crate::Model;
use crate::error::{SizeError, check_size};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, Vector6};
use softgrasp_spatial::{Force, Inertia, Motion, Transform};

/// Results and workspaces of the algorithms, one entry per body (index [`crate::BodyId`]`.0`).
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
    /// Articulated-body bias force `pᴬ` of each body, in world coordinates (ABA).
    pub articulated_bias: Vec<Force>,
    pub(crate) aba_u_vec: Vec<Vector6<f64>>,
    pub(crate) aba_d: Vec<f64>,
    pub(crate) aba_u: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
    pub(crate) aba_v: Vec<Motion>,
    pub(crate) aba_a: Vec<Motion>,
    /// `L` of `H = Lᵀ L` ([`crate::factor_mass_matrix`], [`crate::mass_factor_dense`]).
    pub(crate) factor: crate::cholesky::TreeFactor,
    /// Each joint's motion subspace in world coordinates, at the world origin, per unit rate
    /// of the joint itself (CRBA, ABA, joint Jacobians).
    pub subspace_world: Vec<Motion>,
    /// Joint-space mass matrix `H(q)` (CRBA), nv x nv, both triangles filled.
    pub mass_matrix: DMatrix<f64>,
    /// Joint torques (RNEA, nonlinear effects), length nv.
    pub tau: DVector<f64>,
    /// Joint accelerations (ABA), length nv.
    pub ddq: DVector<f64>,
    /// World Jacobian of every body's joint, 6 x nbodies (as Pinocchio's `data.J` with its
    /// mimic columns): column `b` is body `b`'s twist per unit rate of its coordinate,
    /// `multiplier_b X_WB S_b`, at the world origin, angular rows first. The Jacobian of a
    /// body in coordinates adds, for each body `a` supporting it, column `a` into column
    /// `coordinates[a]`.
    pub joint_jacobian: Matrix6xX<f64>,
}

impl Data {
    /// Zeroed results and workspaces sized for `model`.
    pub fn new(model: &Model) -> Self {
        let (nb, nv) = (model.nbodies(), model.nv());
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
            factor: crate::cholesky::TreeFactor::new(model),
            subspace_world: vec![Motion::zeros(); nb],
            mass_matrix: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            joint_jacobian: Matrix6xX::zeros(nb),
        }
    }

    /// A `Data` made for another model is refused (bodies and coordinates must match).
    #[inline]
    pub(crate) fn check(&self, model: &Model) -> Result<(), SizeError> {
        check_size("data", model.nbodies(), self.x_world.len())?;
        check_size("data", model.nv(), self.tau.len())
    }
}
