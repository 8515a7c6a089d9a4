//! Eq. (25) done exactly (docs/model.md §5.1, §9.4, §10 a) over random systems: 2-4 fingers on
//! three robots (the scaling hands `hand_2`..`hand_4`, the four-finger hand, the paper's
//! hand-arm), with random grasping force, contact stiffness, fingertip radii, twist viscosity,
//! joint damping, drift gain `α`, attitude gain and desired attitude (random axis, angle up to
//! 90°), gravity on or off. Each system is built from a project scenario file with those fields
//! changed, so its initial grasp is solved and checked by the scenario crate.
//!
//! - the power balance `dE/dt = -(q̇ᵀCq̇ + Σ b_i s_i² + Σ ξ_i Δṙ_i² + D) - λᵀ(A v) + P_dist`
//!   against a five-point difference of `E` along the computed motion, on and off the manifold
//!   `A v = 0`, and the drift correction's part `-(λ - λ₀)ᵀ(A v)` of it negative (it only
//!   removes energy); with, at random, gravity compensation (its potential in `E`), a
//!   disturbance wrench (`P_dist`) and a moving `R_d(t)` (its tracking power in `D`);
//! - with `K_o = 0`, `E` does not rise over any RK4 step of a kicked run, and ends below `E(0)`.

use nalgebra::Vector3;
use softgrasp_control::{AttitudeTrajectory, PaperController};
use softgrasp_scenario::Scenario;
use softgrasp_sim::{
    Diagnostics, Disturbance, Integration, Simulator, State, System, Workspace, compute_energy,
    diagnostics,
};
use softgrasp_spatial::so3;
use softgrasp_testkit::{Rng, five_point_derivative, project_admissible};
use std::ops::ControlFlow;
use std::path::PathBuf;

/// The base scenarios (2, 3, 4, 4 and 3 fingers).
const BASES: [&str; 5] = [
    "scaling/hand_2.toml",
    "scaling/hand_3.toml",
    "scaling/hand_4.toml",
    "four_finger_box.toml",
    "paper_balanced.toml",
];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)
}

fn float(x: f64) -> toml::Value {
    toml::Value::Float(x)
}

/// `x` log-uniform in `[lo, hi)`.
fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * rng.unit()).exp()
}

/// A rotation vector with a uniformly random axis and an angle uniform in `[0, π/2]`.
fn random_turn(rng: &mut Rng) -> Vector3<f64> {
    let axis = loop {
        let a = rng.vec3(1.0);
        let n = a.norm();
        if (0.1..=1.0).contains(&n) {
            break a / n;
        }
    };
    axis * rng.range(0.0, std::f64::consts::FRAC_PI_2)
}

/// One drawn system: its base file and the scenario.
struct Drawn {
    what: String,
    scenario: Scenario,
}

/// A random scenario from `BASES[base]`: `f_d` ×[0.5, 1.5], every stiffness ×[0.5, 2]
/// (log-uniform) with the depth that keeps each finger's share of `f_d`, every radius
/// ×[0.8, 1.25], twist viscosities in [1e-4, 1e-2], the joint damping ×[0.3, 3], `α` in
/// [2, 50]/s, `K_o` given or in [0.002, 0.5], `R_d` within 90° of the start, gravity on or off.
/// `None` if the scenario crate refuses it (an initial grasp out of reach).
fn random_scenario(rng: &mut Rng, base: usize, k_o: Option<f64>, gravity: bool) -> Option<Drawn> {
    let file = path(BASES[base]);
    let mut t: toml::Table = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let f_scale = rng.range(0.5, 1.5);
    let k_o = k_o.unwrap_or_else(|| log_uniform(rng, 0.002, 0.5));
    let turn = random_turn(rng);
    let damping = log_uniform(rng, 0.3, 3.0);
    let alpha = log_uniform(rng, 2.0, 50.0);
    let g = if gravity { -9.81 } else { 0.0 };
    let gravity_vector = toml::Value::Array(vec![float(0.0), float(0.0), float(g)]);
    t["robot"].as_table_mut().unwrap().insert("gravity".into(), gravity_vector);
    if let Some(initial) = t.get_mut("initial").and_then(toml::Value::as_table_mut) {
        initial.remove("settle");
    }
    t["simulation"].as_table_mut().unwrap().insert("baumgarte".into(), float(alpha));
    let control = t["control"].as_table_mut().unwrap();
    let f_d = control["desired_force"].as_float().unwrap() * f_scale;
    control.insert("desired_force".into(), float(f_d));
    control.insert("attitude_gain".into(), float(k_o));
    let mut r_d = toml::Table::new();
    r_d.insert("axis_angle".into(), toml::Value::Array(turn.iter().map(|x| float(*x)).collect()));
    control.insert("desired_attitude".into(), toml::Value::Table(r_d));
    for c in control["joint_damping"].as_array_mut().unwrap() {
        *c = float(c.as_float().unwrap() * damping);
    }
    for finger in t["fingers"].as_array_mut().unwrap() {
        let f = finger.as_table_mut().unwrap();
        let k_scale = log_uniform(rng, 0.5, 2.0);
        let get = |f: &toml::Table, key: &str| f[key].as_float().unwrap();
        let (k, depth, radius) = (get(f, "stiffness"), get(f, "depth"), get(f, "radius"));
        f.insert("stiffness".into(), float(k * k_scale));
        f.insert("depth".into(), float(depth * (f_scale / k_scale).sqrt()));
        f.insert("radius".into(), float(radius * rng.range(0.8, 1.25)));
        f.insert("twist_viscosity".into(), float(log_uniform(rng, 1e-4, 1e-2)));
    }
    let scenario = Scenario::from_table(t, &file).ok()?;
    let what = format!(
        "{} ({} fingers): f_d {f_d:.3}, K_o {k_o:.4}, R_d {:.3} rad, C x{damping:.3}, α {alpha:.2}, \
         gravity {gravity}",
        BASES[base],
        scenario.system.n_fingers(),
        turn.norm()
    );
    Some(Drawn { what, scenario })
}

