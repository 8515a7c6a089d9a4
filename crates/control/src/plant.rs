//! What a controller's diagnostics may read: the plant at one evaluated state, the true state
//! and the contact forces included, which its torques never see.

use nalgebra::{DVector, Matrix3, Vector3};
use softgrasp_contact::ContactData;

use crate::ControlInput;

/// The closed loop at one evaluated state, as the simulator hands it to
/// [`Controller::diagnostics`](crate::Controller::diagnostics). `v` and the vectors of
/// generalized forces are ordered `(q̇, ẋ, ω)`, length `n + 6`.
#[derive(Debug, Clone, Copy)]
pub struct PlantState<'a> {
    /// What the controller saw (its measured attitude among it).
    pub input: ControlInput<'a>,
    /// The torques it returned, `u` (n).
    pub u: &'a [f64],
    /// `v = (q̇, ẋ, ω)`: joint velocities, object velocity and angular velocity (world).
    pub v: &'a DVector<f64>,
    /// The object's true position, world.
    pub p_WO: Vector3<f64>,
    /// The object's true attitude (world from object).
    pub R_WO: Matrix3<f64>,
    /// The rolling-constraint multipliers `λ` (2 per finger, eq. 13).
    pub lambda: &'a DVector<f64>,
    /// The contacts: frames, normal forces, constraint rows and twist forces.
    pub contact: &'a ContactData,
    /// `M v̇`, the generalized inertial force of the computed accelerations.
    pub inertial_force: &'a DVector<f64>,
    /// `h`, the bias forces (Coriolis, centrifugal, gravity).
    pub bias: &'a DVector<f64>,
}
