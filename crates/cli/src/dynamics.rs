//! `softgrasp dynamics`: a robot's dynamics at one state, as one JSON object on stdout.

use crate::input::{MAX_A, MAX_GRAVITY, MAX_Q, MAX_V, joint_vector, load_model, vector3};
use nalgebra::{DMatrix, Matrix3, Matrix3xX, Vector3};
use serde::Serialize;
use softgrasp_message::quoted;
use softgrasp_multibody::{self as mb, Data, Model};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The robot's URDF.
    #[arg(long)]
    urdf: PathBuf,
    /// Joint positions, comma-separated in `joint_names` order, each within ±1e4 (default
    /// zeros).
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// Joint velocities, each within ±1e4 (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    v: Option<String>,
    /// Joint accelerations, each within ±1e6: adds `inverse_dynamics` to the output.
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Gravity in the world frame, GX,GY,GZ, each within ±1e3 m/s² (default none).
    #[arg(long, allow_hyphen_values = true)]
    gravity: Option<String>,
    /// A link whose placement, Jacobians and bias accelerations to print (repeatable).
    #[arg(long = "frame")]
    frames: Vec<String>,
    /// Refuse a URDF that would load with warnings (an inertia breaking the triangle
    /// inequality).
    #[arg(long)]
    strict: bool,
}

#[derive(Serialize)]
struct Output {
    nq: usize,
    nv: usize,
    joint_names: Vec<String>,
    /// The `<mimic>` joints: each follows a coordinate, `q = multiplier q[master] + offset`.
    mimic_joints: Vec<MimicOutput>,
    /// The loader's warnings, one line each (empty when none).
    warnings: Vec<String>,
    mass_matrix: Vec<Vec<f64>>,
    bias: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inverse_dynamics: Option<Vec<f64>>,
    frames: BTreeMap<String, FrameOutput>,
}

#[derive(Serialize)]
struct MimicOutput {
    name: String,
    master: String,
    multiplier: f64,
    offset: f64,
}

#[derive(Serialize)]
struct FrameOutput {
    position: [f64; 3],
    rotation: [[f64; 3]; 3],
    jacobian_linear: Vec<Vec<f64>>,
    jacobian_angular: Vec<Vec<f64>>,
    bias_acceleration_linear: [f64; 3],
    bias_acceleration_angular: [f64; 3],
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn rows3(m: &Matrix3xX<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn array3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn matrix3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

pub fn run(args: &Args) -> Result<(), String> {
    let model = load_model(&args.urdf, args.strict)?;
    let q = joint_vector("--q", args.q.as_deref(), &model, MAX_Q)?;
    let v = joint_vector("--v", args.v.as_deref(), &model, MAX_V)?;
    let a = args.a.as_deref().map(|a| joint_vector("--a", Some(a), &model, MAX_A)).transpose()?;
    let gravity = vector3("--gravity", args.gravity.as_deref(), MAX_GRAVITY)?;
    let frames = args
        .frames
        .iter()
        .map(|name| {
            model.frame_id(name).map(|id| (name.clone(), id)).ok_or_else(|| {
                format!(
                    "--frame {}: {} has no link of that name",
                    quoted(name),
                    args.urdf.display()
                )
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let output = evaluate(&model, &q, &v, a.as_deref(), &gravity, &frames)
        .map_err(|e| format!("{}: {e}", args.urdf.display()))?;
    // serde_json writes a non-finite number as null: refuse instead.
    let json = serde_json::to_value(&output).map_err(|e| format!("cannot write JSON: {e}"))?;
    if let Some(path) = first_null(&json, String::new()) {
        return Err(format!(
            "{}: {path} is not a finite number at this state",
            args.urdf.display()
        ));
    }
    crate::print_line(&json.to_string())
}

/// The path of the first `null` in a JSON value, e.g. `bias[3]`.
fn first_null(v: &serde_json::Value, path: String) -> Option<String> {
    use serde_json::Value;
    match v {
        Value::Null => Some(path),
        Value::Array(items) => {
            items.iter().enumerate().find_map(|(i, x)| first_null(x, format!("{path}[{i}]")))
        }
        Value::Object(map) => map.iter().find_map(|(k, x)| {
            first_null(x, if path.is_empty() { k.clone() } else { format!("{path}.{k}") })
        }),
        _ => None,
    }
}

fn evaluate(
    model: &Model,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
    gravity: &Vector3<f64>,
    frames: &[(String, softgrasp_multibody::FrameId)],
) -> Result<Output, mb::SizeError> {
    let mut data = Data::new(model);
    let nv = model.nv();
    let mass_matrix = rows(mb::crba(model, &mut data, q)?);
    let bias = mb::nonlinear_effects(model, &mut data, q, v, gravity)?.as_slice().to_vec();
    let inverse_dynamics = match a {
        Some(a) => Some(mb::rnea(model, &mut data, q, v, a, gravity)?.as_slice().to_vec()),
        None => None,
    };
    mb::forward_kinematics_velocity(model, &mut data, q, v)?;
    let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
    let origin = Vector3::zeros();
    let frames = frames
        .iter()
        .map(|(name, id)| {
            let x_WF = mb::frame_placement(model, &data, *id);
            mb::point_jacobian(model, &data, *id, &origin, &mut jl, &mut ja)?;
            let (bl, ba) = mb::point_bias_acceleration(model, &data, *id, &origin);
            let out = FrameOutput {
                position: array3(&x_WF.translation),
                rotation: matrix3(&x_WF.rotation),
                jacobian_linear: rows3(&jl),
                jacobian_angular: rows3(&ja),
                bias_acceleration_linear: array3(&bl),
                bias_acceleration_angular: array3(&ba),
            };
            Ok((name.clone(), out))
        })
        .collect::<Result<_, mb::SizeError>>()?;
    let mimic_joints = model
        .mimics
        .iter()
        .map(|m| MimicOutput {
            name: m.name.clone(),
            master: model.joints[m.master].name.clone(),
            multiplier: m.multiplier,
            offset: m.offset,
        })
        .collect();
    Ok(Output {
        nq: model.nq(),
        nv,
        joint_names: model.joint_names().map(String::from).collect(),
        mimic_joints,
        warnings: model.warnings.clone(),
        mass_matrix,
        bias,
        inverse_dynamics,
        frames,
    })
}
