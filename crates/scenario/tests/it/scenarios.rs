//! The project's scenario files load with an exact initial grasp; every kind of bad input is
//! refused in one line naming the file and the field; a short run records consistent rows.

use softgrasp_scenario::{IK_TOLERANCE, Record, Scenario};
use softgrasp_sim::Integration;
use std::ops::ControlFlow;
use std::path::PathBuf;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)
}

fn paper_text() -> String {
    std::fs::read_to_string(path("paper.toml")).unwrap()
}

/// Every fingertip sits on its face's normal through the requested point at the requested
/// depth, checked through the contact model (not the IK's own residual).
fn assert_grasp_exact(scenario: &Scenario) {
    assert!(scenario.grasp.residual < IK_TOLERANCE, "IK residual {:e}", scenario.grasp.residual);
    let system = &scenario.system;
    let mut ws = softgrasp_sim::Workspace::new(system);
    let mut controller = scenario.controller.clone();
    softgrasp_sim::evaluate(system, &mut ws, &mut controller, &scenario.initial, 0.0).unwrap();
    for (i, (spec, c)) in scenario.spec.fingers.iter().zip(&ws.contact.contacts).enumerate() {
        let want = spec.radius - spec.depth;
        assert!((c.delta_r - want).abs() < 1e-9, "finger {i}: Δr {} vs {want}", c.delta_r);
        let p = c.point_F;
        assert!(
            (p.x - spec.contact_point[0]).abs() < 1e-8
                && (p.y - spec.contact_point[1]).abs() < 1e-8,
            "finger {i}: {p:?}"
        );
    }
}

