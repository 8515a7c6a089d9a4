//! The grasped rigid object: shape, mass and inertia, and its state.

use nalgebra::{Matrix3, Vector3};

use crate::{ContactError, Polyhedron};

/// A rigid convex polyhedral object: its shape in the object frame (origin at the centre of
/// mass), mass `m` and inertia `Ī` about the centre of mass in object axes (eq. 11).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidObject {
    shape: Polyhedron,
    mass: f64,
    inertia_O: Matrix3<f64>,
}

impl RigidObject {
    /// An object with a user-given inertia (for instance Table I's `diag(1.273, 0.193, 1.148)e-3`).
    ///
    /// Errors: a mass that is not finite and positive, or an inertia that is not finite,
    /// symmetric (to 1e-9 relative) and positive definite, or whose principal moments break the
    /// triangle inequality (to 1e-9 relative: no rigid body has such an inertia).
    pub fn with_inertia(
        shape: Polyhedron,
        mass: f64,
        inertia_O: Matrix3<f64>,
    ) -> Result<Self, ContactError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(ContactError::InvalidParameter {
                name: "object mass",
                value: mass,
                expected: "> 0",
            });
        }
        if !inertia_O.iter().all(|c| c.is_finite()) {
            return Err(ContactError::NonFinite { what: "object inertia" });
        }
        let asymmetry = (inertia_O - inertia_O.transpose()).amax();
        let eig = inertia_O.symmetric_eigenvalues();
        if asymmetry > 1e-9 * inertia_O.amax() || eig.min() <= 0.0 {
            return Err(ContactError::InvalidParameter {
                name: "object inertia (smallest eigenvalue)",
                value: eig.min(),
                expected: "symmetric, positive definite",
            });
        }
        // A rigid body's principal moments obey a ≤ b + c (equality for a flat body).
        let excess = 2.0 * eig.max() - eig.sum();
        if excess > 1e-9 * eig.sum() {
            return Err(ContactError::InvalidParameter {
                name: "object inertia (largest principal moment minus the sum of the others)",
                value: excess,
                expected: "<= 0: no rigid body has it (triangle inequality)",
            });
        }
        Ok(Self { shape, mass, inertia_O })
    }

    /// An object filled at uniform density, its inertia computed about the solid's centroid
    /// ([`Polyhedron::uniform_inertia`]). The dynamics take the object origin as the centre of
    /// mass; [`Polyhedron::centroid_O`] tells how far the solid's centroid is from it.
    pub fn with_uniform_density(shape: Polyhedron, mass: f64) -> Result<Self, ContactError> {
        let inertia = shape.uniform_inertia(mass.abs());
        Self::with_inertia(shape, mass, inertia)
    }

    /// The shape.
    pub fn shape(&self) -> &Polyhedron {
        &self.shape
    }

    /// The mass `m`.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The inertia `Ī` about the centre of mass, object axes.
    pub fn inertia_O(&self) -> &Matrix3<f64> {
        &self.inertia_O
    }
}

/// Position, attitude and velocities of the object, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// `x`: position of the centre of mass.
    pub p_W: Vector3<f64>,
    /// `R`: attitude, world from object (columns `r_x, r_y, r_z`, eq. 1).
    pub R_WO: Matrix3<f64>,
    /// `ẋ`: velocity of the centre of mass.
    pub v_W: Vector3<f64>,
    /// `ω`: angular velocity in world coordinates (`Ṙ = [ω]× R`).
    pub omega_W: Vector3<f64>,
}

impl ObjectState {
    /// At rest at `p_W` with attitude `R_WO`.
    pub fn at_rest(p_W: Vector3<f64>, R_WO: Matrix3<f64>) -> Self {
        Self { p_W, R_WO, v_W: Vector3::zeros(), omega_W: Vector3::zeros() }
    }
}
