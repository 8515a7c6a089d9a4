//! Spatial motion and force vectors (Featherstone's M6 and F6), angular part first.

use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A spatial motion vector `(ω, v)`: angular velocity and the velocity of the point at the
/// origin of the frame it is expressed in (or the corresponding accelerations).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// `ω`: the angular velocity (or acceleration).
    pub angular: Vector3<f64>,
    /// `v`: the velocity (or acceleration) of the point at the frame origin.
    pub linear: Vector3<f64>,
}

/// A spatial force vector `(n, f)`: moment about the frame origin and force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// `n`: the moment about the frame origin.
    pub angular: Vector3<f64>,
    /// `f`: the force.
    pub linear: Vector3<f64>,
}

impl Motion {
    /// The motion `(ω, v)` = `(angular, linear)`.
    pub const fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// The zero motion.
    pub fn zeros() -> Self {
        Self::default()
    }

    /// Motion cross product `self ×ₘ m` (spatial_v2 `crm(self) * m`).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        }
    }

    /// Force cross product `self ×f f` (spatial_v2 `crf(self) * f`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
            linear: self.angular.cross(&f.linear),
        }
    }

    /// The power pairing `m · f = ω·n + v·f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.angular) + self.linear.dot(&f.linear)
    }

    /// The 6-vector `(ω, v)`, angular part first.
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(
            self.angular.x,
            self.angular.y,
            self.angular.z,
            self.linear.x,
            self.linear.y,
            self.linear.z,
        )
    }

    /// From a 6-vector `(ω, v)`, angular part first.
    pub fn from_vector6(v: &Vector6<f64>) -> Self {
        Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }
}

impl Force {
    /// The force `(n, f)` = `(angular, linear)`.
    pub const fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// The zero force.
    pub fn zeros() -> Self {
        Self::default()
    }

    /// The 6-vector `(n, f)`, angular part first.
    pub fn to_vector6(&self) -> Vector6<f64> {
        Motion::new(self.angular, self.linear).to_vector6()
    }

    /// From a 6-vector `(n, f)`, angular part first.
    pub fn from_vector6(v: &Vector6<f64>) -> Self {
        let m = Motion::from_vector6(v);
        Self::new(m.angular, m.linear)
    }
}

/// Componentwise vector-space operations, shared by both spatial vector types.
macro_rules! vector_space_ops {
    ($t:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t::new(self.angular + o.angular, self.linear + o.linear)
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t::new(self.angular - o.angular, self.linear - o.linear)
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t::new(-self.angular, -self.linear)
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t::new(self.angular * s, self.linear * s)
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.angular += o.angular;
                self.linear += o.linear;
            }
        }
        impl SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.angular -= o.angular;
                self.linear -= o.linear;
            }
        }
    };
}
vector_space_ops!(Motion);
vector_space_ops!(Force);

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Matrix6;
    use proptest::prelude::*;

    fn motion() -> impl Strategy<Value = Motion> {
        prop::array::uniform6(-5.0..5.0f64)
            .prop_map(|a| Motion::from_vector6(&Vector6::from_column_slice(&a)))
    }

    /// spatial_v2's `crm` as an explicit 6x6 matrix.
    fn crm(m: &Motion) -> Matrix6<f64> {
        let w = crate::so3::skew(&m.angular);
        let v = crate::so3::skew(&m.linear);
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&v);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
        x
    }

    proptest! {
        #[test]
        fn cross_products_match_matrices(a in motion(), b in motion()) {
            assert_relative_eq!(a.cross(&b).to_vector6(), crm(&a) * b.to_vector6(), epsilon = 1e-12);
            let f = Force::from_vector6(&b.to_vector6());
            // crf(a) = -crm(a)ᵀ
            assert_relative_eq!(a.cross_force(&f).to_vector6(), -crm(&a).transpose() * f.to_vector6(), epsilon = 1e-12);
        }

        #[test]
        fn cross_is_antisymmetric_and_power_preserving(a in motion(), b in motion()) {
            assert_relative_eq!(a.cross(&b), -b.cross(&a), epsilon = 1e-12);
            assert_relative_eq!(a.cross(&a).to_vector6().norm(), 0.0, epsilon = 1e-12);
            // (a ×ₘ b) · f = -b · (a ×f f)
            let f = Force::from_vector6(&b.to_vector6());
            assert_relative_eq!(a.cross(&b).dot(&f), -b.dot(&a.cross_force(&f)), epsilon = 1e-9);
        }
    }

    impl approx::AbsDiffEq for Motion {
        type Epsilon = f64;
        fn default_epsilon() -> f64 {
            f64::EPSILON
        }
        fn abs_diff_eq(&self, o: &Self, eps: f64) -> bool {
            self.to_vector6().abs_diff_eq(&o.to_vector6(), eps)
        }
    }
    impl approx::RelativeEq for Motion {
        fn default_max_relative() -> f64 {
            f64::EPSILON
        }
        fn relative_eq(&self, o: &Self, eps: f64, rel: f64) -> bool {
            self.to_vector6().relative_eq(&o.to_vector6(), eps, rel)
        }
    }
}