/// A random system, retried until the scenario crate accepts one.
fn draw(rng: &mut Rng, k_o: Option<f64>, gravity: bool) -> Drawn {
    let base = rng.below(BASES.len());
    (0..20)
        .find_map(|_| random_scenario(rng, base, k_o, gravity))
        .unwrap_or_else(|| panic!("{}: no admissible draw in 20 tries", BASES[base]))
}

/// A random state near the initial grasp (joints ±1e-3 rad, object ±1e-3 m, ±1e-2 rad) with
/// velocities of size `speed` projected onto `A v = 0`, inside the contact model's validity.
fn admissible_state(rng: &mut Rng, s: &Scenario, speed: f64) -> State {
    let (system, mut c) = (&s.system, s.controller.clone());
    let mut ws = Workspace::new(system);
    let eval = |ws: &mut Workspace, c: &mut PaperController, x: &State| {
        softgrasp_sim::evaluate(system, ws, c, x, 0.0).is_ok()
    };
    for _ in 0..50 {
        let q = &s.initial.q + rng.dvec(system.n_joints(), 1e-3);
        let p = s.initial.p_WO + rng.vec3(1e-3);
        let mut x = State::at_rest(q, p, so3::exp(&rng.vec3(1e-2)) * s.initial.R_WO);
        if !eval(&mut ws, &mut c, &x) {
            continue;
        }
        x.v = project_admissible(&ws.contact.constraint_rows, &rng.dvec(x.v.len(), speed));
        if eval(&mut ws, &mut c, &x) {
            return x;
        }
    }
    panic!("no admissible state in 50 draws");
}

/// The power balance at `state`: `dE/dt` by the five-point difference of `E` along RK4 steps of
/// `±h`, `±2h`; the predicted rate with the constraint forces' power `-λᵀ(A v)`; the size of
/// the balance's terms (dissipation + `|D|` + `|λᵀ(A v)|`); and `λᵀ(A v)`.
struct Balance {
    fd: f64,
    predicted: f64,
    scale: f64,
    constraint_power: f64,
    av: f64,
    /// `q̇ᵀ u_g`, `P_dist` and the tracking power `N K_o ω_dᵀ B`.
    compensation_power: f64,
    disturbance_power: f64,
    tracking_power: f64,
}

