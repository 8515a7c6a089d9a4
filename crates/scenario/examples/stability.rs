//! Local stability of the paper's grasp (`scenarios/paper_converging.toml`) by linearization:
//! the converged run's end refined to an equilibrium, the spectrum at (K_o = 0.024, 10x
//! damping) and at Table II (K_o = 0.24, 1x damping), the zero modes and what they are, and
//! the critical gain K_o* at damping scales 1 and 10.
//!
//! `cargo run --release -p softgrasp-scenario --example stability`

use std::ops::ControlFlow;

use nalgebra::DMatrix;
use softgrasp_control::{PaperController, PaperGains, Terms};
use softgrasp_scenario::{Scenario, settle};
use softgrasp_sim::{
    Equilibrium, EquilibriumSettings, Integration, ModeKind, SimError, Simulator, Stability,
    StabilitySettings, State, System, Workspace, critical_gain, evaluate, stability,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper_converging.toml");
    let scenario = Scenario::load(path)?;
    let settled = settle(&scenario, &|| false)?;
    let (system, controller) = (scenario.system.clone(), scenario.controller.clone());
    let mut sim = Simulator::new(
        system.clone(),
        controller.clone(),
        scenario.integration,
        settled.state,
        0.0,
    )?;
    let duration = std::env::var("STABILITY_DURATION").ok().and_then(|s| s.parse().ok());
    let duration = duration.unwrap_or(scenario.duration);
    sim.run_until(duration, |_| ControlFlow::Continue(()))?;
    let end = sim.state().clone();
    let r_d = controller.gains().R_d;
    println!(
        "run: {duration} s of attitude control, |v|inf = {:.3e}, |v_dot|2 = {:.3e}, attitude error {:.3e} rad",
        end.v.amax(),
        sim.workspace().accel.norm(),
        softgrasp_spatial::so3::log(&(end.R_WO * r_d.transpose())).norm()
    );

    let gains = controller.gains().clone();
    let scenario_damping = gains.joint_damping.clone();
    let table_ii = PaperGains::TABLE_II_JOINT_DAMPING;
    // The scenario's damping is ten times Table II's.
    for (c, t) in scenario_damping.iter().zip(table_ii) {
        assert!((c - 10.0 * t).abs() < 1e-12);
    }
    let build_controller = |k_o: f64, damping_scale: f64| {
        let mut g = gains.clone();
        g.attitude_gain = k_o;
        g.joint_damping = table_ii.iter().map(|c| c * damping_scale).collect();
        PaperController::new(g, Terms::ALL).map_err(SimError::Control)
    };

    let settings = StabilitySettings::default();
    for hold in [false, true] {
        let eq_settings = EquilibriumSettings { hold_attitude: hold, ..settings.equilibrium };
        let mut c = controller.clone();
        match softgrasp_sim::find_equilibrium(&system, &mut c, &end, 0.0, &eq_settings) {
            Ok(eq) => describe_equilibrium(&system, &mut c, &eq, &end, hold),
            Err(e) => println!("\nequilibrium (hold_attitude = {hold}): {e}"),
        }
    }

    for (k_o, scale, label) in [
        (0.024, 10.0, "K_o = 0.024, 10x damping"),
        (0.24, 1.0, "K_o = 0.24, 1x damping (Table II)"),
    ] {
        for hold in [false, true] {
            let mut c = build_controller(k_o, scale)?;
            let s = StabilitySettings {
                equilibrium: EquilibriumSettings { hold_attitude: hold, ..settings.equilibrium },
                ..settings
            };
            match stability(&system, &mut c, &end, 0.0, &s) {
                Ok(st) => summarize(&format!("{label}, hold_attitude = {hold}"), &st),
                Err(e) => println!("\n{label}, hold_attitude = {hold}: {e}"),
            }
        }
    }

    // The settled start run at K_o = 0.024 with Table II's damping (predicted unstable).
    {
        let c = build_controller(0.024, 1.0)?;
        let start = settle(&scenario, &|| false)?.state;
        let mut sim = Simulator::new(system.clone(), c, scenario.integration, start, 0.0)?;
        print!("\nrun from the settled start at K_o = 0.024, 1x damping: attitude error");
        for k in 1..=12 {
            match sim.run_until(5.0 * k as f64, |_| ControlFlow::Continue(())) {
                Ok(_) => print!(
                    " {:.0}s:{:.2e}",
                    sim.t(),
                    softgrasp_spatial::so3::log(&(sim.state().R_WO * r_d.transpose())).norm()
                ),
                Err(e) => {
                    print!(" -- {e}");
                    break;
                }
            }
        }
        println!();
    }

    // The rightmost dynamic mode, simulated from a small perturbation along it.
    for (k_o, scale, duration) in [(0.024, 10.0, 20.0), (0.24, 1.0, 1.5), (0.024, 1.0, 10.0)] {
        let mut c = build_controller(k_o, scale)?;
        let st = stability(&system, &mut c, &end, 0.0, &settings)?;
        check_mode(
            &system,
            &c,
            &st,
            scenario.integration,
            duration,
            &format!("K_o = {k_o}, damping x{scale}"),
        )?;
    }

    // Spectral abscissa over K_o at both damping scales, then the bisection.
    for scale in [1.0, 10.0] {
        println!("\nspectral abscissa vs K_o at damping x{scale}:");
        for k_o in [0.001, 0.003, 0.01, 0.024, 0.03, 0.05, 0.1, 0.24, 0.5] {
            let mut c = build_controller(k_o, scale)?;
            match stability(&system, &mut c, &end, 0.0, &settings) {
                Ok(st) => println!(
                    "  K_o = {k_o:<6}: abscissa {:+.5e}, zero modes {}, attitude error {:.2e} rad, Newton {} it",
                    st.spectrum.spectral_abscissa(),
                    st.spectrum.count(ModeKind::Zero),
                    st.equilibrium.attitude_error.unwrap_or(f64::NAN),
                    st.equilibrium.iterations,
                ),
                Err(e) => println!("  K_o = {k_o:<6}: {e}"),
            }
        }
        let build = |k: f64| Ok((system.clone(), build_controller(k, scale)?, end.clone()));
        match critical_gain(build, (0.001, 0.5), 1e-4, &settings) {
            Ok(k) => {
                println!(
                    "  K_o* (damping x{scale}) = {:.6} (bracket {:.6}..{:.6}, abscissa {:+.3e} / {:+.3e}, {} analyses)",
                    k.gain, k.bracket.0, k.bracket.1, k.abscissa.0, k.abscissa.1, k.evaluations
                );
                let mut c = build_controller(k.bracket.1, scale)?;
                let st = stability(&system, &mut c, &end, 0.0, &settings)?;
                let l = st.spectrum.of_kind(ModeKind::Dynamic).next().expect("a dynamic mode");
                println!(
                    "  crossing eigenvalue at K_o*: {:+.3e}{:+.5e}i ({:.4} Hz)",
                    l.re,
                    l.im,
                    l.im.abs() / (2.0 * std::f64::consts::PI)
                );
            }
            Err(e) => println!("  K_o* (damping x{scale}): {e}"),
        }
    }
    Ok(())
}