#[test]
fn scenario_files_load_with_an_exact_grasp() {
    for name in ["paper.toml", "paper_converging.toml", "four_finger_box.toml", "allegro_box.toml"]
    {
        let scenario = Scenario::load(path(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_grasp_exact(&scenario);
        let (s_min, s_max) = scenario.grasp.jacobian_singular_values;
        assert!(s_min > 1e-3 * s_max, "{name}: singular values {s_min} {s_max}");
    }
}

/// The generated scaling study (`cargo xtask robots`, docs/robots.md §6): every
/// `scenarios/scaling/*.toml` loads with an exact, regular grasp of its N fingers on `5 + 4 N`
/// joints, and its closed loop runs the scenario's whole duration without a fault event, turning
/// the object toward `R_d` by its end.
#[test]
fn scaling_scenarios_load_and_run() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(path("scaling"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let stems: Vec<String> =
        files.iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(stems, ["hand_2", "hand_3", "hand_4", "hand_6", "hand_8"]);
    for file in &files {
        let scenario = Scenario::load(file).unwrap_or_else(|e| panic!("{e}"));
        assert_grasp_exact(&scenario);
        let n = scenario.spec.fingers.len();
        assert_eq!(scenario.system.n_joints(), 5 + 4 * n, "{}", file.display());
        let (s_min, s_max) = scenario.grasp.jacobian_singular_values;
        assert!(s_min > 1e-2 * s_max, "{}: singular values {s_min} {s_max}", file.display());
        let record = Record::new(&scenario.system, &scenario.controller);
        let outcome =
            softgrasp_scenario::run(&scenario, scenario.duration, record, &|| false, |_| {
                ControlFlow::Continue(())
            });
        let fault = outcome.fault.as_ref().map(|(_, e)| e.to_string());
        assert!(fault.is_none(), "{}: {fault:?}", file.display());
        // Without settling the error first rises (to 0.32-0.34 rad at 0.2-0.3 s), then falls:
        // over the last 30 % of the run it must fall by more than 5 %.
        let error: Vec<f64> = outcome.record.column("attitude_error").unwrap().collect();
        let (late, last) = (error[error.len() * 7 / 10], error[error.len() - 1]);
        assert!(
            last < 0.95 * late,
            "{}: attitude error {late} -> {last} over the last 30 % of the run",
            file.display()
        );
    }
}

/// The Allegro hand's grasp (docs/robots.md §7): the vendored URDF's 16 joints, the IK seed
/// within 0.05 rad of the solved grasp, and its settled start followed by 0.5 s of attitude
/// control without a fault event, the attitude error falling.
#[test]
fn allegro_scenario_settles_and_runs() {
    let scenario = Scenario::load(path("allegro_box.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scenario.system.n_joints(), 16);
    let seed = scenario.spec.initial.q_guess.as_ref().unwrap();
    let moved = seed.iter().zip(&scenario.grasp.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(moved < 0.05, "the IK moved a joint {moved} rad from the seed");
    // `run` settles first.
    let record = Record::new(&scenario.system, &scenario.controller);
    let outcome =
        softgrasp_scenario::run(&scenario, 0.5, record, &|| false, |_| ControlFlow::Continue(()));
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault.map(|(_, e)| e.to_string()));
    let error: Vec<f64> = outcome.record.column("attitude_error").unwrap().collect();
    let (first, last) = (error[0], error[error.len() - 1]);
    assert!(last < first, "attitude error {first} -> {last}");
}

/// `paper.toml` with `from` replaced by `to` must be refused with a message containing `want`.
fn refused(from: &str, to: &str, want: &str) {
    let text = paper_text();
    assert!(text.contains(from), "test setup: {from:?} not in paper.toml");
    let err = Scenario::from_toml(&text.replacen(from, to, 1), &path("paper.toml"))
        .expect_err(want)
        .to_string();
    let file = path("paper.toml").display().to_string();
    assert!(err.starts_with(&format!("{file}: ")), "{err}");
    assert!(!err.contains('\n'), "not one line: {err}");
    assert!(err.contains(want), "{err}\n  should contain: {want}");
}

#[test]
fn bad_fields_are_refused_in_one_line() {
    refused("name = \"paper\"", "name = \"paper\"\ncolour = \"red\"", "unknown field `colour`");
    refused(
        "depth = 0.01\nradius = 0.070",
        "depth = 0.08\nradius = 0.070",
        "fingers[0].depth: 0.08 m must be below the radius 0.07 m",
    );
    refused(
        "face = 2",
        "face = 7",
        "fingers[2].face: 7 is not a face index (the object has 5 faces)",
    );
    refused("link = \"tip2\"", "link = \"tip9\"", "fingers[1].link");
    refused(
        "link = \"tip2\"",
        "link = \"tip1\"",
        "fingers[1].link: 'tip1' already carries fingers[0]",
    );
    refused(
        "contact_point = [0.0, 0.0]",
        "contact_point = [0.5, 0.0]",
        "fingers[0].contact_point: [0.5, 0.0] is not inside face 0",
    );
    refused(
        "0.01065, 0.01300, 0.00530, 0.00165,",
        "0.01065, 0.01300, 0.00530,",
        "control.joint_damping: 17 values given, the robot has 18 joints",
    );
    refused(
        "desired_attitude = { axis_angle = [0.1, 0.2, 0.2] }",
        "desired_attitude = { quaternion = [1.0, 0.1, 0.0, 0.0] }",
        "control.desired_attitude: quaternion [w, x, y, z] has norm",
    );
    refused(
        "attitude = { axis_angle = [0.0, 0.0, 0.0] }",
        "attitude = { matrix = [[1, 0, 0], [0, 1, 0], [0, 0, 2]] }",
        "object.attitude: matrix is not a rotation",
    );
    refused("mass = 0.037", "mass = -0.037", "object.mass: -0.037 must be a finite number > 0");
    refused("record_rate = 100.0", "record_rate = 300.0", "simulation.record_rate");
    refused("desired_force = 10.0", "desired_force = 0.0", "control.desired_force");
    refused(
        "position = [0.0, -2.15762, 0.72471]",
        "position = [0.0, -9.0, 0.72471]",
        "fingers: the initial grasp is unreachable",
    );
    refused(
        "urdf = \"../robots/paper_hand_arm.urdf\"",
        "urdf = \"../robots/none.urdf\"",
        "robot.urdf:",
    );
    refused("kind = \"prism\"", "kind = \"sphere\"", "unknown variant `sphere`");
    refused(
        "step = 1.0e-3",
        "step = 3.0e-3",
        "simulation.record_rate: 1 / record_rate = 1e-2 s must be a whole number of steps of 3e-3 s",
    );
    refused("duration = 10.0", "duration = \"long\"", "invalid type");
}

/// Issue 10's hostile values: wrong array lengths, finite but huge numbers, interpenetrating
/// fingertips, each named by its field.
#[test]
fn hostile_values_are_refused_naming_the_field() {
    let position = "position = [0.0, -2.15762, 0.72471]";
    let junk = "position = [0.0, -2.15762, 0.72471, \"junk\"]";
    refused(position, junk, "invalid length 4, expected an array of exactly 3 elements");
    refused(position, "position = [0.0, -2.15762]", "invalid length 2");
    let gravity = "gravity = [0.0, 0.0, 0.0]";
    refused(gravity, "gravity = [0.0, 0.0, 0.0, -9.81]", "invalid length 4");
    refused(gravity, "gravity = [0.0, 0.0, -1e308]", "robot.gravity[2]: -1e308 is out of range");
    refused(gravity, "gravity = [nan, 0.0, 0.0]", "robot.gravity[0]: NaN is not a finite number");
    refused("mass = 0.037", "mass = 1e300", "object.mass: 1e300 is out of range (|x| ≤ 1e6)");
    let inertia = "inertia = [1.273e-3, 0.193e-3, 1.148e-3]";
    refused(inertia, "inertia = [1e300, 1.0, 1.0]", "object.inertia[0]: 1e300 is out of range");
    refused(inertia, "inertia = [1.0e-3, 0.2e-3, 0.5e-3]", "object.inertia: ");
    refused(inertia, "inertia = [1e-3, 1e-3]", "inertia = [1e-3, 1e-3]");
    refused(
        "[0.092, 1.833]",
        "[0.092, 1.833, 7.0]",
        "invalid length 3, expected an array of exactly 2",
    );
    refused(
        "stiffness = 1.0e5",
        "stiffness = 1e300",
        "fingers[0].stiffness: 1e300 is out of range",
    );
    refused(
        "attitude_gain = 0.24",
        "attitude_gain = inf",
        "control.attitude_gain: inf is not a finite",
    );
    refused(
        "link = \"tip2\"\nface = 1",
        "link = \"tip2\"\nface = 0",
        "fingers[1]: its fingertip sphere overlaps that of fingers[0] ('tip2' and 'tip1')",
    );
}

/// Runs that would take more than `max_steps` steps are refused with the count, and a phase
/// stops at the limit.
#[test]
fn step_counts_are_bounded() {
    let mut scenario = Scenario::load(path("paper.toml")).unwrap();
    assert_eq!(scenario.max_steps, softgrasp_scenario::MAX_STEPS);
    assert_eq!(scenario.steps_needed(10.0), 10_000.0);
    scenario.check_steps(10.0).unwrap();
    let err = scenario.check_steps(1e9).unwrap_err().to_string();
    assert!(err.contains("simulation.duration: 1e12 integration steps needed"), "{err}");
    refused("duration = 10.0", "duration = 10.0\nmax_steps = 0", "simulation.max_steps");
    // At the limit the run stops with a StepLimit fault, its record up to there.
    scenario.max_steps = 5;
    let record = Record::new(&scenario.system, &scenario.controller);
    let outcome =
        softgrasp_scenario::run(&scenario, 0.05, record, &|| false, |_| ControlFlow::Continue(()));
    let (_, fault) = outcome.fault.expect("stopped at the limit");
    assert_eq!(fault.kind(), "StepLimit");
    assert_eq!(outcome.steps, 5);
}

/// A desired attitude a half turn from the start: loaded, with one warning naming the field.
#[test]
fn a_half_turn_desired_attitude_warns() {
    let paper = Scenario::load(path("paper.toml")).unwrap();
    assert!(paper.warnings.is_empty());
    let text = paper_text().replacen(
        "desired_attitude = { axis_angle = [0.1, 0.2, 0.2] }",
        "desired_attitude = { axis_angle = [0.0, 3.141592653589793, 0.0] }",
        1,
    );
    let scenario = Scenario::from_toml(&text, &path("paper.toml")).unwrap();
    assert_eq!(scenario.warnings.len(), 1);
    assert!(
        scenario.warnings[0].contains("control.desired_attitude")
            && scenario.warnings[0].contains("saddle")
    );
    // 1e-3 rad short of the half turn: no warning.
    let near = text.replacen("3.141592653589793", "3.1405926535897932", 1);
    assert!(Scenario::from_toml(&near, &path("paper.toml")).unwrap().warnings.is_empty());
}

#[test]
fn a_short_run_records_consistent_rows() {
    let mut scenario = Scenario::load(path("paper.toml")).unwrap();
    // At 0.5 ms (half the file's step) the violent start keeps `|A v|` below 1e-9.
    scenario.integration = Integration::Rk4 { step: 5e-4 };
    let record = Record::new(&scenario.system, &scenario.controller);
    let outcome =
        softgrasp_scenario::run(&scenario, 0.05, record, &|| false, |_| ControlFlow::Continue(()));
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault.map(|(_, e)| e));
    let record: &Record = &outcome.record;
    assert_eq!(record.len(), 6);
    assert_eq!(record.values().unwrap().len(), record.len() * record.width());
    assert_eq!(outcome.steps, 100);
    let t: Vec<f64> = record.column("t").unwrap().collect();
    for (k, t) in t.iter().enumerate() {
        assert!((t - 0.01 * k as f64).abs() < 1e-12, "{t}");
    }
    let max = |name: &str| record.column(name).unwrap().fold(0.0, |m: f64, x| m.max(x.abs()));
    assert!(max("constraint_residual") < 1e-9);
    assert!(max("dl_mismatch") < 1e-9);
    // The energy balance along the computed motion, at the step resolution: far below the
    // size of the dissipation and D it balances.
    let scale = max("D") + max("diss_joint") + max("diss_normal");
    assert!(max("power_residual") < 1e-3 * scale, "{} vs {scale}", max("power_residual"));
    // Initial attitude error: the scenario's 0.3 rad turn.
    assert!(
        (record.row(0).unwrap()
            [record.header().iter().position(|h| h == "attitude_error").unwrap()]
            - 0.3)
            .abs()
            < 1e-12
    );
}

#[test]
fn a_robot_without_joints_is_refused() {
    let dir = std::env::temp_dir().join(format!("softgrasp-nojoint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("r.urdf"),
        r#"<robot name="r"><link name="base"/><link name="tip1"/>
        <joint name="f" type="fixed"><parent link="base"/><child link="tip1"/></joint></robot>"#,
    )
    .unwrap();
    let text =
        paper_text().replace("../robots/paper_hand_arm.urdf", dir.join("r.urdf").to_str().unwrap());
    let err = Scenario::from_toml(&text, &dir.join("s.toml")).unwrap_err().to_string();
    assert!(err.contains("robot.urdf:") && err.contains("has no moving joints"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The URDF's loader warnings are the scenario's first warnings; a robot with a joint that
/// moves no mass (it loads, with a warning) cannot be simulated: refused at `robot.urdf`.
#[test]
fn urdf_warnings_are_kept_and_a_massless_joint_is_refused() {
    let dir = softgrasp_testkit::scratch_dir("scenario-urdf-warnings");
    let urdf = std::fs::read_to_string(path("../robots/paper_hand_arm.urdf")).unwrap();
    let with = |name: &str, urdf: String| {
        std::fs::write(dir.join(name), urdf).unwrap();
        let text = paper_text().replace("../robots/paper_hand_arm.urdf", name);
        Scenario::from_toml(&text, &dir.join("s.toml"))
    };
    // f1_link3's izz above ixx + iyy: no rigid body has it.
    let doubtful = urdf.replacen("izz=\"3.1e-05\"", "izz=\"0.002\"", 1);
    assert_ne!(doubtful, urdf, "test setup");
    let scenario = with("doubtful.urdf", doubtful).unwrap();
    let w = &scenario.warnings[0];
    assert!(
        w.contains("doubtful.urdf: link 'f1_link3' <inertial>") && w.contains("triangle"),
        "{w}"
    );
    // f1_link3 without its inertial: joint f1_j5 moves nothing.
    let start = urdf.find("<link name=\"f1_link3\">").unwrap();
    let end = start + urdf[start..].find("</link>").unwrap() + "</link>".len();
    let massless = format!("{}<link name=\"f1_link3\"/>{}", &urdf[..start], &urdf[end..]);
    let err = with("massless.urdf", massless).unwrap_err().to_string();
    assert!(
        err.contains(": robot.urdf: ")
            && err.contains("massless.urdf: joint 'f1_j5' moves no mass at q = 0")
            && err.ends_with("the robot cannot be simulated")
            && !err.contains('\n'),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A parameter of several fields (`fields = [...]`) sets or scales them together, its column
/// named by them (` (×)` for a factor); a path varied twice, `field` with `fields` and an
/// empty list are refused naming the parameter.
#[test]
fn a_parameter_of_several_fields_varies_them_together() {
    use softgrasp_scenario::Sweep;
    let dir = softgrasp_testkit::scratch_dir("sweep-fields");
    let sweep = |parameters: &str| {
        let text = format!("base = {:?}\nduration = 0.1\n{parameters}", path("paper.toml"));
        std::fs::write(dir.join("s.toml"), text).unwrap();
        Sweep::load(dir.join("s.toml"))
    };
    let zipped = "[[parameters]]\nfields = [\"object.mass\", \"object.inertia\"]\nmode = \"scale\"\n\
                  values = [2.0, 3.0]\n[[parameters]]\nfield = \"control.attitude_gain\"\nvalues = [0.1]\n";
    let s = sweep(zipped).unwrap();
    assert_eq!(s.columns(), ["object.mass+object.inertia (×)", "control.attitude_gain"]);
    assert_eq!(s.header()[1], "object.mass+object.inertia (×)");
    let run = s.scenario(1).unwrap();
    let base = Scenario::load(path("paper.toml")).unwrap();
    assert_eq!(run.spec.object.mass, 3.0 * base.spec.object.mass);
    let diagonal = |sc: &Scenario| match sc.spec.object.inertia {
        Some(softgrasp_spec::InertiaSpec::Diagonal(d)) => d,
        ref other => panic!("{other:?}"),
    };
    let (scaled, nominal) = (diagonal(&run), diagonal(&base));
    assert!((0..3).all(|k| scaled[k] == 3.0 * nominal[k]), "{scaled:?} vs {nominal:?}");
    assert_eq!(run.spec.control.attitude_gain, 0.1);
    for (parameters, want) in [
        (
            "[[parameters]]\nfields = [\"object.mass\", \"object.mass\"]\nvalues = [1.0]\n",
            "parameters[0].fields: 'object.mass' is varied twice",
        ),
        (
            "[[parameters]]\nfield = \"object.mass\"\nvalues = [1.0]\n\
             [[parameters]]\nfields = [\"object.mass\"]\nvalues = [1.0]\n",
            "parameters[1].fields: 'object.mass' is varied twice",
        ),
        (
            "[[parameters]]\nfield = \"object.mass\"\nfields = [\"object.inertia\"]\nvalues = [1.0]\n",
            "parameters[0].field: give `field` or `fields`, one of them",
        ),
        ("[[parameters]]\nvalues = [1.0]\n", "parameters[0].field: give `field` or `fields`"),
        ("[[parameters]]\nfields = []\nvalues = [1.0]\n", "parameters[0].fields: is empty"),
        (
            "[[parameters]]\nfields = [\"object.mass\", \"object.colour\"]\nvalues = [1.0]\n",
            "parameters[0].fields: 'object.colour': the base scenario has no such field",
        ),
    ] {
        let err = sweep(parameters).unwrap_err().to_string();
        assert!(err.contains(want) && !err.contains('\n'), "{err}\n  should contain: {want}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The settling phase ends at its maximum duration (to within a step) when the velocities
/// stay above the tolerance, as the contact vibration of the paper's grasp keeps them.
#[test]
fn settling_ends_at_its_maximum_duration() {
    let scenario = Scenario::load(path("paper_converging.toml")).unwrap();
    let settled = softgrasp_scenario::settle(&scenario, &|| false).unwrap();
    let max = scenario.settling().unwrap().0.max_duration;
    assert!((settled.duration - max).abs() < 1e-3, "{}", settled.duration);
    assert!(!settled.converged && settled.max_velocity >= 1e-3);
    assert_eq!(settled.state.v.amax(), settled.max_velocity);
}

/// `initial.settle.step` is the settling phase's step for the run's method: settling with it is
/// settling under a run integrator of that step, to the last bit; it must be a positive number.
#[test]
fn settling_takes_its_own_step() {
    let text = std::fs::read_to_string(path("paper_converging.toml")).unwrap();
    let (own, run) = ("step = 1.0e-3\n", r#"integrator = { method = "rk4", step = 1.0e-2 }"#);
    assert!(text.contains(own) && text.contains(run), "the shipped file changed");
    let file = path("paper_converging.toml");
    let with_own = Scenario::from_toml(&text, &file).unwrap();
    let same_run = text.replace(own, "").replace(run, &run.replace("1.0e-2", "1.0e-3"));
    let same_run = Scenario::from_toml(&same_run, &file).unwrap();
    assert_eq!(with_own.integration, Integration::Rk4 { step: 1e-2 });
    let a = softgrasp_scenario::settle(&with_own, &|| false).unwrap();
    let b = softgrasp_scenario::settle(&same_run, &|| false).unwrap();
    let end = |s: softgrasp_scenario::Settled| {
        (s.state.q, s.state.p_WO, s.state.R_WO, s.state.v, s.duration)
    };
    assert_eq!(end(a), end(b));
    let zero = text.replace(own, "step = 0.0\n");
    let err = Scenario::from_toml(&zero, &file).unwrap_err().to_string();
    assert!(err.contains("initial.settle.step") && err.contains("> 0"), "{err}");
}

/// `initial.settle.integrator` gives the settling phase its own method: settling with
/// Rosenbrock at 10 ms is settling under a Rosenbrock run integrator at 10 ms, to the last bit,
/// and lands near RK4's settled state; a step and an integrator together, and a zero
/// `jacobian_steps`, are refused naming the field.
#[test]
fn settling_takes_its_own_integrator() {
    let text = std::fs::read_to_string(path("paper_converging.toml")).unwrap();
    let (own, run) = ("step = 1.0e-3\n", r#"integrator = { method = "rk4", step = 1.0e-2 }"#);
    assert!(text.contains(own) && text.contains(run), "the shipped file changed");
    let file = path("paper_converging.toml");
    let rosenbrock =
        r#"integrator = { method = "rosenbrock", step = 1.0e-2, jacobian_steps = 25 }"#;
    let with_own = text.replace(own, &format!("{rosenbrock}\n"));
    let with_own = Scenario::from_toml(&with_own, &file).unwrap();
    assert_eq!(with_own.integration, Integration::Rk4 { step: 1e-2 });
    let same_run = text.replace(own, "").replace(run, rosenbrock);
    let same_run = Scenario::from_toml(&same_run, &file).unwrap();
    assert_eq!(same_run.integration, Integration::Rosenbrock { step: 1e-2, jacobian_steps: 25 });
    let a = softgrasp_scenario::settle(&with_own, &|| false).unwrap();
    let b = softgrasp_scenario::settle(&same_run, &|| false).unwrap();
    assert_eq!((&a.state.q, &a.state.v, a.duration), (&b.state.q, &b.state.v, b.duration));
    let rk4 =
        softgrasp_scenario::settle(&Scenario::from_toml(&text, &file).unwrap(), &|| false).unwrap();
    let dq = (&a.state.q - &rk4.state.q).amax();
    assert!(dq < 1e-3, "settled {dq} rad from RK4's");

    let both = text.replace(own, &format!("{own}{rosenbrock}\n"));
    let err = Scenario::from_toml(&both, &file).unwrap_err().to_string();
    assert!(err.contains("initial.settle.step: give the settling phase either"), "{err}");
    let zero = text.replace(own, &format!("{}\n", rosenbrock.replace("= 25", "= 0")));
    let err = Scenario::from_toml(&zero, &file).unwrap_err().to_string();
    assert!(err.contains("initial.settle.integrator.jacobian_steps: must be at least 1"), "{err}");
    let zero_run = text.replace(run, &rosenbrock.replace("= 25", "= 0"));
    let err = Scenario::from_toml(&zero_run, &file).unwrap_err().to_string();
    assert!(err.contains("simulation.integrator.jacobian_steps: must be at least 1"), "{err}");
}

/// `docs/<file>` holds `table` exactly between its `<!-- <marker>:begin -->` and
/// `<!-- <marker>:end -->` lines.
fn assert_docs_hold(file: &str, marker: &str, table: &str) {
    let docs = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs").join(file),
    )
    .unwrap();
    let (begin, end) = (format!("<!-- {marker}:begin -->\n"), format!("<!-- {marker}:end -->"));
    let start =
        docs.find(&begin).unwrap_or_else(|| panic!("docs/{file}: no {begin}")) + begin.len();
    let stop = docs[start..].find(&end).unwrap_or_else(|| panic!("docs/{file}: no {end}")) + start;
    assert_eq!(
        docs[start..stop],
        *table,
        "docs/{file}'s {marker} table is stale; replace it with:\n{table}"
    );
}

/// `docs/outputs.md` holds the record's column table exactly as [`markdown_table`] writes it
/// from the one column table the record is written from.
#[test]
fn the_docs_list_the_record_columns() {
    let table =
        softgrasp_record::markdown_table("the paper's law", softgrasp_control::PAPER_COLUMNS);
    assert_docs_hold("outputs.md", "columns", &table);
}

/// `docs/limits.md` lists the scenario's fields with their symbols, units and bounds as
/// [`softgrasp_scenario::FIELDS`] has them (the loader's bounds, the figures' axis labels).
#[test]
fn the_docs_list_the_scenario_fields() {
    assert_docs_hold("limits.md", "fields", &softgrasp_scenario::fields_markdown_table());
}

/// A header is the groups' names in order; a controller without a desired attitude or the
/// paper's nominal forces gets no columns for them.
#[test]
fn the_header_follows_the_column_table() {
    let scenario = Scenario::load(path("paper.toml")).unwrap();
    let record = Record::new(&scenario.system, &scenario.controller);
    let header = record.header();
    assert_eq!(header[0], "t");
    assert_eq!(header[1], "q_arm_j1");
    for name in ["Rd_22", "attitude_error", "f_3", "lambda_Z_3", "dlw_z", "dl_mismatch", "E"] {
        assert!(header.iter().any(|h| h == name), "{name}");
    }
    struct Hold;
    impl softgrasp_control::Controller for Hold {
        fn torques(
            &mut self,
            _: &softgrasp_control::ControlInput<'_>,
            u: &mut [f64],
        ) -> Result<(), softgrasp_control::ControlError> {
            u.fill(0.0);
            Ok(())
        }
    }
    let plain = Record::new(&scenario.system, &Hold);
    assert_eq!(plain.width(), record.width() - 9 - 1 - 24 - 1, "no R_d, error, Δλ, mismatch");
    assert!(!plain.header().iter().any(|h| h.starts_with("dl") || h.starts_with("Rd_")));
}

/// Each kind of refusal is its own variant, with the file and, where there is one, the field:
/// an unreadable file, text that is not the schema's TOML, a field's value, an initial grasp.
#[test]
fn each_kind_of_refusal_is_its_own_variant_with_its_file_and_field() {
    let paper = path("paper.toml");
    let text = std::fs::read_to_string(&paper).unwrap();
    let load = |old: &str, new: &str| {
        assert!(text.contains(old), "{old}");
        Scenario::from_toml(&text.replace(old, new), &paper).unwrap_err()
    };
    let file = paper.display().to_string();
    let missing = Scenario::load(path("missing.toml")).unwrap_err();
    assert_eq!((missing.kind(), missing.field()), ("read", None));
    let unknown = load("mass = 0.037", "mass = 0.037\nmas = 1.0");
    assert_eq!((unknown.kind(), unknown.file(), unknown.field()), ("syntax", file.as_str(), None));
    assert!(unknown.reason().contains("unknown field"), "{unknown}");
    let negative = load("desired_force = 10.0", "desired_force = -1.0");
    assert_eq!((negative.kind(), negative.field()), ("invalid", Some("control.desired_force")));
    // The object 10 m above the grasp the robot was built for: every field valid, the grasp not.
    let far = load("position = [0.0, -2.15762, 0.72471]", "position = [0.0, -2.15762, 10.72471]");
    assert_eq!((far.kind(), far.field()), ("grasp", Some("fingers")));
    assert!(far.reason().contains("unreachable"), "{far}");
    // The message reads as before: the file, the field, the reason.
    assert_eq!(far.to_string(), format!("{file}: fingers: {}", far.reason()));
}

/// A scenario compiled from its typed spec is the file's, and a spec's bad number is refused
/// by the same range check, naming its field.
#[test]
fn a_typed_spec_compiles_to_the_files_scenario_and_its_numbers_are_checked() {
    let paper = path("paper.toml");
    let loaded = Scenario::load(&paper).unwrap();
    let compiled = Scenario::compile(&loaded.spec, &paper).unwrap();
    assert_eq!(compiled.initial, loaded.initial);
    assert_eq!(compiled.controller.gains(), loaded.controller.gains());
    assert_eq!(compiled.resolved_spec(), loaded.resolved_spec());
    let mut spec = loaded.spec.clone();
    spec.sensor =
        Some(softgrasp_spec::SensorSpec { rate: 60.0, latency: -1.0, noise: 0.0, seed: 0 });
    let err = Scenario::compile(&spec, &paper).unwrap_err();
    assert_eq!(
        (err.field(), err.reason()),
        (Some("sensor.latency"), "-1 must be a finite number ≥ 0")
    );
}
