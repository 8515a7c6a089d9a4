//! Rotational inertias of uniform solids about their centres of mass, and rotated copies of
//! them (full tensors with off-diagonal terms, physically valid by construction).

use nalgebra::{Matrix3, Vector3};

/// Principal moments of a uniform box of mass `m` with edges `[a, b, c]` along x, y, z.
pub fn box_moments(m: f64, [a, b, c]: [f64; 3]) -> [f64; 3] {
    [m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0]
}

/// Principal moments of a uniform solid cylinder with its axis along z.
pub fn cylinder_moments(m: f64, radius: f64, length: f64) -> [f64; 3] {
    let t = m * (3.0 * radius * radius + length * length) / 12.0;
    [t, t, m * radius * radius / 2.0]
}

/// `R diag(moments) Rᵀ` with `R` the rotation by `angle` about `axis` (any length).
///
/// `R` is written out as `c 1 + s [a]x + (1 - c) a aᵀ`, entry by entry in this order, because
/// the committed files' last bits come from exactly this rounding: nalgebra's
/// `Rotation3::from_axis_angle` and `softgrasp_spatial::so3` (both correct to 1 ulp) differ from it in
/// the last digit of 5 of the 13 rotated tensors.
pub fn rotated(moments: [f64; 3], axis: [f64; 3], angle: f64) -> Matrix3<f64> {
    let a = Vector3::from(axis).normalize();
    let (x, y, z) = (a.x, a.y, a.z);
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    #[rustfmt::skip]
    let r = Matrix3::new(
        c + x * x * t,     x * y * t - z * s, x * z * t + y * s,
        y * x * t + z * s, c + y * y * t,     y * z * t - x * s,
        z * x * t - y * s, z * y * t + x * s, c + z * z * t,
    );
    r * Matrix3::from_diagonal(&moments.into()) * r.transpose()
}
