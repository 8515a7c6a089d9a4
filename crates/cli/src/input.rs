//! Parsing and checking command-line inputs, with one-line errors naming the option.

use nalgebra::Vector3;
use softgrasp_message::{quoted, quoted_list};
use softgrasp_multibody::{LoadOptions, Model};
use std::path::Path;

pub use softgrasp_multibody::{MAX_A, MAX_Q, MAX_V};
pub use softgrasp_scenario::MAX_GRAVITY;

/// Load a URDF (refusing doubtful inertias when `strict`), or say in one line why not;
/// prints one stderr line per loader warning.
pub fn load_model(path: &Path, strict: bool) -> Result<Model, String> {
    let model =
        Model::from_urdf_file_with(path, &LoadOptions { strict }).map_err(|e| e.to_string())?;
    for warning in &model.warnings {
        crate::report(&format!("warning: {warning}"));
    }
    Ok(model)
}

/// Comma-separated finite numbers, each within `±max`.
pub fn parse_bounded(option: &str, text: &str, max: f64) -> Result<Vec<f64>, String> {
    let values = parse_csv(option, text)?;
    match values.iter().find(|x| x.abs() > max) {
        Some(x) => Err(format!("{option}: {x:e} is out of range (|x| ≤ {max:e})")),
        None => Ok(values),
    }
}

/// Comma-separated finite numbers.
pub fn parse_csv(option: &str, text: &str) -> Result<Vec<f64>, String> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .map(|s| {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err(format!("{option}: {} is not a finite number", quoted(s))),
                Err(_) => Err(format!("{option}: {} is not a number", quoted(s))),
            }
        })
        .collect()
}

/// A joint-space vector: `nv` numbers within `±max`, or zeros when the option is absent; of
/// the wrong length, refused naming the first joints.
pub fn joint_vector(
    option: &str,
    text: Option<&str>,
    model: &Model,
    max: f64,
) -> Result<Vec<f64>, String> {
    let Some(text) = text else { return Ok(vec![0.0; model.nv()]) };
    let values = parse_bounded(option, text, max)?;
    if values.len() != model.nv() {
        return Err(format!(
            "{option}: {} numbers given, the model has {} joints ({})",
            values.len(),
            model.nv(),
            quoted_list(model.joint_names())
        ));
    }
    Ok(values)
}

/// A 3-vector such as `--gravity 0,0,-9.81` with components within `±max`, or zero when
/// absent.
pub fn vector3(option: &str, text: Option<&str>, max: f64) -> Result<Vector3<f64>, String> {
    let Some(text) = text else { return Ok(Vector3::zeros()) };
    match parse_bounded(option, text, max)?.as_slice() {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        other => Err(format!("{option}: {} numbers given, 3 expected (X,Y,Z)", other.len())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_errors_name_the_option_and_the_value() {
        assert_eq!(parse_csv("--q", "1, 2.5,-3").unwrap(), vec![1.0, 2.5, -3.0]);
        assert_eq!(parse_csv("--q", "1,x").unwrap_err(), "--q: 'x' is not a number");
        assert_eq!(parse_csv("--v", "1,inf").unwrap_err(), "--v: 'inf' is not a finite number");
        assert_eq!(
            vector3("--gravity", Some("0,0"), MAX_GRAVITY).unwrap_err(),
            "--gravity: 2 numbers given, 3 expected (X,Y,Z)"
        );
        assert_eq!(vector3("--gravity", None, MAX_GRAVITY).unwrap(), Vector3::zeros());
        assert_eq!(
            vector3("--gravity", Some("0,0,-1e308"), MAX_GRAVITY).unwrap_err(),
            "--gravity: -1e308 is out of range (|x| ≤ 1e3)"
        );
        assert_eq!(parse_bounded("--v", "1,-1e4", MAX_V).unwrap(), vec![1.0, -1e4]);
        assert!(parse_bounded("--v", "1e200", MAX_V).is_err());
    }
}
