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

/// A bare call prints the usage and the subcommands; a misspelt flag or subcommand gets one
/// line with clap's suggestion.
#[test]
fn a_bare_call_shows_usage_and_typos_get_suggestions() {
    let out = softgrasp(&[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("Usage: softgrasp"), "{err}");
    for command in ["dynamics", "bench", "run", "sweep", "view"] {
        assert!(err.lines().any(|l| l.trim_start().starts_with(command)), "{command}: {err}");
    }
    let e = one_line_error(&["run", &scenario("paper.toml"), "--duraton", "1"]);
    assert!(e.contains("'--duraton'") && e.ends_with("(did you mean '--duration'?)\n"), "{e}");
    let e = one_line_error(&["swep", &scenario("paper.toml")]);
    assert!(e.contains("'swep'") && e.ends_with("(did you mean 'sweep'?)\n"), "{e}");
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
    for k in ["fk", "jacobians", "crba", "rnea", "aba"] {
        assert!(json[format!("{k}_ns")].as_f64().is_some_and(|t| t > 0.0), "{k}");
        // Batches of at most 2000 calls, fewer when a loaded machine makes calls slow.
        let calls = json[format!("{k}_calls_per_batch")].as_u64().unwrap_or(0);
        assert!((1..=2000).contains(&calls), "{k}: {calls} calls per batch");
    }
    assert_eq!(json["warnings"], serde_json::json!([]));
}

/// `bench --scenario FILE --json` prints every key of the closed-loop benchmark, positive and
/// consistent (the run's real-time ratio is its simulated time over its wall time).
#[test]
fn bench_times_a_scenario_as_json() {
    let dir = temp_dir("bench-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenario("paper.toml")).unwrap();
    let robot = robot("paper_hand_arm.urdf");
    let short = text
        .replace("../robots/paper_hand_arm.urdf", &robot)
        .replace("duration = 10.0", "duration = 0.05");
    assert_ne!(short, text.replace("../robots/paper_hand_arm.urdf", &robot), "no duration set");
    let file = dir.join("short.toml");
    std::fs::write(&file, short).unwrap();
    let out = softgrasp(&["bench", "--scenario", file.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let key = |k: &str| json[k].as_f64().unwrap_or_else(|| panic!("no {k} in {json}"));
    for k in ["evaluate_ns", "rk4_step_ns", "run_wall_s", "realtime_ratio", "unrecorded_run_wall_s"]
    {
        assert!(key(k) > 0.0, "{k}: {json}");
    }
    assert!(key("rk4_step_ns") > key("evaluate_ns"), "a step is several evaluations: {json}");
    let ratio = key("simulated_s") / key("run_wall_s");
    assert!((key("realtime_ratio") - ratio).abs() <= 1e-9 * ratio, "{json}");
    assert!(key("recording_share") < 1.0, "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("softgrasp-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `softgrasp run scenarios/paper.toml --duration DURATION` into a fresh directory.
fn run_paper(tag: &str, duration: &str) -> (std::path::PathBuf, Output) {
    let out = temp_dir(tag);
    let args =
        ["run", &scenario("paper.toml"), "--out", out.to_str().unwrap(), "--duration", duration];
    let result = softgrasp(&args);
    (out, result)
}

fn read_json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn run_writes_the_three_files() {
    let (out, result) = run_paper("run", "0.03");
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    // One closing line, though stderr is not a terminal.
    let err = String::from_utf8(result.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("'paper': IK residual ") && err.contains("0.030 s simulated"), "{err}");
    assert!(err.trim_end().ends_with(&format!("wrote {}", out.display())), "{err}");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t");
    for col in ["q_arm_j1", "R_22", "f_3", "lambda_Z_3", "E", "D", "dlw_z", "constraint_residual"] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let summary: Value = read_json(&out.join("summary.json"));
    assert_eq!(summary["rows"], 4);
    assert!(summary["fault"].is_null());
    assert!(summary["final_attitude_error"].as_f64().unwrap() > 0.0);
    let resolved: Value = read_json(&out.join("scenario.resolved.json"));
    assert_eq!(resolved["joint_names"].as_array().unwrap().len(), 18);
    assert!(resolved["grasp_ik"]["residual_m"].as_f64().unwrap() < 1e-9);
    assert_eq!(resolved["parameters"]["fingers"][0]["twist_viscosity"], 1e-3);
    // The four files and the marker of a softgrasp output, no temporary file.
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let expected = [
        ".softgrasp-output",
        "columns.json",
        "scenario.resolved.json",
        "summary.json",
        "timeseries.csv",
    ];
    assert_eq!(names, expected);
    // --quiet: nothing on stderr.
    let quiet = softgrasp(&[
        "run",
        &scenario("paper.toml"),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.03",
        "-q",
    ]);
    assert!(quiet.status.success() && quiet.stderr.is_empty(), "{quiet:?}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_refused_scenario_writes_nothing() {
    let dir = temp_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(scenario("paper.toml"))
        .unwrap()
        .replace("../robots/", &format!("{}/../../robots/", env!("CARGO_MANIFEST_DIR")));
    std::fs::write(&bad, text.replace("depth = 0.01\nradius", "depth = 0.5\nradius")).unwrap();
    let out = dir.join("out");
    let e = one_line_error(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(e.contains("fingers[0].depth: 0.5 m must be below the radius 0.07 m"), "{e}");
    assert!(!out.exists());
    let e = one_line_error(&["run", &scenario("paper.toml"), "--duration", "-1"]);
    assert!(e.contains("--duration: -1 must be a finite number > 0"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fault_stops_the_run_with_exit_code_3_and_complete_files() {
    let (out, result) = run_paper("fault", "1.0");
    assert_eq!(result.status.code(), Some(3));
    let err = String::from_utf8(result.stderr).unwrap();
    assert!(err.contains("stopped by a fault") && err.contains("lost contact"), "{err}");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["fault"]["kind"], "ContactLost");
    assert_eq!(summary["fault"]["finger"], 2);
    let t = summary["fault"]["time"].as_f64().unwrap();
    assert!(t > 0.5 && t < 0.6, "{t}");
    // The record reaches the last row before the fault.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last_t: f64 = csv.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(last_t <= t && t - last_t < 0.01 + 1e-9, "{last_t} vs {t}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_run_ending_between_rows_records_its_end_and_its_duration() {
    let (out, result) = run_paper("end", "0.015");
    assert!(result.status.success());
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let times: Vec<f64> =
        csv.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(times.len(), 3);
    assert!((times[2] - 0.015).abs() < 1e-12, "{times:?}");
    let resolved: Value = read_json(&out.join("scenario.resolved.json"));
    assert_eq!(resolved["parameters"]["simulation"]["duration"], 0.015);
    // Paths relative to the run directory: no local absolute path in a file to be shared.
    for field in ["urdf", "scenario_file"] {
        let path = std::path::Path::new(resolved[field].as_str().unwrap());
        assert!(path.is_relative() && path.starts_with(".."), "{field}: {}", path.display());
        assert!(out.join(path).is_file(), "{field}: {}", path.display());
    }
    assert!(resolved["urdf"].as_str().unwrap().ends_with("robots/paper_hand_arm.urdf"));
    std::fs::remove_dir_all(&out).unwrap();
}

/// A sweep file over `paper_converging.toml` in `dir`: 2 x 3 runs of 0.05 s.
fn small_sweep(dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let spec = dir.join("small.toml");
    let text = format!(
        "base = \"{}\"\nduration = 0.05\n\
         [[parameters]]\nfield = \"control.attitude_gain\"\nlog_range = [0.01, 0.5]\nsteps = 2\n\
         [[parameters]]\nfield = \"control.joint_damping\"\nmode = \"scale\"\nvalues = [0.5, 1.0, 2.0]\n",
        scenario("paper_converging.toml")
    );
    std::fs::write(&spec, text).unwrap();
    spec
}

#[test]
fn sweep_shards_concatenate_to_the_whole_sweep() {
    let dir = temp_dir("sweep");
    let spec = small_sweep(&dir);
    let sweep = |out: &str, extra: &[&str]| {
        let out = dir.join(out);
        let mut args = vec!["sweep", spec.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let result = softgrasp(&args);
        let err = String::from_utf8(result.stderr).unwrap();
        assert!(result.status.success(), "{err}");
        // One closing line (none with --quiet).
        let expected = usize::from(!extra.contains(&"--quiet"));
        assert_eq!(err.lines().count(), expected, "{err}");
        assert!(expected == 0 || err.contains(&format!("wrote {}", out.display())), "{err}");
        std::fs::read(out.join("sweep.csv")).unwrap()
    };
    let whole = sweep("whole", &["--jobs", "2"]);
    let parts: Vec<u8> = ["1/3", "2/3", "3/3"]
        .iter()
        .flat_map(|k| sweep(&k.replace('/', "of"), &["--shard", k, "--jobs", "1", "--quiet"]))
        .collect();
    assert_eq!(String::from_utf8(parts).unwrap(), String::from_utf8(whole.clone()).unwrap());
    let text = String::from_utf8(whole).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7, "{text}");
    // A scale factor's column says so.
    assert!(lines[0].starts_with("run,control.attitude_gain,control.joint_damping (×),outcome,"));
    // The grid: the first parameter slowest, the range's ends exactly.
    assert!(lines[1].starts_with("0,0.01,0.5,") && lines[6].starts_with("5,0.5,2,"), "{text}");
    let summary = read_json(&dir.join("whole/sweep.json"));
    assert_eq!(summary["runs_total"], 6);
    assert_eq!(summary["complete"], true);
    assert_eq!(
        summary["columns"],
        serde_json::json!(["control.attitude_gain", "control.joint_damping (×)"])
    );
    assert_eq!(summary["parameters"][1]["mode"], "scale");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_sweep_file_gets_a_one_line_error() {
    let dir = temp_dir("badsweep");
    let spec = small_sweep(&dir);
    let text = std::fs::read_to_string(&spec).unwrap();
    for (from, to, want) in [
        (
            "control.attitude_gain",
            "control.atitude_gain",
            "parameters[0].field: 'control.atitude_gain': the base scenario has no such field",
        ),
        ("steps = 2", "steps = 0", "parameters[0].steps: must be at least 1"),
        ("[0.01, 0.5]", "[0.0, 0.5]", "parameters[0].log_range: [0, 0.5] must be > 0"),
        ("duration = 0.05", "duration = -1", "duration: -1 must be a finite number > 0"),
    ] {
        std::fs::write(&spec, text.replace(from, to)).unwrap();
        let e = one_line_error(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        assert!(e.contains(want), "{e}\n  should contain: {want}");
    }
    std::fs::write(&spec, &text).unwrap();
    let e = one_line_error(&["sweep", spec.to_str().unwrap(), "--shard", "4/3"]);
    assert!(e.contains("--shard: '4/3' is not K/N"), "{e}");
    assert!(!dir.join("o").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

fn fixture(path: &str) -> String {
    format!("{}/../../tests/{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn dynamics_lists_mimic_joints_and_warnings() {
    let out =
        softgrasp(&["dynamics", "--urdf", &fixture("fixtures/good/mimic.urdf"), "--q", "0.3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((json["nq"].as_u64(), json["nv"].as_u64()), (Some(1), Some(1)));
    assert_eq!(json["joint_names"], serde_json::json!(["j1"]));
    let mimic = &json["mimic_joints"][0];
    assert_eq!((mimic["name"].as_str(), mimic["master"].as_str()), (Some("j2"), Some("j1")));
    assert_eq!((mimic["multiplier"].as_f64(), mimic["offset"].as_f64()), (Some(-1.0), Some(0.0)));
    assert_eq!(json["warnings"], serde_json::json!([]));
    assert!(out.stderr.is_empty());
    // The Allegro hand's triangle-inequality inertias: one stderr line and one entry each.
    let allegro = fixture("robots/allegro_right_hand/allegro_right_hand.urdf");
    let out = softgrasp(&["dynamics", "--urdf", &allegro]);
    assert!(out.status.success());
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let warnings = json["warnings"].as_array().unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(!warnings.is_empty() && stderr.lines().count() == warnings.len(), "{stderr}");
    for (line, w) in stderr.lines().zip(warnings) {
        assert_eq!(line, format!("softgrasp: warning: {}", w.as_str().unwrap()));
        assert!(line.contains("link '") && line.contains("allegro_right_hand.urdf: "), "{line}");
    }
    for command in ["dynamics", "bench"] {
        let e = one_line_error(&[command, "--urdf", &allegro, "--strict"]);
        assert!(e.contains("breaks the triangle inequality"), "{e}");
    }
    // A joint that moves no mass: H has its zero row, inverse dynamics works, with a warning.
    let massless = fixture("fixtures/good/massless_joint.urdf");
    let out = softgrasp(&["dynamics", "--urdf", &massless, "--q", "0.1,0.2", "--a", "1,1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["mass_matrix"][1], serde_json::json!([0.0, 0.0]));
    assert_eq!(json["inverse_dynamics"][1], 0.0);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with("softgrasp: warning: ") && stderr.contains("joint 'j2': moves no mass"),
        "{stderr}"
    );
    let e = one_line_error(&["dynamics", "--urdf", &massless, "--strict"]);
    assert!(e.contains("joint 'j2': moves no mass"), "{e}");
}

#[test]
fn out_of_range_inputs_are_refused_and_json_has_no_null() {
    let urdf = robot("arm7.urdf");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--v=1e200,0,0,0,0,0,0"]);
    assert!(e.contains("--v: 1e200 is out of range (|x| ≤ 1e4)"), "{e}");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--gravity=0,0,-1e308"]);
    assert!(e.contains("--gravity: -1e308 is out of range (|x| ≤ 1e3)"), "{e}");
    let e = one_line_error(&["dynamics", "--urdf", &urdf, "--q=1e5,0,0,0,0,0,0"]);
    assert!(e.contains("--q: 1e5 is out of range"), "{e}");
    // At the bounds every number is finite.
    let big = "1e4,-1e4,1e4,-1e4,1e4,-1e4,1e4";
    let out = softgrasp(&[
        "dynamics",
        "--urdf",
        &urdf,
        "--q",
        big,
        "--v",
        big,
        "--a=1e6,1e6,1e6,1e6,1e6,1e6,1e6",
        "--gravity=1e3,-1e3,1e3",
        "--frame",
        "tool",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("null"), "{text}");
}

#[test]
fn hostile_urdfs_are_refused_by_every_command() {
    let dir = temp_dir("hostile");
    std::fs::create_dir_all(&dir).unwrap();
    let deep = dir.join("deep.urdf");
    let depth = 20_000;
    let text = format!(
        "<robot name=\"r\"><link name=\"base\"/>{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    std::fs::write(&deep, text).unwrap();
    let deep = deep.to_str().unwrap();
    for command in ["dynamics", "bench"] {
        let e = one_line_error(&[command, "--urdf", deep]);
        assert!(e.contains("XML elements nested deeper than 64 levels"), "{e}");
    }
    let scenario_text = std::fs::read_to_string(scenario("paper.toml"))
        .unwrap()
        .replace("../robots/paper_hand_arm.urdf", deep);
    let toml = dir.join("deep.toml");
    std::fs::write(&toml, scenario_text).unwrap();
    let out_dir = dir.join("out");
    let e = one_line_error(&["run", toml.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert!(e.contains("XML elements nested deeper than 64 levels"), "{e}");
    // Not a regular file: refused at once instead of read forever.
    for path in ["/dev/zero", dir.to_str().unwrap()] {
        if std::path::Path::new(path).exists() {
            let e = one_line_error(&["dynamics", "--urdf", path]);
            assert!(e.ends_with(": is not a regular file\n"), "{e}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