fn balance(system: &System, controller: &PaperController, state: &State) -> Balance {
    let energy_after = |h: f64| {
        let step = Integration::Rk4 { step: h.abs() };
        let mut sim =
            Simulator::new(system.clone(), controller.clone(), step, state.clone(), 0.0).unwrap();
        sim.run_until(h, |_| ControlFlow::Continue(())).unwrap();
        let mut d = Diagnostics::new(system, controller);
        compute_energy(system, sim.workspace(), sim.controller(), sim.state(), sim.t(), &mut d);
        d.energy
    };
    let fd = five_point_derivative(energy_after, FD_STEP);
    let (mut ws, mut c) = (Workspace::new(system), controller.clone());
    let mut d = Diagnostics::new(system, controller);
    diagnostics(system, &mut ws, &mut c, state, 0.0, &mut d).unwrap();
    let constraint_power = ws.lambda.dot(&ws.constraint_velocity);
    let n = system.n_joints();
    let (r_d, omega_d) = c.desired(0.0);
    let b = -so3::attitude_error(&state.R_WO, &r_d);
    let tracking_power = system.n_fingers() as f64 * c.gains().attitude_gain * omega_d.dot(&b);
    Balance {
        fd,
        predicted: d.energy_rate - constraint_power,
        scale: d.control_dissipation
            + d.twist_power
            + d.normal_damping_power
            + d.control_other_power.abs()
            + d.disturbance_power.abs()
            + constraint_power.abs(),
        constraint_power,
        av: d.constraint_residual,
        compensation_power: state.v.rows(0, n).dot(&ws.compensation),
        disturbance_power: d.disturbance_power,
        tracking_power,
    }
}

/// Beyond the paper, each at random (from its own stream, so the drawn systems stay those of the
/// paper's terms alone): gravity compensation with the object mass off by up to ±50% (with
/// gravity on), a constant disturbance wrench acting across `t = 0`, and `R_d(t)` turning at a
/// constant rate or through a waypoint. Returns what was added, for messages.
fn add_extras(rng: &mut Rng, s: &mut Scenario) -> String {
    let mut what = String::new();
    if s.system.gravity().norm() > 0.0 && rng.unit() < 0.7 {
        let m = s.system.contact().object().mass() * rng.range(0.5, 1.5);
        s.system = s.system.clone().with_gravity_compensation(m).unwrap();
        what += &format!(", compensation m̂ {m:.4}");
    }
    if rng.unit() < 0.5 {
        let (force_W, torque_W) = (rng.vec3(2.0), rng.vec3(0.05));
        let pulse = Disturbance { start: -1.0, duration: 2.0, force_W, torque_W };
        s.system = s.system.clone().with_disturbances(vec![pulse]).unwrap();
        what += ", disturbance";
    }
    let trajectory = match rng.below(3) {
        0 => AttitudeTrajectory::Constant,
        1 => AttitudeTrajectory::Rate(rng.vec3(0.5)),
        _ => {
            let r_d = s.controller.gains().R_d;
            AttitudeTrajectory::Waypoints(vec![(
                rng.range(0.5, 2.0),
                so3::exp(&rng.vec3(0.5)) * r_d,
            )])
        }
    };
    if trajectory != AttitudeTrajectory::Constant {
        what += ", moving R_d";
    }
    s.controller = s.controller.clone().with_trajectory(trajectory).unwrap();
    what
}

impl Balance {
    fn residual(&self) -> f64 {
        (self.fd - self.predicted).abs() / self.scale
    }
}

/// Step of the five-point difference (as in crates/sim/tests/it/closed_loop.rs): its truncation
/// error `h⁴ E⁽⁵⁾/30` is ~1e-10 of the rate for contact vibrations up to ~100 Hz, and the
/// round-off of `E` (~1e-15 J per joule) divided by `12 h` is ~1e-11 W.
const FD_STEP: f64 = 1e-5;

/// Relative tolerance of the balance: the fixed-system tests measure ~2.4e-7 with this stencil
/// (the RK4 steps' own error, `O(h⁴)` per unit time, enters `E(±h)` at ~1e-20 J and does not
/// matter); 1e-6 leaves a factor of a few for the stiffer and softer contacts drawn here, and is
/// still far below any term of the balance (each of which is checked to matter below).
const BALANCE_TOLERANCE: f64 = 1e-6;

/// Cases of the power-balance test (each: one system, one state on the manifold and the same
/// state off it).
const BALANCE_CASES: u64 = 64;

