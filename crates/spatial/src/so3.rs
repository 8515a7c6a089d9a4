//! The rotation group SO(3): skew matrices, exponential and logarithm, quaternions, and the
//! attitude error vector used by the paper's attitude controller (eq. 18).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The skew (cross-product) matrix: `skew(a) * b == a.cross(&b)`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The vector of the skew-symmetric part of `m`: `vee(skew(a)) == a`.
#[inline]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)])
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues), given `sin` and `cos` of the
/// angle: `I + s [a]x + (1 - c) [a]x²`.
#[inline]
pub fn rotation_about_unit_axis(axis: &Vector3<f64>, sin: f64, cos: f64) -> Matrix3<f64> {
    let k = skew(axis);
    Matrix3::identity() + k * sin + k * k * (1.0 - cos)
}

/// The exponential map `so(3) -> SO(3)`: rotation by `|phi|` about `phi / |phi|`.
pub fn exp(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let k = skew(phi);
    // Series of sin(θ)/θ and (1 - cos θ)/θ² near zero, where the closed form loses digits.
    let (a, b) = if theta2 < 1e-8 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        let theta = theta2.sqrt();
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    Matrix3::identity() + k * a + k * k * b
}

/// The logarithm `SO(3) -> so(3)`, with angle in `[0, π]`: `exp(log(r)) == r`.
///
/// Computed through the unit quaternion, which stays accurate near the angles 0 and π where
/// the trace formula does not.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    to_quaternion(r).scaled_axis()
}

/// The unit quaternion of a rotation matrix.
pub fn to_quaternion(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

/// The rotation matrix of a unit quaternion.
pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Matrix3<f64> {
    *q.to_rotation_matrix().matrix()
}

/// The nearest rotation to `m` (in the Frobenius sense; for `det m > 0` the orthogonal factor
/// of its polar decomposition), for re-projecting a drifted attitude. A matrix with a NaN or
/// infinite entry is returned as it is, so that the state check after the step sees it.
///
/// Near a rotation (`det m > 0` and every entry of `mᵀm - 1` within 0.1, as after an
/// integrator step), by Newton-Schulz steps `X ← X (3 - XᵀX) / 2 = X - X E / 2` with
/// `E = XᵀX - 1`, which converge quadratically to the polar factor: one step for round-off
/// drift, at most five from 0.1. Otherwise by nalgebra's iteration from the identity.
pub fn project_to_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return *m;
    }
    let mut x = *m;
    if m.determinant() > 0.0 {
        for _ in 0..6 {
            let e = x.tr_mul(&x) - Matrix3::identity();
            let size = e.amax();
            if size > 0.1 {
                break;
            }
            x -= x * e * 0.5;
            // The step left an error of about 3/4 size², below round-off.
            if size <= 1e-8 {
                return x;
            }
        }
    }
    *Rotation3::from_matrix_eps(m, 1e-15, 100, Rotation3::identity()).matrix()
}

/// Attitude error vector of eq. (18): `Σ_k r_k × r_kd` over the columns of `r` and `r_d`.
///
/// It equals `-B` of eq. (23) and `vee(R_d Rᵀ - R R_dᵀ)`; with `θ n = log(R R_dᵀ)` it is
/// `-2 sin(θ) n`, a world-frame torque direction that turns `R` toward `R_d`.
pub fn attitude_error(r: &Matrix3<f64>, r_d: &Matrix3<f64>) -> Vector3<f64> {
    r.column(0).cross(&r_d.column(0))
        + r.column(1).cross(&r_d.column(1))
        + r.column(2).cross(&r_d.column(2))
}

