//! Beyond the paper (docs/model.md §12), each on the paper's hand-arm and on the four-finger
//! hand: gravity compensation, friction margins and `WouldSlip`, the attitude sensor, a moving
//! `R_d(t)` and disturbance pulses, from the scenario file to the record and the summary; every
//! new field's bad values refused in one line naming the file and the field.

use nalgebra::Vector3;
use softgrasp_multibody::{Data, rnea};
use softgrasp_scenario::{Record, RunOutcome, Scenario, ScenarioError, run};
use softgrasp_sim::Workspace;
use softgrasp_spatial::so3;
use std::ops::ControlFlow;
use std::path::PathBuf;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)
}

fn table(name: &str) -> toml::Table {
    toml::from_str(&std::fs::read_to_string(path(name)).unwrap()).unwrap()
}

/// `from` merged into `into`, table by table (other values, arrays of tables too, replaced).
fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// `name` with `patch` (TOML) merged into it.
fn patched(name: &str, patch: &str) -> Result<Scenario, ScenarioError> {
    let mut t = table(name);
    merge(&mut t, toml::from_str(patch).unwrap());
    Scenario::from_table(t, &path(name))
}

fn load(name: &str, patch: &str) -> Scenario {
    patched(name, patch).unwrap_or_else(|e| panic!("{e}"))
}

fn go(scenario: &Scenario, duration: f64) -> RunOutcome {
    let record = Record::new(&scenario.system, &scenario.controller);
    run(scenario, duration, record, &|| false, |_| ControlFlow::Continue(()))
}

/// The column `name` of an in-memory record.
fn column(record: &Record, name: &str) -> Vec<f64> {
    record.column(name).unwrap_or_else(|| panic!("no {name}")).collect()
}