/// Over random systems and random admissible states, the exact balance holds on the manifold
/// (`A v = 0` to round-off) and off it (velocities off by ~1e-2, where the constraint forces' power
/// `-λᵀ(A v)` is large); off it, the drift correction's share of that power,
/// `-(λ - λ₀)ᵀ(A v)` with `λ₀` the multipliers at `α = 0`, is negative.
#[test]
fn power_balance_over_random_systems() {
    let mut worst = (0.0_f64, 0.0_f64);
    let mut fingers = [0usize; 5];
    // Cases where -λᵀ(A v), and its drift-correction part, are large enough to be tested.
    let mut significant = (0usize, 0usize);
    // Cases where q̇ᵀu_g, P_dist and the tracking power are large enough to be tested.
    let mut extras = [0usize; 3];
    for case in 0..BALANCE_CASES {
        let mut rng = Rng::new(0xE25 + case);
        let gravity = rng.unit() < 0.5;
        let Drawn { what, scenario: mut s } = draw(&mut rng, None, gravity);
        let what = what + &add_extras(&mut Rng::new(0xBE + case), &mut s);
        fingers[s.system.n_fingers()] += 1;
        let on = admissible_state(&mut rng, &s, 0.3);
        let b = balance(&s.system, &s.controller, &on);
        assert!(b.av < 1e-12, "{what}: |A v| = {:e} after the projection", b.av);
        assert!(
            b.residual() < BALANCE_TOLERANCE,
            "{what}: on the manifold, dE/dt fd {:e} vs {:e} (rel {:e})",
            b.fd,
            b.predicted,
            b.residual()
        );
        worst.0 = worst.0.max(b.residual());

        // Off the manifold: the constraint forces work, and the balance still closes.
        let mut off = on.clone();
        off.v += rng.dvec(off.v.len(), 1e-2);
        let b = balance(&s.system, &s.controller, &off);
        assert!(
            b.residual() < BALANCE_TOLERANCE,
            "{what}: off the manifold (|A v| {:e}), dE/dt fd {:e} vs {:e} (rel {:e})",
            b.av,
            b.fd,
            b.predicted,
            b.residual()
        );
        // Where the constraint forces' power is 100 times the tolerance, leaving it out fails.
        let matters = |p: f64, b: &Balance| p.abs() > 100.0 * BALANCE_TOLERANCE * b.scale;
        significant.0 += usize::from(matters(b.constraint_power, &b));
        // Likewise each input beyond the paper: a balance without it would fail.
        for (k, p) in
            [b.compensation_power, b.disturbance_power, b.tracking_power].iter().enumerate()
        {
            extras[k] += usize::from(matters(*p, &b));
        }
        worst.1 = worst.1.max(b.residual());
        // The same state without drift correction: the difference of the two rates is the
        // correction's power, -(λ - λ₀)ᵀ(A v) = -α (A v)ᵀ G⁻¹ (A v) < 0 (docs/model.md §9.4).
        let free = s.system.clone().with_baumgarte(0.0).unwrap();
        let b0 = balance(&free, &s.controller, &off);
        assert!(b0.residual() < BALANCE_TOLERANCE, "{what}: α = 0, rel {:e}", b0.residual());
        let correction = b0.constraint_power - b.constraint_power;
        assert!(
            correction < 0.0,
            "{what}: the drift correction's power {correction:e} is not negative"
        );
        significant.1 += usize::from(matters(correction, &b));
        let by_fd = b.fd - b0.fd;
        assert!(
            (by_fd - correction).abs() < BALANCE_TOLERANCE * (b.scale + b0.scale),
            "{what}: drift correction power by fd {by_fd:e} vs {correction:e}"
        );
    }
    println!(
        "power balance: {BALANCE_CASES} systems ({} with 2, {} with 3, {} with 4 fingers); worst \
         relative residual {:.2e} on the manifold, {:.2e} off it; -λᵀ(A v) above 100 times the \
         tolerance in {} cases, its drift-correction part in {}; q̇ᵀu_g, P_dist and the tracking \
         power in {:?}",
        fingers[2], fingers[3], fingers[4], worst.0, worst.1, significant.0, significant.1, extras
    );
    assert!(extras.iter().all(|&k| k >= 8), "inputs beyond the paper tested in {extras:?} cases");
    let most = (BALANCE_CASES as usize * 3).div_ceil(4);
    assert!(significant.0 >= most && significant.1 >= most, "{significant:?} of {BALANCE_CASES}");
    assert!(fingers[2] > 0 && fingers[3] > 0 && fingers[4] > 0, "{fingers:?}");
}

/// Cases of the `K_o = 0` runs, and their length.
const DECAY_CASES: u64 = 24;
const DECAY_DURATION: f64 = 0.6;

/// Largest rise of `E` allowed over one RK4 step, relative to `E(0)`. With `K_o = 0` (`D = 0`)
/// the exact balance gives `dE/dt = -(dissipation) - λᵀ(A v) ≤ 0` on the manifold; what the
/// computed `E` may do besides is the RK4 local error (`O(h⁵)`) and the round-off of `E`
/// (~1e-16 relative).
const RISE_TOLERANCE: f64 = 1e-12;