fn summarize(label: &str, st: &Stability) {
    let (eq, lin, sp) = (&st.equilibrium, &st.linearization, &st.spectrum);
    println!("\n{label}:");
    println!(
        "  equilibrium: |v_dot| {:.2e} -> {:.2e} in {} Newton steps, attitude error {:.3e} rad, family dimension {}",
        eq.initial_residual,
        eq.residual,
        eq.iterations,
        eq.attitude_error.unwrap_or(f64::NAN),
        eq.family_dimension
    );
    println!(
        "  linearization: dim {}, step {:e}, discrepancy h vs h/2 {:.2e}, invariance residual {:.2e}",
        lin.dim(),
        lin.step,
        lin.discrepancy.unwrap_or(f64::NAN),
        lin.invariance_residual()
    );
    let (z, d) = sp.zero_gap();
    println!(
        "  spectrum: {} zero + {} Baumgarte + {} dynamic = {}; scale {:.3e}, zero gap {:.2e} .. {:.2e}, Baumgarte |lambda + alpha| <= {:.1e}, restriction mismatch {:.1e}",
        sp.count(ModeKind::Zero),
        sp.count(ModeKind::Baumgarte),
        sp.count(ModeKind::Dynamic),
        sp.eigenvalues.len(),
        sp.scale,
        z,
        d,
        sp.baumgarte_deviation,
        sp.restriction_mismatch
    );
    println!("  spectral abscissa {:+.6e}", sp.spectral_abscissa());
    let dynamic: Vec<_> = sp.of_kind(ModeKind::Dynamic).collect();
    let show: Vec<String> =
        dynamic.iter().take(8).map(|l| format!("{:+.4e}{:+.4e}i", l.re, l.im)).collect();
    println!("  rightmost dynamic: {}", show.join(", "));
    let show: Vec<String> =
        dynamic.iter().rev().take(3).map(|l| format!("{:+.4e}{:+.4e}i", l.re, l.im)).collect();
    println!("  leftmost dynamic: {}", show.join(", "));
}

