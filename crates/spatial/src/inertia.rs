//! Rigid-body spatial inertia about a frame origin.

use crate::so3::skew;
use crate::{Force, Motion, Transform};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::ops::{Add, AddAssign};

/// Spatial inertia of a rigid body, expressed in some frame F and about its origin Fo:
/// mass `m`, first moment `h = m p_FoCom_F`, and rotational inertia `inertia_o` about Fo.
///
/// This parametrization is linear in the body's mass distribution, so inertias expressed in
/// the same frame add componentwise, and a massless body needs no special case.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia {
    /// `m`, kg.
    pub mass: f64,
    /// `h = m p_FoCom_F`, kg·m.
    pub first_moment: Vector3<f64>,
    /// The rotational inertia about Fo, in F, kg·m².
    pub inertia_o: Matrix3<f64>,
}

impl Inertia {
    /// The inertia of a massless body.
    pub fn zeros() -> Self {
        Self::default()
    }

    /// From mass, centre of mass `p_FoCom_F` and rotational inertia about the centre of mass
    /// (parallel-axis theorem: `I_o = I_com - m [c]x²`).
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        let c = skew(&com);
        Self { mass, first_moment: com * mass, inertia_o: inertia_com - c * c * mass }
    }

    /// The centre of mass, or `None` for a massless body.
    pub fn com(&self) -> Option<Vector3<f64>> {
        (self.mass > 0.0).then(|| self.first_moment / self.mass)
    }

    /// Momentum `I v`: `(I_o ω + h × v, m v - h × ω)`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force::new(
            self.inertia_o * v.angular + self.first_moment.cross(&v.linear),
            v.linear * self.mass - self.first_moment.cross(&v.angular),
        )
    }

    /// Kinetic energy `½ vᵀ I v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }

    /// This inertia, given in B, expressed in A, where `x_AB` places B in A:
    /// `h_A = R h + m p`, `I_A = R I_B Rᵀ - [Rh]x[p]x - [p]x[Rh]x - m [p]x²`, the last three
    /// terms expanded with `[a]x[b]x = b aᵀ - (a·b) 1` into outer products.
    #[inline]
    pub fn transformed(&self, x_AB: &Transform) -> Inertia {
        let (r, p, m) = (&x_AB.rotation, &x_AB.translation, self.mass);
        let rh = r * self.first_moment;
        let shift = Matrix3::from_diagonal_element(2.0 * rh.dot(p) + m * p.norm_squared())
            - p * rh.transpose()
            - rh * p.transpose()
            - p * p.transpose() * m;
        Inertia {
            mass: m,
            first_moment: rh + p * m,
            inertia_o: r * self.inertia_o * r.transpose() + shift,
        }
    }

    /// The 6x6 matrix, angular rows and columns first.
    pub fn to_matrix6(&self) -> Matrix6<f64> {
        let h = skew(&self.first_moment);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.inertia_o);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&h);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&h.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * self.mass));
        m
    }
}

impl Add for Inertia {
    type Output = Inertia;
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            inertia_o: self.inertia_o + o.inertia_o,
        }
    }
}

impl AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3;
    use approx::assert_relative_eq;
    use nalgebra::Vector6;
    use proptest::prelude::*;

    fn vec3(b: f64) -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-b..b).prop_map(Vector3::from)
    }
    fn transform() -> impl Strategy<Value = Transform> {
        (vec3(3.0), vec3(2.0)).prop_map(|(phi, p)| Transform::new(so3::exp(&phi), p))
    }
    /// A physically valid inertia: positive mass, principal moments obeying the triangle rule.
    fn inertia() -> impl Strategy<Value = Inertia> {
        (0.1..5.0f64, vec3(1.0), vec3(3.0), prop::array::uniform3(0.1..1.0f64)).prop_map(
            |(m, c, phi, d)| {
                let (a, b, e) = (d[0] + d[1], d[1] + d[2], d[0] + d[2]);
                let r = so3::exp(&phi);
                Inertia::from_com(
                    m,
                    c,
                    r * Matrix3::from_diagonal(&Vector3::new(a, b, e)) * r.transpose(),
                )
            },
        )
    }

    proptest! {
        #[test]
        fn matrix_matches_momentum(i in inertia(), a in prop::array::uniform6(-3.0..3.0f64)) {
            let v = Vector6::from_column_slice(&a);
            let m = Motion::from_vector6(&v);
            assert_relative_eq!(i.mul_motion(&m).to_vector6(), i.to_matrix6() * v, epsilon = 1e-10);
            prop_assert!(i.kinetic_energy(&m) >= 0.0);
        }

        #[test]
        fn transform_is_the_congruence(i in inertia(), x in transform(), a in prop::array::uniform6(-3.0..3.0f64)) {
            // I_A v_A = X*(I_B (X⁻¹ v_A)), and kinetic energy is frame independent.
            let v_A = Motion::from_vector6(&Vector6::from_column_slice(&a));
            let v_B = x.act_inv_motion(&v_A);
            let via_b = x.act_force(&i.mul_motion(&v_B));
            assert_relative_eq!(i.transformed(&x).mul_motion(&v_A).to_vector6(), via_b.to_vector6(), epsilon = 1e-9);
            assert_relative_eq!(i.transformed(&x).kinetic_energy(&v_A), i.kinetic_energy(&v_B), epsilon = 1e-9);
        }

        #[test]
        fn transforms_compose_and_com_moves(i in inertia(), x in transform(), y in transform()) {
            let a = i.transformed(&y).transformed(&x);
            let b = i.transformed(&(x * y));
            assert_relative_eq!(a.inertia_o, b.inertia_o, epsilon = 1e-9);
            assert_relative_eq!(a.first_moment, b.first_moment, epsilon = 1e-10);
            assert_relative_eq!(b.com().unwrap(), (x * y).act_point(&i.com().unwrap()), epsilon = 1e-10);
        }
    }

    #[test]
    fn massless_inertia_transforms_without_division() {
        let i = Inertia::from_com(0.0, Vector3::zeros(), Matrix3::identity() * 1e-3);
        let x = Transform::new(so3::exp(&Vector3::new(0.3, 0.0, 0.1)), Vector3::new(1.0, 2.0, 3.0));
        let t = i.transformed(&x);
        assert_eq!(t.mass, 0.0);
        assert_eq!(t.com(), None);
        assert_relative_eq!(
            t.inertia_o,
            x.rotation * i.inertia_o * x.rotation.transpose(),
            epsilon = 1e-15
        );
    }
}
