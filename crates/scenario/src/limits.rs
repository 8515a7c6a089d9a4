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

    /// Every number of a field with a least value (`> 0`, `≥ 0` in `FIELDS`) is refused below
    /// it, naming its path (`fingers[2].depth`) and the bound, by this one range check: each
    /// such field is met at least once in paper_converging.toml (valid as it is), given every
    /// optional table (friction, compensation, sensor, disturbance), with its RK4 run or an
    /// adaptive one, and settling by its step, by an adaptive integrator or by RK4's.
    #[test]
    fn every_number_with_a_least_value_is_refused_below_it_naming_its_field() {
        use crate::fields::{FIELDS, Least};
        use crate::{ParameterMode, Scenario, sweep::apply};
        let paper = std::path::Path::new("../../scenarios/paper_converging.toml");
        let mut full: toml::Table =
            toml::from_str(&std::fs::read_to_string(paper).unwrap()).unwrap();
        let extras: toml::Table = toml::from_str(
            r#"
            [control.gravity_compensation]
            object_mass = 0.037
            [simulation]
            face_margin = 1e-3
            [sensor]
            rate = 1000.0
            latency = 1e-3
            noise = 1e-3
            [[disturbance]]
            start = 0.1
            duration = 0.1
            force = [0.0, 0.0, 1.0]
            torque = [0.0, 0.0, 0.0]
            "#,
        )
        .unwrap();
        merge(&mut full, &extras);
        for finger in full["fingers"].as_array_mut().unwrap() {
            finger.as_table_mut().unwrap().insert("friction".into(), 0.5.into());
        }
        // The run adaptive (the file's is RK4); settling's own integrator in place of its
        // step: adaptive, and RK4's.
        let adaptive: toml::Value =
            toml::from_str("method = 'dormand_prince'\nrtol = 1e-6\natol = 1e-9\nmax_step = 1e-2")
                .unwrap();
        let mut adaptive_run = full.clone();
        let simulation = adaptive_run["simulation"].as_table_mut().unwrap();
        simulation.insert("integrator".into(), adaptive.clone());
        let settling_with = |integrator: toml::Value| {
            let mut table = full.clone();
            let settle = table["initial"]["settle"].as_table_mut().unwrap();
            settle.remove("step");
            settle.insert("integrator".into(), integrator);
            table
        };
        let adaptive_settling = settling_with(adaptive);
        let rk4_settling = settling_with(toml::from_str("method = 'rk4'\nstep = 1e-3").unwrap());

        let mut met = std::collections::BTreeSet::new();
        for table in [&full, &adaptive_run, &adaptive_settling, &rk4_settling] {
            // Valid as it is: each refusal below is its one changed number's.
            if let Err(e) = Scenario::from_table(table.clone(), paper) {
                panic!("the unchanged table is refused: {e}");
            }
            let mut bounded = Vec::new();
            for_each_number(table, &mut |path, _| {
                if let Some((field, _)) = field_of(path) {
                    bounded.push((path.to_string(), field));
                }
                Ok::<(), ()>(())
            })
            .unwrap();
            for (path, field) in bounded {
                let (value, bound) = match field.min {
                    Least::Positive => (0.0, "> 0"),
                    Least::Zero => (-1.0, "≥ 0"),
                    Least::Any => continue,
                };
                let mut changed = table.clone();
                apply(&mut changed, &path, ParameterMode::Set, value).unwrap();
                let err = Scenario::from_table(changed, paper).unwrap_err();
                let expected = format!("{value} must be a finite number {bound}");
                let found = (err.kind(), err.field(), err.reason());
                assert_eq!(found, ("invalid", Some(path.as_str()), expected.as_str()), "{err}");
                met.insert(field.path);
            }
        }
        let bounded: Vec<&str> =
            FIELDS.iter().filter(|f| f.min != Least::Any).map(|f| f.path).collect();
        let missed: Vec<&&str> = bounded.iter().filter(|p| !met.contains(**p)).collect();
        assert!(missed.is_empty(), "not met: {missed:?}");
        assert_eq!(met.len(), bounded.len());

        /// `a` with `b`'s keys added, tables merged.
        fn merge(a: &mut toml::Table, b: &toml::Table) {
            for (k, v) in b {
                match (a.get_mut(k), v) {
                    (Some(toml::Value::Table(x)), toml::Value::Table(y)) => merge(x, y),
                    _ => {
                        a.insert(k.clone(), v.clone());
                    }
                }
            }
        }
    }
}