/// `dim(span U ∩ span W)` for matrices with independent columns.
fn intersection_dim(u: &DMatrix<f64>, w: &DMatrix<f64>) -> usize {
    let both = DMatrix::from_fn(u.nrows(), u.ncols() + w.ncols(), |i, j| {
        if j < u.ncols() { u[(i, j)] } else { w[(i, j - u.ncols())] }
    });
    let sv = both.svd(false, false).singular_values;
    let rank = sv.iter().filter(|&&s| s > 1e-6 * sv.max()).count();
    u.ncols() + w.ncols() - rank
}

/// An orthonormal basis of the null space of `m`.
fn null_space(m: &DMatrix<f64>) -> DMatrix<f64> {
    let cols = m.ncols();
    let mtm = m.transpose() * m;
    let eig = mtm.symmetric_eigen();
    let max = eig.eigenvalues.amax();
    let keep: Vec<usize> = (0..cols).filter(|&i| eig.eigenvalues[i] <= 1e-12 * max).collect();
    eig.eigenvectors.select_columns(&keep)
}

fn describe_equilibrium(
    system: &System,
    controller: &mut PaperController,
    eq: &Equilibrium,
    start: &State,
    hold: bool,
) {
    let n = system.n_joints();
    let nq = n + 6;
    println!(
        "\nequilibrium (hold_attitude = {hold}): |v_dot| {:.2e} -> {:.2e} in {} Newton steps; attitude error {:.3e} rad; moved {:.2e} (config 2-norm) from the run's end",
        eq.initial_residual,
        eq.residual,
        eq.iterations,
        eq.attitude_error.unwrap_or(f64::NAN),
        (&eq.state.q - &start.q).norm().hypot((eq.state.p_WO - start.p_WO).norm()),
    );
    let sv: Vec<String> = eq.singular_values.iter().map(|s| format!("{s:.2e}")).collect();
    println!("  singular values of dv_dot/d(q, x, theta): {}", sv.join(" "));
    println!("  family dimension {} (2N = {})", eq.family_dimension, 2 * system.n_fingers());
    // Subspaces of the configuration tangent (δq, δx, θ) the family may share.
    let mut ws = Workspace::new(system);
    evaluate(system, &mut ws, controller, &eq.state, 0.0).expect("evaluates at the equilibrium");
    let z = &eq.family_tangent;
    let a = &ws.contact.constraint_rows;
    // Rolling-admissible displacements: A δc = 0 (δc read as a velocity, θ as ω).
    let rolling = null_space(a);
    // Robot self-motions: fingertip centres and object fixed.
    let mut j0 = DMatrix::zeros(3 * system.n_fingers() + 6, nq);
    for (i, tip) in ws.fingertips.iter().enumerate() {
        j0.view_mut((3 * i, 0), (3, n)).copy_from(&tip.jacobian_linear);
    }
    for k in 0..6 {
        j0[(3 * system.n_fingers() + k, n + k)] = 1.0;
    }
    let self_motion = null_space(&j0);
    // Object-only displacements (robot fixed).
    let object_only = DMatrix::from_fn(nq, 6, |i, j| if i == n + j { 1.0 } else { 0.0 });
    // Fixed-fingertip displacements: fingertip centres fixed, object free.
    let tips_fixed = null_space(&j0.rows(0, 3 * system.n_fingers()).into_owned());
    let theta_rank = {
        let sv = z.rows(n + 3, 3).into_owned().svd(false, false).singular_values;
        sv.iter().filter(|&&s| s > 1e-6).count()
    };
    println!(
        "  family ∩ rolling-admissible: {}; ∩ robot self-motions: {} (of {}); ∩ object-only: {}; ∩ fingertip centres fixed: {} (of {}); attitude directions spanned: {}",
        intersection_dim(z, &rolling),
        intersection_dim(z, &self_motion),
        self_motion.ncols(),
        intersection_dim(z, &object_only),
        intersection_dim(z, &tips_fixed),
        tips_fixed.ncols(),
        theta_rank
    );
    // The object-only neutral direction, in the object frame.
    let p = z.rows(n, 6).into_owned();
    let pp = &p * p.transpose(); // projector of the family onto object-only coordinates
    let e = pp.symmetric_eigen();
    let k = e.eigenvalues.imax();
    let dir = e.eigenvectors.column(k);
    let dx = nalgebra::Vector3::new(dir[0], dir[1], dir[2]);
    println!(
        "  most object-only family direction (weight {:.3}): dx in the object frame {:.3?}, theta {:.1e}",
        e.eigenvalues[k],
        (eq.state.R_WO.transpose() * dx).as_slice(),
        nalgebra::Vector3::new(dir[3], dir[4], dir[5]).norm()
    );
    let theta_sv = z.rows(n + 3, 3).into_owned().svd(false, false).singular_values;
    println!("  singular values of the family's attitude rows: {:.2e}", theta_sv.transpose());
    // Whole-grasp rigid motions: fingertip centres and object moved together (translation d,
    // or rotation w about the object's centre), plus any self-motion.
    let tips_pinv = j0
        .view((0, 0), (3 * system.n_fingers(), n))
        .into_owned()
        .pseudo_inverse(1e-12)
        .expect("SVD");
    let rigid = |rotation: bool| {
        let mut basis = DMatrix::zeros(nq, 3 + self_motion.ncols());
        for k in 0..3 {
            let mut e = nalgebra::Vector3::zeros();
            e[k] = 1.0;
            let mut tips = nalgebra::DVector::zeros(3 * system.n_fingers());
            for (i, tip) in ws.fingertips.iter().enumerate() {
                let d = if rotation { e.cross(&(tip.p_W - eq.state.p_WO)) } else { e };
                tips.fixed_rows_mut::<3>(3 * i).copy_from(&d);
            }
            let dq = &tips_pinv * tips;
            basis.view_mut((0, k), (n, 1)).copy_from(&dq);
            basis[(n + k + if rotation { 3 } else { 0 }, k)] = 1.0;
        }
        basis.view_mut((0, 3), (nq, self_motion.ncols())).copy_from(&self_motion);
        basis
    };
    println!(
        "  self-motions ∩ rolling-admissible: {}; whole-grasp translations ∩ rolling-admissible: {}",
        intersection_dim(&self_motion, &rolling),
        intersection_dim(&rigid(false), &rolling) - intersection_dim(&self_motion, &rolling),
    );
    println!(
        "  family ∩ (whole-grasp translations + self-motions): {} (of {}); ∩ (whole-grasp rotations + self-motions): {}",
        intersection_dim(z, &rigid(false)),
        3 + self_motion.ncols(),
        intersection_dim(z, &rigid(true)),
    );
    let forces: Vec<String> =
        ws.contact.contacts.iter().map(|c| format!("{:.4}", c.normal_force)).collect();
    println!("  normal forces {} N; lambda {:.3e}", forces.join(", "), ws.lambda.amax());
}