/// Whether `r` is a rotation matrix to within `tol` (orthonormal, determinant +1).
pub fn is_rotation(r: &Matrix3<f64>, tol: f64) -> bool {
    (r.transpose() * r - Matrix3::identity()).amax() <= tol && (r.determinant() - 1.0).abs() <= tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn vec3(bound: f64) -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-bound..bound).prop_map(Vector3::from)
    }

    proptest! {
        #[test]
        fn skew_is_cross_product(a in vec3(10.0), b in vec3(10.0)) {
            assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-12);
            assert_relative_eq!(vee(&skew(&a)), a, epsilon = 1e-15);
        }

        #[test]
        fn exp_is_a_rotation_and_matches_nalgebra(phi in vec3(3.0)) {
            let r = exp(&phi);
            prop_assert!(is_rotation(&r, 1e-12));
            assert_relative_eq!(r, *Rotation3::new(phi).matrix(), epsilon = 1e-12);
        }

        #[test]
        fn log_inverts_exp(phi in vec3(1.0)) {
            // |phi| < sqrt(3) < π: inside the principal branch.
            assert_relative_eq!(log(&exp(&phi)), phi, epsilon = 1e-10);
        }

        #[test]
        fn exp_inverts_log_near_pi(axis in vec3(1.0), eps in 0.0..1e-6f64) {
            prop_assume!(axis.norm() > 1e-3);
            let phi = axis.normalize() * (std::f64::consts::PI - eps);
            let r = exp(&phi);
            assert_relative_eq!(exp(&log(&r)), r, epsilon = 1e-10);
        }

        #[test]
        fn exp_is_a_homomorphism_on_one_axis(axis in vec3(1.0), a in -2.0..2.0f64, b in -2.0..2.0f64) {
            prop_assume!(axis.norm() > 1e-3);
            let n = axis.normalize();
            assert_relative_eq!(exp(&(n * a)) * exp(&(n * b)), exp(&(n * (a + b))), epsilon = 1e-12);
            assert_relative_eq!(exp(&(n * a)).transpose(), exp(&(n * -a)), epsilon = 1e-12);
        }

        #[test]
        fn adjoint_identity(phi in vec3(3.0), a in vec3(5.0)) {
            // R [a]x Rᵀ = [R a]x: a rotation commutes with the cross product.
            let r = exp(&phi);
            assert_relative_eq!(r * skew(&a) * r.transpose(), skew(&(r * a)), epsilon = 1e-12);
        }

        #[test]
        fn quaternion_round_trip(phi in vec3(3.0)) {
            let r = exp(&phi);
            assert_relative_eq!(from_quaternion(&to_quaternion(&r)), r, epsilon = 1e-12);
        }

        #[test]
        fn rodrigues_matches_exp(axis in vec3(1.0), angle in -3.0..3.0f64) {
            prop_assume!(axis.norm() > 1e-3);
            let n = axis.normalize();
            assert_relative_eq!(
                rotation_about_unit_axis(&n, angle.sin(), angle.cos()),
                exp(&(n * angle)),
                epsilon = 1e-12
            );
        }

        #[test]
        fn attitude_error_is_minus_two_sin_theta_axis(phi in vec3(3.0), phi_d in vec3(3.0)) {
            let (r, r_d) = (exp(&phi), exp(&phi_d));
            let e = attitude_error(&r, &r_d);
            let theta_n = log(&(r * r_d.transpose()));
            let theta = theta_n.norm();
            let expected = if theta > 1e-9 { -2.0 * theta.sin() * theta_n / theta } else { Vector3::zeros() };
            assert_relative_eq!(e, expected, epsilon = 1e-10);
            assert_relative_eq!(e, vee(&(r_d * r.transpose() - r * r_d.transpose())), epsilon = 1e-12);
        }

        #[test]
        fn projection_recovers_a_perturbed_rotation(phi in vec3(3.0), noise in vec3(1e-6)) {
            let r = exp(&phi);
            let drifted = r + skew(&noise) * 1e-3 + Matrix3::from_diagonal(&noise);
            let p = project_to_rotation(&drifted);
            prop_assert!(is_rotation(&p, 1e-12));
            assert_relative_eq!(p, r, epsilon = 1e-5);
        }

        #[test]
        fn projection_is_the_polar_factor(phi in vec3(3.0), d in prop::array::uniform9(-0.02..0.02f64), far in 0.5..3.0f64) {
            // Near a rotation (Newton-Schulz) and far from one (nalgebra's iteration): a
            // rotation P with Pᵀ m symmetric positive definite, i.e. m = P (Pᵀ m).
            let r = exp(&phi);
            for m in [r + Matrix3::from_column_slice(&d), r * far + Matrix3::from_column_slice(&d) * 10.0] {
                let p = project_to_rotation(&m);
                prop_assert!(is_rotation(&p, 1e-14));
                let s = p.tr_mul(&m);
                assert_relative_eq!(s, s.transpose(), epsilon = 1e-12);
                prop_assert!(s.symmetric_eigenvalues().min() > 0.0);
            }
            // A rotation stays itself.
            assert_relative_eq!(project_to_rotation(&r), r, epsilon = 1e-15);
        }
    }

    #[test]
    fn projection_keeps_non_finite_entries() {
        let mut m = exp(&Vector3::new(0.3, -0.2, 0.1));
        m[(1, 2)] = f64::NAN;
        assert!(project_to_rotation(&m)[(1, 2)].is_nan());
        m[(1, 2)] = f64::INFINITY;
        assert_eq!(project_to_rotation(&m)[(1, 2)], f64::INFINITY);
    }

    #[test]
    fn small_angle_exp_is_first_order() {
        let phi = Vector3::new(1e-9, -2e-9, 3e-9);
        assert_relative_eq!(exp(&phi), Matrix3::identity() + skew(&phi), epsilon = 1e-17);
    }
}
