//! The state `(q, x, R; q̇, ẋ, ω)` of hand-arm and object.

use nalgebra::{DVector, DVectorView, Matrix3, Vector3};
use softgrasp_contact::ObjectState;

use crate::SimError;

/// Positions `(q, x, R)` and velocities `v = (q̇, ẋ, ω)` of the closed-loop system (model
/// notes §1).
///
/// `R_WO` lives on SO(3) and is only ever changed by left multiplication with an exponential
/// (`R ← exp(Δθ) R`, `Δθ` a world-frame rotation vector); `ω` is the object's angular velocity in
/// world coordinates, `Ṙ = [ω]× R`.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Joint angles `q` (n).
    pub q: DVector<f64>,
    /// Object centre of mass `x`, world frame.
    pub p_WO: Vector3<f64>,
    /// Object attitude `R`, world from object.
    pub R_WO: Matrix3<f64>,
    /// Velocities `v = (q̇ (n), ẋ (3), ω (3))`.
    pub v: DVector<f64>,
}

impl State {
    /// At rest at joint angles `q` with the object at `(p_WO, R_WO)`.
    pub fn at_rest(q: DVector<f64>, p_WO: Vector3<f64>, R_WO: Matrix3<f64>) -> Self {
        let n = q.len();
        Self { q, p_WO, R_WO, v: DVector::zeros(n + 6) }
    }

    /// Number of joints `n`.
    pub fn n_joints(&self) -> usize {
        self.q.len()
    }

    /// Joint velocities `q̇`.
    pub fn qd(&self) -> DVectorView<'_, f64> {
        self.v.rows(0, self.q.len())
    }

    /// Object velocity `ẋ`.
    pub fn v_WO(&self) -> Vector3<f64> {
        self.v.fixed_rows::<3>(self.q.len()).into_owned()
    }

    /// Object angular velocity `ω`, world frame.
    pub fn omega_WO(&self) -> Vector3<f64> {
        self.v.fixed_rows::<3>(self.q.len() + 3).into_owned()
    }

    /// The object part, as the contact model takes it.
    pub fn object_state(&self) -> ObjectState {
        ObjectState { p_W: self.p_WO, R_WO: self.R_WO, v_W: self.v_WO(), omega_W: self.omega_WO() }
    }

    /// Copies `other` into `self` without allocating; both must have the same number of joints.
    pub fn copy_from(&mut self, other: &State) {
        self.q.copy_from(&other.q);
        self.p_WO = other.p_WO;
        self.R_WO = other.R_WO;
        self.v.copy_from(&other.v);
    }
    /// Refuses a state whose sizes do not fit a robot of `n_joints` joints, naming the wrong
    /// one of its two lengths (`q`: `n_joints`, `v`: `n_joints + 6`).
    pub(crate) fn check_dimensions(&self, n_joints: usize) -> Result<(), SimError> {
        let mismatch =
            |what, expected, found| SimError::DimensionMismatch { what, expected, found };
        if self.q.len() != n_joints {
            return Err(mismatch("state q", n_joints, self.q.len()));
        }
        if self.v.len() != n_joints + 6 {
            return Err(mismatch("state v", n_joints + 6, self.v.len()));
        }
        Ok(())
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(self.v.iter())
            .chain(self.p_WO.iter())
            .chain(self.R_WO.iter())
            .all(|c| c.is_finite())
    }
}
