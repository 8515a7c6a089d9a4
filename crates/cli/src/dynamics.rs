//! `softgrasp dynamics`: a robot's dynamics at one state, as one JSON object on stdout.

use crate::input::{joint_vector, load_model, vector3};
use nalgebra::{DMatrix, Matrix3, Matrix3xX, Vector3};
use serde::Serialize;
use softgrasp_multibody::{self as mb, Data, Model};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The robot's URDF.
    #[arg(long)]
    urdf: PathBuf,
    /// Joint positions, comma-separated in `joint_names` order (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// Joint velocities (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    v: Option<String>,
    /// Joint accelerations: adds `inverse_dynamics` to the output.
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Gravity in the world frame, GX,GY,GZ (default none).
    #[arg(long, allow_hyphen_values = true)]
    gravity: Option<String>,
    /// A link whose placement, Jacobians and bias accelerations to print (repeatable).
    #[arg(long = "frame")]
    frames: Vec<String>,
}

#[derive(Serialize)]
struct Output {
    nq: usize,
    nv: usize,
    joint_names: Vec<String>,
    mass_matrix: Vec<Vec<f64>>,
    bias: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inverse_dynamics: Option<Vec<f64>>,
    frames: BTreeMap<String, FrameOutput>,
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
    let model = load_model(&args.urdf)?;
    let q = joint_vector("--q", args.q.as_deref(), &model)?;
    let v = joint_vector("--v", args.v.as_deref(), &model)?;
    let a = args.a.as_deref().map(|a| joint_vector("--a", Some(a), &model)).transpose()?;
    let gravity = vector3("--gravity", args.gravity.as_deref())?;
    let frames = args
        .frames
        .iter()
        .map(|name| {
            model.frame_id(name).map(|id| (name.clone(), id)).ok_or_else(|| {
                format!("--frame '{name}': {} has no link of that name", args.urdf.display())
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let output = evaluate(&model, &q, &v, a.as_deref(), &gravity, &frames);
    let text = serde_json::to_string(&output).map_err(|e| format!("cannot write JSON: {e}"))?;
    crate::print_line(&text)
}

fn evaluate(
    model: &Model,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
    gravity: &Vector3<f64>,
    frames: &[(String, softgrasp_multibody::FrameId)],
) -> Output {
    let mut data = Data::new(model);
    let nv = model.nv();
    let mass_matrix = rows(mb::crba(model, &mut data, q));
    let bias = mb::nonlinear_effects(model, &mut data, q, v, gravity).as_slice().to_vec();
    let inverse_dynamics =
        a.map(|a| mb::rnea(model, &mut data, q, v, a, gravity).as_slice().to_vec());
    mb::forward_kinematics_velocity(model, &mut data, q, v);
    let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
    let origin = Vector3::zeros();
    let frames = frames
        .iter()
        .map(|(name, id)| {
            let x_WF = mb::frame_placement(model, &data, *id);
            mb::point_jacobian(model, &data, *id, &origin, &mut jl, &mut ja);
            let (bl, ba) = mb::point_bias_acceleration(model, &data, *id, &origin);
            let out = FrameOutput {
                position: array3(&x_WF.translation),
                rotation: matrix3(&x_WF.rotation),
                jacobian_linear: rows3(&jl),
                jacobian_angular: rows3(&ja),
                bias_acceleration_linear: array3(&bl),
                bias_acceleration_angular: array3(&ba),
            };
            (name.clone(), out)
        })
        .collect();
    Output {
        nq: model.nq(),
        nv,
        joint_names: model.joint_names().map(String::from).collect(),
        mass_matrix,
        bias,
        inverse_dynamics,
        frames,
    }
}
