//! Numbers as the page stores them: few digits, so that a long run stays small.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use softgrasp_spatial::Transform;

/// Decimals of positions (m) and quaternion components: 10 µm, 1e-5.
const DECIMALS: i32 = 5;

/// `x` to [`DECIMALS`] decimals (the nearest double to that decimal, so it prints short).
pub fn fixed(x: f64) -> f64 {
    let scale = 10f64.powi(DECIMALS);
    (x * scale).round() / scale
}

/// `x` to 5 significant digits.
pub fn significant(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let exponent = x.abs().log10().floor() as i32;
    let shift = 4 - exponent;
    if shift >= 0 {
        let scale = 10f64.powi(shift);
        (x * scale).round() / scale
    } else {
        let scale = 10f64.powi(-shift);
        (x / scale).round() * scale
    }
}

/// `[x, y, z, qx, qy, qz, qw]`, rounded (three.js's `Quaternion.set` order).
pub fn pose(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> [f64; 7] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
    let [x, y, z] = [translation.x, translation.y, translation.z].map(fixed);
    [x, y, z, fixed(q.i), fixed(q.j), fixed(q.k), fixed(q.w)]
}

pub fn transform(t: &Transform) -> [f64; 7] {
    pose(&t.rotation, &t.translation)
}

pub fn point(p: &Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z].map(fixed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_significant_digits_print_short() {
        assert_eq!(significant(123.456789).to_string(), "123.46");
        assert_eq!(significant(-0.000123456789).to_string(), "-0.00012346");
        assert_eq!(significant(1234567.0).to_string(), "1234600");
        assert_eq!(fixed(0.1 + 0.2).to_string(), "0.3");
        assert_eq!(fixed(-1.234567).to_string(), "-1.23457");
    }

    #[test]
    fn a_pose_keeps_its_rotation() {
        let r = *Rotation3::from_euler_angles(0.3, -0.2, 1.1).matrix();
        let p = pose(&r, &Vector3::new(1.0, 2.0, 3.0));
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(p[6], p[3], p[4], p[5]));
        assert!((q.to_rotation_matrix().matrix() - r).amax() < 1e-4);
        assert_eq!(&p[..3], &[1.0, 2.0, 3.0]);
    }
}
