//! Spatial math for softgrasp, on nalgebra's fixed-size types.
//!
//! - [`so3`]: skew matrices, the exponential and logarithm of SO(3), quaternion conversion and
//!   the attitude error vector of the paper's eq. (18).
//! - [`Motion`] and [`Force`]: spatial motion (twist) and force (wrench) vectors, stored as an
//!   angular and a linear 3-vector, with the spatial cross products.
//! - [`Transform`]: a rigid placement `(R_AB, p_AoBo_A)` and its actions on points, motions and
//!   forces.
//! - [`Inertia`]: a rigid-body spatial inertia about a frame origin, additive and transformable.
//!
//! Vectors are ordered angular first (Featherstone's convention): a motion is `(ω, v)`, a force
//! is `(n, f)`, where `v` is the velocity of the point at the frame origin and `n` the moment
//! about it.
//!
//! ```
//! use softgrasp_spatial::nalgebra::{Matrix3, Vector3};
//! use softgrasp_spatial::{so3, Inertia, Motion, Transform};
//!
//! // A 2 kg point mass 1 m along x from a frame spinning about z at 3 rad/s.
//! let inertia = Inertia::from_com(2.0, Vector3::x(), Matrix3::zeros());
//! let twist = Motion::new(Vector3::new(0.0, 0.0, 3.0), Vector3::zeros());
//! assert!((inertia.kinetic_energy(&twist) - 9.0).abs() < 1e-12); // ½ m (ω r)²
//!
//! // Placements compose and invert; the exponential map gives their rotations.
//! let a_x_b = Transform::new(so3::exp(&Vector3::new(0.1, -0.2, 0.3)), Vector3::new(1.0, 2.0, 3.0));
//! let identity = a_x_b * a_x_b.inverse();
//! assert!(identity.translation.norm() < 1e-12);
//! ```

mod inertia;
pub mod so3;
mod spatial_vector;
mod transform;

pub use inertia::Inertia;
/// The nalgebra the API takes and returns (so that a user's types are the same).
pub use nalgebra;
pub use spatial_vector::{Force, Motion};
pub use transform::Transform;