/// Simulates the scenario's integrator from the equilibrium displaced along its rightmost
/// dynamic mode and compares the growth of the mode's amplitude with `Re λ`.
fn check_mode(
    system: &System,
    controller: &PaperController,
    st: &Stability,
    integration: Integration,
    duration: f64,
    label: &str,
) -> Result<(), SimError> {
    let lin = &st.linearization;
    let lambda = st.spectrum.of_kind(ModeKind::Dynamic).next().expect("a dynamic mode");
    let mode = lin.mode(lambda)?;
    // A displacement of 1e-7 in its largest coordinate (1e-9 if it grows).
    let eps = if lambda.re > 0.0 { 1e-9 } else { 1e-7 };
    let mut start = lin.perturbed(&mode.perturbation(eps));
    // On the constraint manifold: v projected onto null(A) at the displaced configuration.
    let mut ws = Workspace::new(system);
    let mut c = controller.clone();
    evaluate(system, &mut ws, &mut c, &start, 0.0)?;
    let a = ws.contact.constraint_rows.clone();
    let y = (&a * a.transpose()).cholesky().expect("A has full rank").solve(&(&a * &start.v));
    start.v -= a.transpose() * y;
    let a0 = mode.amplitude(&lin.coordinates(&start)).norm();
    let mut sim = Simulator::new(system.clone(), controller.clone(), integration, start, 0.0)?;
    sim.run_until(duration, |_| ControlFlow::Continue(()))?;
    let a1 = mode.amplitude(&lin.coordinates(sim.state())).norm();
    let measured = (a1 / a0).ln() / sim.t();
    println!(
        "\nmode check ({label}): lambda = {:+.5e}{:+.5e}i; |amplitude| {a0:.3e} -> {a1:.3e} over {:.1} s: rate {measured:+.5e} vs Re lambda {:+.5e} (relative difference {:.1e})",
        lambda.re,
        lambda.im,
        sim.t(),
        lambda.re,
        (measured - lambda.re).abs() / lambda.re.abs()
    );
    Ok(())
}
