//! Rigid placements and their actions on points, motions and forces.

use crate::{Force, Motion};
use nalgebra::{Matrix3, Vector3};
use std::ops::Mul;

/// The placement of frame B in frame A: `rotation = R_AB`, `translation = p_AoBo_A`.
///
/// It maps B coordinates to A coordinates: `p_A = R_AB p_B + p_AoBo_A`. Composition follows
/// the monogram rule `X_AB * X_BC = X_AC`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// `R_AB`: B's axes in A coordinates.
    pub rotation: Matrix3<f64>,
    /// `p_AoBo_A`: B's origin from A's, in A coordinates.
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The placement with `rotation = R_AB` and `translation = p_AoBo_A`.
    pub const fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self { rotation, translation }
    }

    /// The identity placement (B coincides with A).
    pub fn identity() -> Self {
        Self::new(Matrix3::identity(), Vector3::zeros())
    }

    /// `X_BA` from `X_AB`.
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Self::new(rt, -(rt * self.translation))
    }

    /// A point given in B, in A coordinates.
    #[inline]
    pub fn act_point(&self, p_B: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p_B + self.translation
    }

    /// A motion given in B (at Bo), in A (at Ao).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation * m.angular;
        Motion::new(w, self.rotation * m.linear + self.translation.cross(&w))
    }

    /// A motion given in A (at Ao), in B (at Bo).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion::new(rt * m.angular, rt * (m.linear - self.translation.cross(&m.angular)))
    }

    /// A force given in B (about Bo), in A (about Ao).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rotation * f.linear;
        Force::new(self.rotation * f.angular + self.translation.cross(&lin), lin)
    }

    /// A force given in A (about Ao), in B (about Bo).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force::new(rt * (f.angular - self.translation.cross(&f.linear)), rt * f.linear)
    }
}

impl Mul for Transform {
    type Output = Transform;
    /// `X_AB * X_BC = X_AC`.
    #[inline]
    fn mul(self, x_BC: Transform) -> Transform {
        Transform::new(
            self.rotation * x_BC.rotation,
            self.rotation * x_BC.translation + self.translation,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3;
    use approx::assert_relative_eq;
    use nalgebra::Vector6;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-3.0..3.0f64).prop_map(Vector3::from)
    }
    fn transform() -> impl Strategy<Value = Transform> {
        (vec3(), vec3()).prop_map(|(phi, p)| Transform::new(so3::exp(&phi), p))
    }

    proptest! {
        #[test]
        fn group_laws(a in transform(), b in transform(), c in transform(), p in vec3()) {
            let ab_c = (a * b) * c;
            let a_bc = a * (b * c);
            assert_relative_eq!(ab_c.rotation, a_bc.rotation, epsilon = 1e-12);
            assert_relative_eq!(ab_c.translation, a_bc.translation, epsilon = 1e-12);
            let e = a * a.inverse();
            assert_relative_eq!(e.rotation, Matrix3::identity(), epsilon = 1e-12);
            assert_relative_eq!(e.translation, Vector3::zeros(), epsilon = 1e-12);
            assert_relative_eq!((a * b).act_point(&p), a.act_point(&b.act_point(&p)), epsilon = 1e-11);
        }

        #[test]
        fn motion_action_moves_the_reference_point(x in transform(), w in vec3(), v in vec3(), p_B in vec3()) {
            // The velocity of a point P of the body, computed in B and then in A, agrees.
            let m_B = Motion::new(w, v);
            let m_A = x.act_motion(&m_B);
            let vel_P_B = v + w.cross(&p_B);
            let p_A = x.act_point(&p_B);
            assert_relative_eq!(m_A.linear + m_A.angular.cross(&p_A), x.rotation * vel_P_B, epsilon = 1e-10);
            let back = x.act_inv_motion(&m_A);
            assert_relative_eq!(back.to_vector6(), m_B.to_vector6(), epsilon = 1e-11);
        }

        #[test]
        fn actions_preserve_power(x in transform(), a in prop::array::uniform6(-3.0..3.0f64), b in prop::array::uniform6(-3.0..3.0f64)) {
            let m = Motion::from_vector6(&Vector6::from_column_slice(&a));
            let f = Force::from_vector6(&Vector6::from_column_slice(&b));
            assert_relative_eq!(x.act_motion(&m).dot(&x.act_force(&f)), m.dot(&f), epsilon = 1e-9);
            assert_relative_eq!(x.act_inv_force(&x.act_force(&f)).to_vector6(), f.to_vector6(), epsilon = 1e-11);
        }
    }
}
