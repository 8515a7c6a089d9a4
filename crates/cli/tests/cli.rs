//! The `softgrasp` binary as a user runs it: JSON on stdout, one-line errors and exit code 2.

use serde_json::Value;
use std::process::{Command, Output};

fn softgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softgrasp")).args(args).output().expect("binary runs")
}

fn robot(name: &str) -> String {
    format!("{}/../../robots/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn dynamics_prints_consistent_json() {
    let urdf = robot("arm7.urdf");
    let q = "0.1,-0.2,0.3,-0.4,0.5,-0.6,0.7";
    let a = "1,2,3,4,5,6,7";
    let out = softgrasp(&[
        "dynamics",
        "--urdf",
        &urdf,
        "--q",
        q,
        "--v",
        q,
        "--a",
        a,
        "--gravity",
        "0,0,-9.81",
        "--frame",
        "tool",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["nv"], 7);
    assert_eq!(json["joint_names"].as_array().unwrap().len(), 7);
    let m: Vec<Vec<f64>> = json["mass_matrix"].as_array().unwrap().iter().map(numbers).collect();
    let (bias, tau) = (numbers(&json["bias"]), numbers(&json["inverse_dynamics"]));
    let acc: Vec<f64> = a.split(',').map(|s| s.parse().unwrap()).collect();
    for i in 0..7 {
        // inverse_dynamics = H a + bias, and H is symmetric.
        let ma: f64 = (0..7).map(|j| m[i][j] * acc[j]).sum();
        assert!((tau[i] - ma - bias[i]).abs() < 1e-10 * (1.0 + tau[i].abs()));
        for j in 0..7 {
            assert_eq!(m[i][j], m[j][i]);
        }
    }
    let tool = &json["frames"]["tool"];
    assert_eq!(tool["jacobian_linear"].as_array().unwrap().len(), 3);
    assert_eq!(numbers(&tool["jacobian_angular"][0]).len(), 7);
    assert_eq!(numbers(&tool["position"]).len(), 3);
    assert_eq!(numbers(&tool["bias_acceleration_linear"]).len(), 3);
}

#[test]
fn defaults_are_zero_state_without_gravity() {
    let out = softgrasp(&["dynamics", "--urdf", &robot("arm7.urdf")]);
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(numbers(&json["bias"]).iter().all(|b| *b == 0.0));
    assert!(json.get("inverse_dynamics").is_none());
}

fn one_line_error(args: &[&str]) -> String {
    let out = softgrasp(args);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

#[test]
fn bad_input_gets_one_line_errors() {
    let urdf = robot("arm7.urdf");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--q", "1,2"]);
    assert!(e.starts_with("softgrasp: --q: 2 numbers given, the model has 7 joints ("), "{e}");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--frame", "no_such_link"]);
    assert!(e.contains("--frame 'no_such_link'") && e.contains("has no link of that name"), "{e}");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--gravity", "0,-9.81"]);
    assert!(e.contains("--gravity: 2 numbers given, 3 expected"), "{e}");
    let e = one_line_error(&["dynamics", "--urdf", "missing.urdf"]);
    assert!(e.starts_with("softgrasp: missing.urdf: "), "{e}");
}

#[test]
fn bench_reports_every_kernel_as_json() {
    let out = softgrasp(&["bench", "--urdf", &robot("arm7.urdf"), "--json"]);
    assert!(out.status.success());
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["fk_ns", "jacobians_ns", "crba_ns", "rnea_ns", "aba_ns"] {
        assert!(json[k].as_f64().is_some_and(|t| t > 0.0), "{k}");
    }
}
