//! Numerical helpers of the energy tests: admissible velocities and a five-point derivative.

use nalgebra::{DMatrix, DVector};

/// Projects `v` onto the null space of `A` (full row rank): `v - Aᵀ (A Aᵀ)⁻¹ A v`.
pub fn project_admissible(a: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    let aat = a * a.transpose();
    let y = aat.cholesky().expect("A has full row rank").solve(&(a * v));
    v - a.transpose() * y
}

/// `f'(0)` by the five-point central difference with step `h`,
/// `(8 (f(h) - f(-h)) - (f(2h) - f(-2h))) / (12 h)`, truncation error `h⁴ f⁽⁵⁾ / 30`.
pub fn five_point_derivative(mut f: impl FnMut(f64) -> f64, h: f64) -> f64 {
    (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_and_derivative() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.0, 0.0, 1.0, -1.0]);
        let v = DVector::from_row_slice(&[0.3, -1.0, 2.0]);
        let p = project_admissible(&a, &v);
        assert!((&a * &p).amax() < 1e-14);
        // v - p lies in the row space: p is the closest admissible velocity.
        assert!((p.dot(&(&v - &p))).abs() < 1e-14);
        // Exact for quartics.
        let d = five_point_derivative(|x| 1.0 + 2.0 * x - x * x + 3.0 * x.powi(3) + x.powi(4), 0.1);
        assert!((d - 2.0).abs() < 1e-13, "{d}");
    }
}