/// The row recorded at time `t`.
fn row_at(record: &Record, t: f64) -> usize {
    column(record, "t")
        .iter()
        .position(|r| (r - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no row at {t}"))
}

/// The two robots every feature runs on, with the patch that makes each one's run short.
const ROBOTS: [(&str, &str); 2] = [
    ("paper_converging.toml", "[initial.settle]\nmax_duration = 0.5\n"),
    ("four_finger_box.toml", ""),
];

/// `u_g` equals RNEA at rest (an independent algorithm) minus the fingers' shares of the
/// assumed weight through their Jacobians, on both robots, with an assumed mass of 1 kg (not
/// the object's).
#[test]
fn compensation_is_rnea_gravity_minus_the_weight_through_the_jacobians() {
    for (name, _) in ROBOTS {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let s = load(
            name,
            "[robot]\ngravity = [0.0, 0.0, -9.81]\n[control.gravity_compensation]\nobject_mass = 1.0\n",
        );
        let m_hat = 1.0;
        let mut ws = Workspace::new(&s.system);
        softgrasp_sim::evaluate(&s.system, &mut ws, &mut s.controller.clone(), &s.initial, 0.0)
            .unwrap();
        let model = s.system.model();
        let n = model.nv();
        let zeros = vec![0.0; n];
        let q = s.initial.q.as_slice();
        let mut expected =
            rnea(model, &mut Data::new(model), q, &zeros, &zeros, &g).unwrap().clone();
        let share = g * (m_hat / s.system.n_fingers() as f64);
        for tip in &ws.fingertips {
            expected -= tip.jacobian_linear.transpose() * share;
        }
        let diff = (&ws.compensation - &expected).amax();
        assert!(diff < 1e-10 * (1.0 + expected.amax()), "{name}: {diff:e}");
        assert!(expected.amax() > 0.1, "{name}: gravity torques too small to test");
    }
}

/// The Allegro box in gravity: compensated, the settled grasp stays where the IK put it and the
/// attitude error falls below 0.02 rad in 5 s; uncompensated, the hand sags 13 cm while settling
/// and the error stalls above 0.1 rad.
#[test]
fn gravity_compensation_holds_the_allegro_box() {
    let compensated = Scenario::load(path("allegro_gravity.toml")).unwrap();
    let z_ik = compensated.initial.p_WO.z;
    let mut uncompensated = table("allegro_gravity.toml");
    uncompensated["control"].as_table_mut().unwrap().remove("gravity_compensation");
    let uncompensated = Scenario::from_table(uncompensated, &path("allegro_gravity.toml")).unwrap();
    let a = go(&compensated, 5.0);
    let b = go(&uncompensated, 5.0);
    assert!(a.fault.is_none() && b.fault.is_none());
    let (za, zb) = (a.settled.state.p_WO.z, b.settled.state.p_WO.z);
    assert!((za - z_ik).abs() < 1e-3, "compensated: settled at z {za} vs {z_ik}");
    assert!(zb < z_ik - 0.05, "uncompensated: settled at z {zb} vs {z_ik}");
    let (ea, eb) = (
        a.record.stats().last_attitude_error.unwrap(),
        b.record.stats().last_attitude_error.unwrap(),
    );
    assert!(ea < 0.02 && eb > 0.1, "final attitude errors {ea} and {eb}");
    // The compensation's torques are recorded.
    assert!(column(&a.record, "ug_joint_12.0").iter().any(|u| u.abs() > 1e-3));
}

/// Friction: the run reports the friction it needs; with less, `stop` ends it at the first step
/// a margin is negative with a typed `WouldSlip` event, `warn` notes it and goes on; with more,
/// every margin stays positive.
#[test]
fn a_contact_that_needs_more_friction_would_slip() {
    for (name, short) in ROBOTS {
        let duration = 0.5;
        let reference = go(&load(name, short), duration);
        let needed = reference.record.stats().max_friction_needed;
        assert!(needed > 0.0 && needed.is_finite(), "{name}: {needed}");
        let rows = column(&reference.record, "mu_needed_1");
        assert!(rows.iter().all(|&m| m <= needed + 1e-15), "{name}: rows exceed the maximum");
        let with = |mu: f64, policy: &str| {
            let mut t = table(name);
            for f in t["fingers"].as_array_mut().unwrap() {
                f.as_table_mut().unwrap().insert("friction".into(), toml::Value::Float(mu));
            }
            let patch = format!("{short}[simulation]\non_slip = \"{policy}\"\n");
            merge(&mut t, toml::from_str(&patch).unwrap());
            let s = Scenario::from_table(t, &path(name)).unwrap();
            let outcome = go(&s, duration);
            let summary = softgrasp_scenario::summarize(&s, &outcome, 1.0);
            (s, outcome, summary)
        };
        // Half the friction needed: stopped, at a row whose margin is negative.
        let (_, stopped, summary) = with(0.5 * needed, "stop");
        let fault = summary.fault.as_ref().unwrap_or_else(|| panic!("{name}: no WouldSlip"));
        assert_eq!(fault.kind, "WouldSlip", "{name}: {}", fault.message);
        let finger = fault.finger.unwrap();
        let margins = column(&stopped.record, &format!("slip_margin_{finger}"));
        assert!(*margins.last().unwrap() < 0.0, "{name}: last margin {:?}", margins.last());
        assert_eq!(*column(&stopped.record, "t").last().unwrap(), fault.time.unwrap());
        // Every earlier row had every margin positive: it stopped at the first slip.
        for i in 1..=table(name)["fingers"].as_array().unwrap().len() {
            let margins = column(&stopped.record, &format!("slip_margin_{i}"));
            assert!(margins[..margins.len() - 1].iter().all(|m| *m >= 0.0), "{name}: finger {i}");
        }
        assert!(fault.time.unwrap() < duration && fault.message.contains("would slip"));
        // Warned: the whole run, one warning line, the negative minimum in the summary.
        let (_, warned, summary) = with(0.5 * needed, "warn");
        assert!(warned.fault.is_none(), "{name}");
        assert!(
            summary.warnings.iter().any(|w| w.contains("would slip")),
            "{:?}",
            summary.warnings
        );
        assert!(summary.min_slip_margin.unwrap().margin < 0.0);
        // Twice the friction needed: never close.
        let (_, held, summary) = with(2.0 * needed, "stop");
        assert!(held.fault.is_none(), "{name}");
        assert!(summary.min_slip_margin.unwrap().margin > 0.0);
        assert!((summary.friction_needed.unwrap() - needed).abs() < 1e-12 * needed);
    }
}

/// The sensor on both robots: the record holds what the controller saw and how far off it was,
/// the run is the same for the same seed and another for another seed.
#[test]
fn a_noisy_delayed_sensor_is_recorded_and_seeded() {
    for (name, short) in ROBOTS {
        let with_latency = |seed: u64, latency: f64| {
            load(
                name,
                &format!(
                    "{short}[sensor]\nrate = 60.0\nlatency = {latency}\nnoise = 0.002\nseed = {seed}\n"
                ),
            )
        };
        let sensor = |seed: u64| with_latency(seed, 0.05);
        let a = go(&sensor(1), 0.5);
        let b = go(&sensor(1), 0.5);
        let c = go(&sensor(2), 0.5);
        assert!(a.fault.is_none(), "{name}: {:?}", a.fault);
        assert_eq!(a.record.values(), b.record.values(), "{name}: same seed, another run");
        assert_ne!(a.record.values(), c.record.values(), "{name}: another seed, the same run");
        let error = column(&a.record, "sensor_error");
        assert!(error.iter().all(|e| e.is_finite() && *e < 0.1), "{name}");
        // 50 ms of delay on a turning object: off by more than the same noise without it.
        let prompt = go(&with_latency(1, 0.0), 0.5);
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        let (late, now) = (mean(&error), mean(&column(&prompt.record, "sensor_error")));
        assert!(late > now, "{name}: mean sensor error {late:e} with latency, {now:e} without");
        // The measured attitude is a rotation held between deliveries: 60 Hz, 100 rows/s.
        let rm00 = column(&a.record, "Rm_00");
        let changes = rm00.windows(2).filter(|w| w[0] != w[1]).count();
        assert!((25..=32).contains(&changes), "{name}: {changes} deliveries in 0.5 s");
    }
}

/// Tracking on both robots: the record's `R_d` passes through the file's waypoints on time and
/// turns at the file's rate, and the tracking error stays bounded.
#[test]
fn a_moving_desired_attitude_is_tracked_and_recorded() {
    let rd = |record: &Record, row: usize| {
        nalgebra::Matrix3::from_fn(|i, j| column(record, &format!("Rd_{i}{j}"))[row])
    };
    for (name, short) in ROBOTS {
        let waypoints = load(
            name,
            &format!(
                "{short}[control.trajectory]\nkind = \"waypoints\"\nwaypoints = [{{ t = 0.2, attitude = {{ axis_angle = [0.0, 0.0, 0.1] }} }}, {{ t = 0.4, attitude = {{ axis_angle = [0.1, 0.0, 0.1] }} }}]\n"
            ),
        );
        let outcome = go(&waypoints, 0.6);
        assert!(outcome.fault.is_none(), "{name}: {:?}", outcome.fault);
        for (t, v) in [
            (0.2, Vector3::new(0.0, 0.0, 0.1)),
            (0.4, Vector3::new(0.1, 0.0, 0.1)),
            (0.6, Vector3::new(0.1, 0.0, 0.1)),
        ] {
            let row = row_at(&outcome.record, t);
            assert!((rd(&outcome.record, row) - so3::exp(&v)).amax() < 1e-12, "{name}: t = {t}");
        }
        let error = column(&outcome.record, "attitude_error");
        assert!(error.iter().all(|e| *e < 0.6), "{name}");

        let w = Vector3::new(0.0, 0.05, 0.0);
        let rate = load(
            name,
            &format!(
                "{short}[control.trajectory]\nkind = \"rate\"\nangular_velocity = [0.0, 0.05, 0.0]\n"
            ),
        );
        let outcome = go(&rate, 0.5);
        let r_d0 = rate.controller.gains().R_d;
        for t in [0.0, 0.25, 0.5] {
            let expected = so3::exp(&(w * t)) * r_d0;
            let row = row_at(&outcome.record, t);
            assert!((rd(&outcome.record, row) - expected).amax() < 1e-12, "{name}: t = {t}");
        }
    }
}

/// A torque pulse on both robots: recorded while it acts, zero before and after; the power
/// balance (with the pulse's power) holds as well as without it; the attitude is pushed away
/// and comes back.
#[test]
fn a_torque_pulse_is_recorded_and_recovered_from() {
    for (name, short) in ROBOTS {
        let pulse = "[[disturbance]]\nstart = 0.1\nduration = 0.05\ntorque = [0.0, 0.0, 0.02]\n";
        let quiet = go(&load(name, short), 1.0);
        let pushed = go(&load(name, &format!("{short}{pulse}")), 1.0);
        assert!(pushed.fault.is_none(), "{name}: {:?}", pushed.fault);
        let (t, tz) = (column(&pushed.record, "t"), column(&pushed.record, "Td_z"));
        for (t, tz) in t.iter().zip(&tz) {
            // Rows at the edges themselves are on either side, by the clock's rounding.
            if (t - 0.1).abs() < 1e-9 || (t - 0.15).abs() < 1e-9 {
                continue;
            }
            let on = (0.1..0.15).contains(t);
            assert_eq!(*tz, if on { 0.02 } else { 0.0 }, "{name}: t = {t}");
        }
        let power = column(&pushed.record, "P_dist");
        assert!(power.iter().any(|p| p.abs() > 1e-5), "{name}: the pulse does no work");
        // Away from the pulse's edges the balance residual is the integrator's, as without
        // the pulse. At an edge the trapezoid of the rates straddles the jump of P_dist, so
        // the residual of that step is about |P_dist| / 2: a property of the check.
        let quiet_max = quiet.record.stats().max_power_residual.max(1e-9);
        let p_max = power.iter().fold(0.0_f64, |m, p| m.max(p.abs()));
        let residual = column(&pushed.record, "power_residual");
        for (t, r) in t.iter().zip(&residual) {
            let edge = (t - 0.1).abs() < 0.015 || (t - 0.15).abs() < 0.015;
            let bound = 10.0 * quiet_max + if edge { 0.55 * p_max } else { 0.0 };
            assert!(*r < bound, "{name}: t = {t}: power residual {r:e} (bound {bound:e})");
        }
        let (eq, ep) =
            (column(&quiet.record, "attitude_error"), column(&pushed.record, "attitude_error"));
        let push = ep.iter().zip(&eq).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let end = (ep.last().unwrap() - eq.last().unwrap()).abs();
        assert!(push > 1e-3, "{name}: the pulse moved the attitude by {push:e}");
        assert!(end < push, "{name}: no recovery ({end:e} at the end, {push:e} at most)");
    }
}

/// Every new field's bad values: one line naming the file, the field and the reason.
#[test]
fn bad_values_of_the_new_fields_are_refused_naming_the_field() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "[control.gravity_compensation]\nobject_mass = -0.1\n",
            "control.gravity_compensation.object_mass",
            "≥ 0",
        ),
        (
            "[control.gravity_compensation]\nobject_mass = 1e9\n",
            "control.gravity_compensation.object_mass",
            "out of range",
        ),
        ("[control.gravity_compensation]\nmass = 0.1\n", "control", "unknown field"),
        ("[sensor]\nrate = 0.0\n", "sensor.rate", "> 0"),
        ("[sensor]\nrate = 60.0\nlatency = -0.01\n", "sensor.latency", "≥ 0"),
        ("[sensor]\nrate = 60.0\nlatency = 1e3\n", "sensor.latency", "out of range"),
        ("[sensor]\nrate = 1e6\n", "sensor.rate", "out of range"),
        ("[sensor]\nrate = 1e4\nlatency = 100.0\n", "sensor.rate", "samples in flight"),
        ("[sensor]\nrate = 60.0\nnoise = -1.0\n", "sensor.noise", "≥ 0"),
        ("[sensor]\nrate = 60.0\nseed = -1\n", "sensor", "seed"),
        ("[[disturbance]]\nstart = 0.1\nduration = 0.0\n", "disturbance[0].duration", "> 0"),
        ("[[disturbance]]\nstart = -1.0\nduration = 0.1\n", "disturbance[0].start", "≥ 0"),
        ("[[disturbance]]\nstart = 0.1\nduration = 0.1\ntorque = [0.0, 1.0]\n", "disturbance", "3"),
        (
            "[[disturbance]]\nstart = 0.1\nduration = 0.1\nforce = [0.0, 0.0, 1e11]\n",
            "disturbance[0].force[2]",
            "out of range",
        ),
        (
            "[control.trajectory]\nkind = \"waypoints\"\nwaypoints = []\n",
            "control.trajectory.waypoints",
            "empty",
        ),
        (
            "[control.trajectory]\nkind = \"waypoints\"\nwaypoints = [{ t = 0.0, attitude = { axis_angle = [0.0, 0.0, 0.1] } }]\n",
            "control.trajectory.waypoints[0].t",
            "after the previous",
        ),
        (
            "[control.trajectory]\nkind = \"waypoints\"\nwaypoints = [{ t = 1.0, attitude = { axis_angle = [0.0, 0.0, 0.1] } }, { t = 2.0, attitude = { axis_angle = [0.0, 0.0, 3.2415926535] } }]\n",
            "control.trajectory.waypoints[1].attitude",
            "below pi",
        ),
        (
            "[control.trajectory]\nkind = \"waypoints\"\nwaypoints = [{ t = 1.0, attitude = { quaternion = [2.0, 0.0, 0.0, 0.0] } }]\n",
            "control.trajectory.waypoints[0].attitude",
            "norm",
        ),
        (
            "[control.trajectory]\nkind = \"rate\"\nangular_velocity = [0.0, 1e11, 0.0]\n",
            "control.trajectory.angular_velocity[1]",
            "out of range",
        ),
        ("[control.trajectory]\nkind = \"spin\"\n", "control", "spin"),
        ("[simulation]\non_slip = \"stop\"\n", "simulation.on_slip", "friction"),
        ("[simulation]\non_slip = \"explode\"\n", "simulation", "explode"),
    ];
    for (patch, field, reason) in cases {
        let e = patched("paper_converging.toml", patch)
            .err()
            .unwrap_or_else(|| panic!("accepted: {patch}"));
        let msg = e.to_string();
        assert_eq!(msg.lines().count(), 1, "{msg}");
        assert!(msg.contains("paper_converging.toml"), "{msg}");
        assert!(msg.contains(field), "{patch}: '{field}' not in {msg}");
        assert!(msg.contains(reason), "{patch}: '{reason}' not in {msg}");
    }
    // Friction on some fingers only, and a negative coefficient.
    let mut t = table("paper_converging.toml");
    let fingers = t["fingers"].as_array_mut().unwrap();
    fingers[1].as_table_mut().unwrap().insert("friction".into(), toml::Value::Float(0.5));
    let msg =
        Scenario::from_table(t.clone(), &path("paper_converging.toml")).unwrap_err().to_string();
    assert!(msg.contains("fingers[0].friction") && msg.contains("every finger"), "{msg}");
    for f in t["fingers"].as_array_mut().unwrap() {
        f.as_table_mut().unwrap().insert("friction".into(), toml::Value::Float(-0.5));
    }
    let msg = Scenario::from_table(t, &path("paper_converging.toml")).unwrap_err().to_string();
    assert!(msg.contains("fingers[0].friction") && msg.contains("≥ 0"), "{msg}");
}
