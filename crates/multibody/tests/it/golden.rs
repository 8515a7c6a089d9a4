//! softgrasp against Pinocchio 4.1.0's outputs on the vendored example-robot-data URDFs
//! (`tests/golden/*.json`, written by `tools/make_golden.py`), without Python: mass matrix,
//! bias and inverse dynamics with gravity, and frame placements, Jacobians and classical bias
//! accelerations of a few links, at 4 seeded states per robot, mapped by joint name.

use nalgebra::{Matrix3xX, Vector3};
use serde_json::Value;
use softgrasp_multibody::{self as mb, Data, Model};
use std::path::PathBuf;

/// Largest allowed `|softgrasp - pinocchio| / max(1, max |pinocchio|)` per quantity.
const TOL: f64 = 1e-12;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(vector).collect()
}

/// Scaled error of one quantity, accumulated as a maximum.
struct Worst {
    scaled: f64,
    what: String,
}

impl Worst {
    fn add(&mut self, what: &str, got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{what}: length");
        let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let err = got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale;
        assert!(err.is_finite() && err <= TOL, "{what}: scaled error {err:e} > {TOL:e}");
        if err > self.scaled {
            self.scaled = err;
            self.what = what.to_string();
        }
    }
}

#[test]
fn agrees_with_pinocchio_on_the_vendored_robots() {
    let dir = root().join("tests/golden");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/golden exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 4, "{files:?}");
    for file in files {
        let doc: Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).expect("JSON");
        let urdf = root().join(doc["urdf"].as_str().unwrap());
        let model = Model::from_urdf_file(&urdf).unwrap_or_else(|e| panic!("{e}"));
        let nv = model.nv();
        // Golden index k -> softgrasp coordinate.
        let names: Vec<&str> =
            doc["joint_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
        assert_eq!(names.len(), nv, "{}", file.display());
        let ours: Vec<&str> = model.joint_names().collect();
        let perm: Vec<usize> = names
            .iter()
            .map(|n| ours.iter().position(|o| o == n).unwrap_or_else(|| panic!("joint {n}")))
            .collect();
        let mimics: Vec<(String, String, f64, f64)> = doc["mimic_joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| {
                let s = |k: &str| m[k].as_str().unwrap().to_string();
                (
                    s("name"),
                    s("master"),
                    m["multiplier"].as_f64().unwrap(),
                    m["offset"].as_f64().unwrap(),
                )
            })
            .collect();
        let mut ours_mimics: Vec<(String, String, f64, f64)> = model
            .mimics
            .iter()
            .map(|m| (m.name.clone(), model.joints[m.master].name.clone(), m.multiplier, m.offset))
            .collect();
        ours_mimics.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(ours_mimics, mimics, "{}: mimic joints", file.display());
        let to_ours = |golden: &[f64]| -> Vec<f64> {
            let mut x = vec![0.0; nv];
            for (k, &p) in perm.iter().enumerate() {
                x[p] = golden[k];
            }
            x
        };
        let mut data = Data::new(&model);
        let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        let mut worst = Worst { scaled: 0.0, what: String::new() };
        for (s, state) in doc["states"].as_array().unwrap().iter().enumerate() {
            let tag = |what: &str| format!("{}: state {s}: {what}", file.display());
            let (q, v, a) = (
                to_ours(&vector(&state["q"])),
                to_ours(&vector(&state["v"])),
                to_ours(&vector(&state["a"])),
            );
            let g = Vector3::from_vec(vector(&state["gravity"]));
            let h = mb::crba(&model, &mut data, &q).unwrap().clone();
            let want = matrix(&state["mass_matrix"]);
            let got: Vec<f64> = (0..nv)
                .flat_map(|i| (0..nv).map(move |j| (i, j)))
                .map(|(i, j)| h[(perm[i], perm[j])])
                .collect();
            worst.add(&tag("mass_matrix"), &got, &want.concat());
            let bias = mb::nonlinear_effects(&model, &mut data, &q, &v, &g).unwrap();
            let got: Vec<f64> = perm.iter().map(|&p| bias[p]).collect();
            worst.add(&tag("bias"), &got, &vector(&state["bias"]));
            let tau = mb::rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
            let got: Vec<f64> = perm.iter().map(|&p| tau[p]).collect();
            worst.add(&tag("inverse_dynamics"), &got, &vector(&state["inverse_dynamics"]));
            mb::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
            for (link, want) in state["frames"].as_object().unwrap() {
                let f = model.frame_id(link).unwrap_or_else(|| panic!("link {link}"));
                let x = mb::frame_placement(&model, &data, f);
                worst.add(
                    &tag(&format!("{link} position")),
                    x.translation.as_slice(),
                    &vector(&want["position"]),
                );
                let r: Vec<f64> = (0..3)
                    .flat_map(|i| (0..3).map(move |j| (i, j)))
                    .map(|(i, j)| x.rotation[(i, j)])
                    .collect();
                worst.add(
                    &tag(&format!("{link} rotation")),
                    &r,
                    &matrix(&want["rotation"]).concat(),
                );
                mb::point_jacobian(&model, &data, f, &Vector3::zeros(), &mut jl, &mut ja).unwrap();
                for (key, j) in [("jacobian_linear", &jl), ("jacobian_angular", &ja)] {
                    let got: Vec<f64> =
                        (0..3).flat_map(|r| perm.iter().map(move |&p| j[(r, p)])).collect();
                    worst.add(&tag(&format!("{link} {key}")), &got, &matrix(&want[key]).concat());
                }
                let (bl, ba) = mb::point_bias_acceleration(&model, &data, f, &Vector3::zeros());
                worst.add(
                    &tag(&format!("{link} bias_acceleration_linear")),
                    bl.as_slice(),
                    &vector(&want["bias_acceleration_linear"]),
                );
                worst.add(
                    &tag(&format!("{link} bias_acceleration_angular")),
                    ba.as_slice(),
                    &vector(&want["bias_acceleration_angular"]),
                );
            }
        }
        println!("{}: worst scaled error {:.2e} ({})", file.display(), worst.scaled, worst.what);
    }
}