/// With `K_o = 0`, a kicked grasp (admissible random velocities) of a random system loses energy
/// over every step and ends below `E(0)`.
#[test]
fn energy_never_rises_with_zero_attitude_gain() {
    let mut worst_rise = f64::NEG_INFINITY;
    let mut fingers = [0usize; 5];
    let mut complete = 0;
    for case in 0..DECAY_CASES {
        let mut rng = Rng::new(0xD0 + case);
        let gravity = rng.unit() < 0.5;
        let Drawn { what, scenario: s } = draw(&mut rng, Some(0.0), gravity);
        fingers[s.system.n_fingers()] += 1;
        let start = admissible_state(&mut rng, &s, 0.2);
        let mut sim =
            Simulator::new(s.system.clone(), s.controller.clone(), s.integration, start, 0.0)
                .unwrap();
        let mut d = Diagnostics::new(&s.system, &s.controller);
        let mut energy = |sim: &Simulator<PaperController>| {
            compute_energy(
                sim.system(),
                sim.workspace(),
                sim.controller(),
                sim.state(),
                sim.t(),
                &mut d,
            );
            d.energy
        };
        sim.evaluate().unwrap();
        let e0 = energy(&sim);
        let (mut last, mut rise) = (e0, f64::NEG_INFINITY);
        let run = sim.run_until(DECAY_DURATION, |sim| {
            let e = energy(sim);
            rise = rise.max(e - last);
            last = e;
            ControlFlow::Continue(())
        });
        // A fault event (a contact leaving the model, e.g. the object sliding off a face under
        // gravity) ends the trajectory; E is checked up to it.
        match run {
            Ok(reached) => {
                assert!(reached);
                complete += 1;
            }
            Err(e) => println!("{what}: {e}"),
        }
        let rise = rise / e0;
        assert!(rise <= RISE_TOLERANCE, "{what}: E rose by {rise:e} of E(0) in one step");
        assert!(last < e0, "{what}: E {e0:e} -> {last:e}");
        worst_rise = worst_rise.max(rise);
    }
    println!(
        "K_o = 0: {DECAY_CASES} runs of {DECAY_DURATION} s ({} with 2, {} with 3, {} with 4 \
         fingers, {complete} without a fault event); largest change of E over one step \
         {worst_rise:.2e} of E(0)",
        fingers[2], fingers[3], fingers[4]
    );
    assert!(4 * complete >= 3 * DECAY_CASES, "{complete} of {DECAY_CASES} runs complete");
    assert!(fingers[2] > 0 && fingers[3] > 0 && fingers[4] > 0, "{fingers:?}");
}

/// At the sweep level: on a small map of `hand_3` (K_o × damping scale, 3 s runs, converged
/// below 0.06 rad), every cell the sweep calls converged ends with `E(t_end) < E(0)` (the check
/// `cargo xtask reproduce` makes on the paper's map).
#[test]
fn converged_sweep_cells_lose_energy() {
    use softgrasp_scenario::{
        ClassifySpec, Outcome, ParameterMode, ParameterSpec, Sweep, SweepFile,
    };
    let parameter = |field: &str, mode, values: &[f64]| ParameterSpec {
        values: Some(values.to_vec()),
        ..ParameterSpec::of(field, mode)
    };
    let file = SweepFile {
        base: path("scaling/hand_3.toml"),
        duration: Some(SWEEP_DURATION),
        parameters: vec![
            parameter("control.attitude_gain", ParameterMode::Set, &[0.1, 0.2, 0.4]),
            parameter("control.joint_damping", ParameterMode::Scale, &[1.0, 3.0]),
        ],
        sample: None,
        classify: ClassifySpec { tolerance: 0.06 },
    };
    let sweep = Sweep::from_spec(file, &path("energy_map.toml")).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let rows = sweep.run_range(0..sweep.runs.len(), 1, &stop, |_| {}).unwrap();
    let mut converged = 0;
    let mut margin = f64::INFINITY;
    for row in &rows {
        println!(
            "{:?}: {:?}, error {:.3e} -> {:.3e}, E {} -> {}",
            row.values,
            row.outcome,
            row.initial_error,
            row.final_error,
            row.initial_energy,
            row.final_energy
        );
        if row.outcome == Outcome::Converged {
            converged += 1;
            let drop = row.initial_energy - row.final_energy;
            assert!(
                drop > 0.0,
                "converged cell {:?}: E {} -> {}",
                row.values,
                row.initial_energy,
                row.final_energy
            );
            margin = margin.min(drop);
        }
    }
    println!(
        "small map: {converged} of {} cells converged, smallest E(0) - E(t_end) {margin:e} J",
        rows.len()
    );
    assert!(converged > 0, "no converged cell: the check checks nothing");
}

/// Simulated seconds per cell of the small map.
const SWEEP_DURATION: f64 = 3.0;
