//! The range check of a scenario file's numbers, the one check of each number's range: every
//! number finite, of its field's sign (`> 0`, `≥ 0`) and within its field's bound
//! ([`crate::FIELDS`], docs/limits.md), so that a finite value beyond it (a mass of `1e300`,
//! gravity of `-1e308`) is refused naming its field, before it can overflow into a wrong
//! field's error or a run of NaNs. The builder trusts these and checks only what depends on
//! more than one number.

use softgrasp_message::Num;

use crate::fields::{Least, field_of};

/// The first number of `table` that is not finite, of the wrong sign or beyond its field's
/// bound, as
/// `(field path, reason)`, e.g. `("object.mass", "1e300 is out of range (|x| ≤ 1e6)")`. A
/// path that is no field (the schema refuses it next) need only be finite.
pub(crate) fn check(table: &toml::Table) -> Result<(), (String, String)> {
    for_each_number(table, &mut |path, x| {
        if !x.is_finite() {
            return Err((path.to_string(), format!("{} is not a finite number", Num(x))));
        }
        let Some((field, _)) = field_of(path) else { return Ok(()) };
        let least = match field.min {
            Least::Positive if x <= 0.0 => Some("> 0"),
            Least::Zero if x < 0.0 => Some("≥ 0"),
            _ => None,
        };
        if let Some(least) = least {
            return Err((path.to_string(), format!("{} must be a finite number {least}", Num(x))));
        }
        match field.max {
            Some(max) if x.abs() > max => {
                Err((path.to_string(), format!("{} is out of range (|x| ≤ {max:e})", Num(x))))
            }
            _ => Ok(()),
        }
    })
}

/// Calls `f(path, x)` for every number of `table` (an integer as its value), by its field
/// path (`fingers[1].radius`, `robot.gravity[2]`), in order, until `f` returns an error.
pub(crate) fn for_each_number<E>(
    table: &toml::Table,
    f: &mut impl FnMut(&str, f64) -> Result<(), E>,
) -> Result<(), E> {
    table.iter().try_for_each(|(key, value)| visit(key, value, f))
}

fn visit<E>(
    path: &str,
    value: &toml::Value,
    f: &mut impl FnMut(&str, f64) -> Result<(), E>,
) -> Result<(), E> {
    match value {
        toml::Value::Float(x) => f(path, *x),
        toml::Value::Integer(i) => f(path, *i as f64),
        toml::Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, item)| visit(&format!("{path}[{i}]"), item, f)),
        toml::Value::Table(table) => {
            table.iter().try_for_each(|(key, value)| visit(&format!("{path}.{key}"), value, f))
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
    fn every_number_is_finite_and_within_its_field_bound() {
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
        // Arrays of tables and nested tables work; an attitude's forms have its bound.
        let (field, _) = first("[[fingers]]\nradius = 0.1\n[[fingers]]\nstiffness = 1e11").unwrap();
        assert_eq!(field, "fingers[1].stiffness");
        let (field, _) = first("[object.attitude]\naxis_angle = [0, 0, 1e5]").unwrap();
        assert_eq!(field, "object.attitude.axis_angle[2]");
        // Unbounded fields need only be finite.
        assert_eq!(first("[simulation]\nduration = 1e300\nmax_steps = 5"), None);
        // Bounds are per field, not per key name: a disturbance's `duration` is a time (only
        // finite), its `force` bounded; the sensor's `rate` has the sensor's bound and the
        // record's `record_rate` its own.
        assert_eq!(first("[[disturbance]]\nstart = 0\nduration = 1e300"), None);
        let (field, _) = first("[[disturbance]]\nforce = [0, 0, 1e11]").unwrap();
        assert_eq!(field, "disturbance[0].force[2]");
        let (field, reason) = first("[sensor]\nrate = 2e4").unwrap();
        assert_eq!(
            (field.as_str(), reason.as_str()),
            ("sensor.rate", "20000 is out of range (|x| ≤ 1e4)")
        );
        assert_eq!(first("[simulation]\nrecord_rate = 2e4"), None);
    }
}
