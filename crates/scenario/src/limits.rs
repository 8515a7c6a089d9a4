//! The range of every number of a scenario file, in one table (docs/limits.md): a finite
//! value beyond its bound (a mass of `1e300`, gravity of `-1e308`) is refused naming its
//! field, before it can overflow into a wrong field's error or a run of NaNs.

use softgrasp_message::Num;
use softgrasp_multibody::{MAX_ANGLE, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_RATE};

/// Largest gravity component accepted, m/s² (a scenario's and `softgrasp dynamics --gravity`).
pub const MAX_GRAVITY: f64 = 1e3;

/// `(key, largest |value|)`: every number under a key of that name, at any depth (an array's
/// entries too), must be finite and within the bound. Keys not listed (durations and steps,
/// bounded by the step count; indices) need only be finite.
pub const BOUNDS: &[(&str, f64)] = &[
    ("gravity", MAX_GRAVITY),
    ("mass", MAX_MASS),
    ("object_mass", MAX_MASS),
    ("inertia", MAX_INERTIA),
    // Lengths, m.
    ("position", MAX_LENGTH),
    ("cross_section", MAX_LENGTH),
    ("length", MAX_LENGTH),
    ("normals", MAX_LENGTH),
    ("offsets", MAX_LENGTH),
    ("vertices", MAX_LENGTH),
    ("contact_point", MAX_LENGTH),
    ("depth", MAX_LENGTH),
    ("radius", MAX_LENGTH),
    ("face_margin", MAX_LENGTH),
    // Angles and rotation entries.
    ("axis_angle", MAX_ANGLE),
    ("quaternion", MAX_ANGLE),
    ("matrix", MAX_ANGLE),
    ("q_guess", MAX_ANGLE),
    // Gains, forces, rates and tolerances (SI units).
    ("stiffness", MAX_RATE),
    ("damping_coefficient", MAX_RATE),
    ("twist_viscosity", MAX_RATE),
    ("desired_force", MAX_RATE),
    ("joint_damping", MAX_RATE),
    ("attitude_gain", MAX_RATE),
    ("damping_scale", MAX_RATE),
    ("velocity_tolerance", MAX_RATE),
    ("baumgarte", MAX_RATE),
    ("record_rate", MAX_RATE),
    ("rtol", MAX_RATE),
    ("atol", MAX_RATE),
    ("friction", MAX_RATE),
    ("force", MAX_RATE),
    ("torque", MAX_RATE),
    ("angular_velocity", MAX_RATE),
    ("noise", MAX_ANGLE),
    // The sensor's samples in flight, `rate × latency`, are preallocated: at most 1e6.
    ("rate", MAX_SENSOR_RATE),
    ("latency", MAX_LATENCY),
];

/// Largest attitude sensor rate, Hz.
pub const MAX_SENSOR_RATE: f64 = 1e4;
/// Largest attitude sensor latency, s.
pub const MAX_LATENCY: f64 = 100.0;

/// The bound of a key, if [`BOUNDS`] has one.
fn bound(key: &str) -> Option<f64> {
    BOUNDS.iter().find(|(k, _)| *k == key).map(|(_, max)| *max)
}

/// The first number of `table` that is not finite or beyond its key's bound, as
/// `(field path, reason)`, e.g. `("object.mass", "1e300 is out of range (|x| ≤ 1e6)")`.
pub(crate) fn check(table: &toml::Table) -> Result<(), (String, String)> {
    for (key, value) in table {
        check_value(key, bound(key), value)?;
    }
    Ok(())
}

fn check_value(path: &str, max: Option<f64>, value: &toml::Value) -> Result<(), (String, String)> {
    let x = match value {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                check_value(&format!("{path}[{i}]"), max, item)?;
            }
            return Ok(());
        }
        toml::Value::Table(table) => {
            for (key, value) in table {
                check_value(&format!("{path}.{key}"), bound(key).or(max), value)?;
            }
            return Ok(());
        }
        _ => return Ok(()),
    };
    if !x.is_finite() {
        return Err((path.to_string(), format!("{} is not a finite number", Num(x))));
    }
    match max {
        Some(max) if x.abs() > max => {
            Err((path.to_string(), format!("{} is out of range (|x| ≤ {max:e})", Num(x))))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first(text: &str) -> Option<(String, String)> {
        check(&toml::from_str(text).unwrap()).err()
    }

    #[test]
    fn every_number_is_finite_and_within_its_key_bound() {
        assert_eq!(first("[object]\nmass = 1.0\nposition = [0, 1e4, -1e4]"), None);
        let (field, reason) = first("[object]\nmass = 1e300").unwrap();
        assert_eq!(
            (field.as_str(), reason.as_str()),
            ("object.mass", "1e300 is out of range (|x| ≤ 1e6)")
        );
        let (field, _) = first("[robot]\ngravity = [0, 0, -1e308]").unwrap();
        assert_eq!(field, "robot.gravity[2]");
        let (field, reason) = first("[simulation]\nduration = nan").unwrap();
        assert_eq!(
            (field.as_str(), reason.as_str()),
            ("simulation.duration", "NaN is not a finite number")
        );
        // A nested key has its own bound, else its parent's; arrays of tables work.
        let (field, _) = first("[[fingers]]\nradius = 0.1\n[[fingers]]\nstiffness = 1e11").unwrap();
        assert_eq!(field, "fingers[1].stiffness");
        let (field, _) = first("[object.attitude]\naxis_angle = [0, 0, 1e5]").unwrap();
        assert_eq!(field, "object.attitude.axis_angle[2]");
        // Unbounded keys need only be finite.
        assert_eq!(first("[simulation]\nduration = 1e300\nmax_steps = 5"), None);
    }
}
