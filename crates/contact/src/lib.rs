//! Soft hemispherical fingertips pressing a convex polyhedral object under rolling contact, after
//! Kawamura, Tahara, Kurazume and Hasegawa, "Sensory Feedback Attitude Control for a Grasped
//! Object by a Multi-Fingered Hand-Arm System".
//!
//! - [`Polyhedron`]: convex objects from planes, from vertices, or as the paper's prism
//!   (Fig. 5, Table I); face polygons with an inside test; volume, centroid, uniform inertia.
//! - [`RigidObject`], [`ObjectState`]: mass, inertia and the state `(x, R, ẋ, ω)`.
//! - [`Fingertip`]: radius, stiffness, damping law and twist viscosity (eqs. 9, 10, 12).
//! - [`FingertipKinematics`]: the per-finger input (`x_0i`, velocities, Jacobians `J_0i`,
//!   `J_Ωi`, bias accelerations), filled by the simulator from the multibody model.
//! - [`ContactModel`] / [`ContactData`] with [`compute_contacts`] (Pinocchio style: an immutable
//!   model, preallocated data, a free function that fills the data without allocating) and
//!   [`check_contacts`], which tells when a state leaves the model's validity.
//!
//! Conventions (docs/model.md §1): `v = (q̇, ẋ, ω)` with `ω` in world coordinates;
//! `C_iY = -R n_f` points from the fingertip centre into the object; `Δr_i = C_iYᵀ (x - x_0i) -
//! Y_f`; the rows of `A` are `X_1, Z_1, X_2, Z_2, ...` (eq. 8) and `A v = 0` says that the
//! fingertip and object material points at the contact centre have equal tangential velocities.
//!
//! ```
//! use softgrasp_contact::nalgebra::{Matrix3, Matrix3xX, Vector3};
//! use softgrasp_contact::{
//!     compute_contacts, check_contacts, ContactData, ContactModel, Fingertip,
//!     FingertipKinematics, ObjectState, Polyhedron, RigidObject,
//! };
//!
//! // Table I's triangular prism, pressed on its base (face 0) by one fingertip.
//! let cross_section = [(0.092, 1.833), (0.048, 1.833), (0.048, 2.618)];
//! let shape = Polyhedron::prism(&cross_section, 0.60)?;
//! let object = RigidObject::with_uniform_density(shape, 0.037)?;
//! let model = ContactModel::new(object, vec![Fingertip::paper(0)])?;
//!
//! // A one-joint "finger": the fingertip centre 6 cm below the base, moving with q̇.
//! let n = 1;
//! let mut data = ContactData::new(&model, n);
//! let state = ObjectState::at_rest(Vector3::zeros(), Matrix3::identity());
//! let mut tip = FingertipKinematics::zeros(n);
//! tip.p_W = Vector3::new(0.0, 0.0, -0.092 - 0.060);
//! tip.jacobian_linear = Matrix3xX::from_column_slice(&[0.0, 0.0, 1.0]);
//!
//! compute_contacts(&model, &mut data, &state, &[tip])?;
//! check_contacts(&model, &data, 0.0)?;
//! let c = &data.contacts[0];
//! assert!((c.delta_r - 0.060).abs() < 1e-12);
//! assert!((c.normal_force - 1e5 * 0.010_f64.powi(2)).abs() < 1e-9); // k (r - Δr)² = 10 N
//! assert_eq!(data.constraint_rows.shape(), (2, n + 6));
//! # Ok::<(), softgrasp_contact::ContactError>(())
//! ```

mod contacts;
mod error;
mod fingertip;
mod hull;
mod object;
mod polyhedron;

pub use contacts::{ContactData, ContactModel, ContactState, check_contacts, compute_contacts};
pub use error::ContactError;
pub use fingertip::{DEFAULT_TWIST_VISCOSITY, Fingertip, FingertipKinematics};
pub use nalgebra;
pub use object::{ObjectState, RigidObject};
pub use polyhedron::{Face, FacePolygon, MAX_FACES, MAX_SECTION_SIDES, MAX_VERTICES, Polyhedron};

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctest;
