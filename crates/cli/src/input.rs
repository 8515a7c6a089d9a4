//! Parsing and checking command-line inputs, with one-line errors naming the option.

use nalgebra::Vector3;
use softgrasp_multibody::Model;
use std::path::Path;

/// Load a URDF, or say in one line why not.
pub fn load_model(path: &Path) -> Result<Model, String> {
    Model::from_urdf_file(path).map_err(|e| e.to_string())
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
                Ok(_) => Err(format!("{option}: '{s}' is not a finite number")),
                Err(_) => Err(format!("{option}: '{s}' is not a number")),
            }
        })
        .collect()
}

/// A joint-space vector: `nv` numbers, or zeros when the option is absent.
pub fn joint_vector(option: &str, text: Option<&str>, model: &Model) -> Result<Vec<f64>, String> {
    let Some(text) = text else { return Ok(vec![0.0; model.nv()]) };
    let values = parse_csv(option, text)?;
    if values.len() != model.nv() {
        let names: Vec<&str> = model.joint_names().collect();
        return Err(format!(
            "{option}: {} numbers given, the model has {} joints ({})",
            values.len(),
            model.nv(),
            names.join(", ")
        ));
    }
    Ok(values)
}

/// A 3-vector such as `--gravity 0,0,-9.81`, or zero when absent.
pub fn vector3(option: &str, text: Option<&str>) -> Result<Vector3<f64>, String> {
    let Some(text) = text else { return Ok(Vector3::zeros()) };
    match parse_csv(option, text)?.as_slice() {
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
            vector3("--gravity", Some("0,0")).unwrap_err(),
            "--gravity: 2 numbers given, 3 expected (X,Y,Z)"
        );
        assert_eq!(vector3("--gravity", None).unwrap(), Vector3::zeros());
    }
}
