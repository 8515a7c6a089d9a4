//! Articulated-body inertias: general symmetric 6x6 matrices, angular rows and columns first.

use crate::Transform;
use crate::so3::skew;
use nalgebra::{Matrix3, Matrix6};

/// Express a 6x6 inertia-like matrix `ia_B` (motion to force, in B) in A: `X_BAᵀ ia_B X_BA`,
/// where `x_AB` places B in A and `X_BA` is the motion transform from A to B coordinates.
///
/// With `Y = diag(R, R) ia diag(R, R)ᵀ = [A B; Bᵀ C]` and `P = [p]x`, the result is
/// `[A + P Bᵀ - (B + P C) P,  B + P C;  Bᵀ - C P,  C]`.
pub fn transformed(ia_B: &Matrix6<f64>, x_AB: &Transform) -> Matrix6<f64> {
    let r = &x_AB.rotation;
    let rt = r.transpose();
    let a: Matrix3<f64> = r * ia_B.fixed_view::<3, 3>(0, 0) * rt;
    let b: Matrix3<f64> = r * ia_B.fixed_view::<3, 3>(0, 3) * rt;
    let c: Matrix3<f64> = r * ia_B.fixed_view::<3, 3>(3, 3) * rt;
    let p = skew(&x_AB.translation);
    let b_pc = b + p * c;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(a + p * b.transpose() - b_pc * p));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b_pc);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b_pc.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Force, Motion, so3};
    use approx::assert_relative_eq;
    use nalgebra::{Vector3, Vector6};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn matches_explicit_congruence(
            phi in prop::array::uniform3(-3.0..3.0f64),
            p in prop::array::uniform3(-2.0..2.0f64),
            g in prop::collection::vec(-1.0..1.0f64, 36),
            v in prop::array::uniform6(-1.0..1.0f64),
        ) {
            let x = Transform::new(so3::exp(&Vector3::from(phi)), Vector3::from(p));
            let g = Matrix6::from_column_slice(&g);
            let ia = g * g.transpose();
            // Apply to a motion in A: to B, through ia, back to A as a force.
            let v_A = Motion::from_vector6(&Vector6::from_column_slice(&v));
            let f_B = Force::from_vector6(&(ia * x.act_inv_motion(&v_A).to_vector6()));
            let expected = x.act_force(&f_B).to_vector6();
            let t = transformed(&ia, &x);
            assert_relative_eq!(t * v_A.to_vector6(), expected, epsilon = 1e-10);
            assert_relative_eq!(t, t.transpose(), epsilon = 1e-10);
        }
    }
}
