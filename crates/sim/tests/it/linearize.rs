//! Local stability by linearization at the two-finger grasp (`tests/common`): the equilibrium
//! refinement, the Jacobian against independent differences, the spectrum's bookkeeping
//! (Baumgarte modes at `-α`, zero modes = the family of equilibria, explained direction by
//! direction), the decay (and growth) along a mode at the rate its eigenvalue predicts, and the
//! critical attitude gain.

use crate::common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use softgrasp_sim::*;
use softgrasp_spatial::so3;
use std::ops::ControlFlow;

/// The grasp of the other tests (`f_d = 10 N`, twist viscosity 0.01, link mass 0.05) with
/// attitude gain `k_o` and joint damping `c`, `R_d = I`.
fn grasp(k_o: f64, c: f64) -> Setup {
    setup(10.0, k_o, Matrix3::identity(), c, 0.01, 0.05)
}

fn nominal() -> State {
    State::at_rest(nominal_q(), Vector3::zeros(), Matrix3::identity())
}

fn equilibrium(s: &mut Setup) -> Equilibrium {
    find_equilibrium(&s.system, &mut s.controller, &nominal(), 0.0, &EquilibriumSettings::default())
        .unwrap()
}

/// `f(δ) = (q̇, ẋ, dexp⁻¹_θ ω, v̇)` at `lin.state ⊕ δ`, evaluated here independently of the
/// library's difference code.
fn field(s: &mut Setup, lin: &Linearization, delta: &DVector<f64>) -> DVector<f64> {
    let n = s.system.n_joints();
    let x = lin.perturbed(delta);
    s.evaluate(&x).unwrap();
    let theta = Vector3::new(delta[n + 3], delta[n + 4], delta[n + 5]);
    let mut f = DVector::zeros(lin.dim());
    f.rows_mut(0, n + 3).copy_from(&x.v.rows(0, n + 3));
    f.fixed_rows_mut::<3>(n + 3).copy_from(&dexp_inv(&theta, &x.omega_WO()));
    f.rows_mut(n + 6, n + 6).copy_from(&s.ws.accel);
    f
}

/// `dim(span U ∩ span W)` for matrices of independent columns.
fn intersection_dim(u: &DMatrix<f64>, w: &DMatrix<f64>) -> usize {
    let mut both = DMatrix::zeros(u.nrows(), u.ncols() + w.ncols());
    both.columns_mut(0, u.ncols()).copy_from(u);
    both.columns_mut(u.ncols(), w.ncols()).copy_from(w);
    let sv = both.svd(false, false).singular_values;
    u.ncols() + w.ncols() - sv.iter().filter(|&&x| x > 1e-6 * sv.max()).count()
}

#[test]
fn newton_refines_the_grasp_to_an_equilibrium() {
    let mut s = grasp(0.05, 0.02);
    let eq = equilibrium(&mut s);
    println!(
        "equilibrium: |v_dot| {:e} -> {:e} in {} steps, attitude error {:?}, singular values {:.2e}",
        eq.initial_residual,
        eq.residual,
        eq.iterations,
        eq.attitude_error,
        eq.singular_values.transpose()
    );
    // The nominal pose squeezes 10 N against a grasp force of 7.9 N: far from rest.
    assert!(eq.initial_residual > 100.0);
    assert!(eq.residual <= 1e-9 && eq.iterations <= 10);
    assert!(eq.state.v.iter().all(|&v| v == 0.0));
    assert!(eq.attitude_error.unwrap() < 1e-12);
    s.evaluate(&eq.state).unwrap();
    assert!(s.ws.accel.norm() <= 1e-9);
    // At rest the normal force equals the grasp force A_s |x_d - x_0i| (no tangential force).
    let a_s = s.controller.grasp_gain();
    for (tip, c) in s.ws.fingertips.iter().zip(&s.ws.contact.contacts) {
        let pull = a_s * (tip.p_W.y.abs());
        assert!((c.normal_force - pull).abs() < 1e-9, "{} vs {pull}", c.normal_force);
    }
    // Along the family's tangent the residual grows quadratically (the family curves), across
    // it linearly.
    let nq = s.system.n_generalized();
    let lin = linearize(&s.system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let residual_at = |s: &mut Setup, dir: &DVector<f64>, eps: f64| {
        let mut delta = DVector::zeros(2 * nq);
        delta.rows_mut(0, nq).copy_from(&(eps * dir));
        s.evaluate(&lin.perturbed(&delta)).unwrap();
        s.ws.accel.norm()
    };
    let along = eq.family_tangent.column(0).into_owned();
    let mut across = DVector::zeros(nq);
    across[1] = 1.0; // a pitch joint: changes the squeeze
    let ratio =
        |s: &mut Setup, dir: &DVector<f64>| residual_at(s, dir, 2e-4) / residual_at(s, dir, 1e-4);
    let (r_along, r_across) = (ratio(&mut s, &along), ratio(&mut s, &across));
    println!(
        "residual ratio for a doubled displacement: along the family {r_along}, across {r_across}"
    );
    assert!((r_along - 4.0).abs() < 0.05 && (r_across - 2.0).abs() < 0.05);
    let svd = eq.singular_values.clone();
    assert!(svd[svd.len() - eq.family_dimension - 1] > 1e6 * svd[svd.len() - eq.family_dimension]);
}

#[test]
fn newton_reports_failure_and_holds_the_attitude_on_request() {
    let mut s = grasp(0.05, 0.02);
    let capped = EquilibriumSettings { max_iterations: 1, ..Default::default() };
    let err = find_equilibrium(&s.system, &mut s.controller, &nominal(), 0.0, &capped).unwrap_err();
    assert_eq!(err.kind(), "NotConverged");
    assert!(matches!(err, SimError::NotConverged { iterations: 1, .. }), "{err}");
    println!("{err}");
    let short = State::at_rest(DVector::zeros(5), Vector3::zeros(), Matrix3::identity());
    let err = find_equilibrium(&s.system, &mut s.controller, &short, 0.0, &capped).unwrap_err();
    assert_eq!(err.kind(), "DimensionMismatch");
    let err = linearize(&s.system, &mut s.controller, &short, 0.0, 1e-6).unwrap_err();
    assert_eq!(err.kind(), "DimensionMismatch");

    // R_d turned 0.01 rad about y, the axis through both contacts: no finger joint can turn
    // the object about it (J_Ωᵀ e_y = 0), so the attitude error stays where the guess has it,
    // and the grasp at R = R_d is an equilibrium too.
    let r_d = so3::exp(&Vector3::new(0.0, 0.01, 0.0));
    let mut s = setup(10.0, 0.05, r_d, 0.02, 0.01, 0.05);
    let settings = EquilibriumSettings::default();
    let free = find_equilibrium(&s.system, &mut s.controller, &nominal(), 0.0, &settings).unwrap();
    println!("R_d about y: attitude error at the equilibrium {:?}", free.attitude_error);
    assert!((free.attitude_error.unwrap() - 0.01).abs() < 1e-9);
    let held = EquilibriumSettings { hold_attitude: true, ..settings };
    let held = find_equilibrium(&s.system, &mut s.controller, &nominal(), 0.0, &held).unwrap();
    assert!(held.residual <= 1e-9 && held.attitude_error.unwrap() < 1e-12);

    // R_d turned about z: the yaw joints can turn the object, yet an equilibrium with R ≠ R_d
    // is found next to the guess (the grasp potential balances the attitude torque).
    let r_d = so3::exp(&Vector3::new(0.0, 0.0, 0.01));
    let mut s = setup(10.0, 0.05, r_d, 0.02, 0.01, 0.05);
    let eq = find_equilibrium(&s.system, &mut s.controller, &nominal(), 0.0, &settings).unwrap();
    println!("R_d about z: attitude error at the equilibrium {:?}", eq.attitude_error);
    assert!(eq.attitude_error.unwrap() > 1e-3);
}

#[test]
fn linearization_matches_differences_at_two_steps() {
    let mut s = grasp(0.05, 0.02);
    let eq = equilibrium(&mut s);
    let (sys, ctl) = (&s.system, &mut s.controller);
    let coarse = linearize(sys, ctl, &eq.state, 0.0, 1e-5).unwrap();
    let fine = linearize(sys, ctl, &eq.state, 0.0, 2.5e-6).unwrap();
    let checked = linearize_checked(sys, ctl, &eq.state, 0.0, 1e-5).unwrap();
    let scale = checked.jacobian.amax();
    let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / scale;
    println!(
        "|A_h - A_h/4| / |A| = {:e}, discrepancy {:e}, |A_h/4 - A_richardson| / |A| = {:e}, |A| = {scale:e}",
        rel(&coarse.jacobian, &fine.jacobian),
        checked.discrepancy.unwrap(),
        rel(&fine.jacobian, &checked.jacobian)
    );
    assert!(rel(&coarse.jacobian, &fine.jacobian) < 1e-7);
    assert!(checked.discrepancy.unwrap() < 1e-7);
    assert!(rel(&fine.jacobian, &checked.jacobian) < 1e-8);
    assert!(coarse.discrepancy.is_none());
    assert!(checked.rate < 1e-9);

    // Kinematic rows at rest: δq̇ = δv exactly (θ̇ = dexp⁻¹_θ ω = ω at θ = 0).
    let nq = s.system.n_generalized();
    let top = checked.jacobian.rows(0, nq);
    assert!(top.columns(0, nq).amax() < 1e-12);
    assert!((top.columns(nq, nq) - DMatrix::<f64>::identity(nq, nq)).amax() < 1e-9);

    // Along random directions (every coordinate at once, θ included), an independent central
    // difference of the field agrees with A_lin δ.
    let mut rng = Rng::new(7);
    for _ in 0..5 {
        let d = rng.dvec(2 * nq, 1.0);
        let h = 1e-6;
        let fd =
            (field(&mut s, &checked, &(h * &d)) - field(&mut s, &checked, &(-h * &d))) / (2.0 * h);
        let lin = &checked.jacobian * &d;
        let err = (&fd - &lin).amax() / lin.amax();
        assert!(err < 1e-7, "directional difference {err:e}");
    }
}

#[test]
fn spectrum_adds_up_with_the_baumgarte_modes_at_minus_alpha() {
    let mut s = grasp(0.05, 0.02);
    let eq = equilibrium(&mut s);
    let lin = linearize_checked(&s.system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let sp = Spectrum::new(&lin, DEFAULT_ZERO_TOLERANCE).unwrap();
    let (nq, n_fingers) = (s.system.n_generalized(), s.system.n_fingers());
    let (z, b, d) =
        (sp.count(ModeKind::Zero), sp.count(ModeKind::Baumgarte), sp.count(ModeKind::Dynamic));
    println!(
        "{z} zero + {b} Baumgarte + {d} dynamic; Baumgarte deviation {:e}, restriction mismatch {:e}, invariance {:e}",
        sp.baumgarte_deviation,
        sp.restriction_mismatch,
        lin.invariance_residual()
    );
    for (l, k) in sp.eigenvalues.iter().zip(&sp.kinds) {
        println!("  {:+.6e} {:+.6e}i {k:?}", l.re, l.im);
    }
    assert_eq!(sp.eigenvalues.len(), 2 * nq);
    assert_eq!(z + b + d, 2 * nq);
    assert_eq!(b, 2 * n_fingers);
    assert_eq!(sp.reduced.len(), 2 * nq - 2 * n_fingers);
    let alpha = s.system.baumgarte();
    assert!(sp.baumgarte_deviation < 1e-8 * alpha);
    assert!(sp.restriction_mismatch < 1e-8 * sp.scale);
    assert!(lin.invariance_residual() < 1e-12);
    assert_eq!(eigenvalues(&lin).unwrap(), sp.eigenvalues);
    // d(A v)/dt = -α A v, linearized: G A_lin = -α G (the Baumgarte modes' left eigenvectors).
    let g = &lin.constraint_jacobian;
    assert!((g * &lin.jacobian + alpha * g).amax() < 1e-7 * alpha * g.amax());
    // The tangent basis is orthonormal and spans ker G.
    let t = &lin.tangent_basis;
    assert!((t.transpose() * t - DMatrix::<f64>::identity(t.ncols(), t.ncols())).amax() < 1e-12);
    assert!((g * t).amax() < 1e-12 * g.amax());

    // Another α moves only the Baumgarte modes; the motion on the manifold does not feel it.
    let system = s.system.clone().with_baumgarte(25.0).unwrap();
    let lin25 = linearize_checked(&system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let sp25 = Spectrum::new(&lin25, DEFAULT_ZERO_TOLERANCE).unwrap();
    assert_eq!(sp25.count(ModeKind::Baumgarte), 2 * n_fingers);
    assert!(
        sp25.of_kind(ModeKind::Baumgarte).all(|l| (l.re + 25.0).abs() < 1e-7 && l.im.abs() < 1e-7)
    );
    for (a, b) in sp.reduced.iter().zip(&sp25.reduced) {
        assert!((a - b).norm() < 1e-7 * sp.scale, "{a} vs {b}");
    }
}

/// Simulates from `lin.state` displaced by `eps` along the mode of `lambda` (velocities
/// projected onto the constraint manifold) and returns the mode amplitude's measured rate.
fn measured_rate(
    s: &Setup,
    lin: &Linearization,
    lambda: nalgebra::Complex<f64>,
    eps: f64,
    t_end: f64,
) -> f64 {
    let mode = lin.mode(lambda).unwrap();
    assert!((mode.eigenvalue - lambda).norm() < 1e-9 * lambda.norm());
    let mut start = lin.perturbed(&mode.perturbation(eps));
    let mut probe = grasp(0.0, 0.0);
    probe.evaluate(&start).unwrap();
    start.v = project_admissible(&probe.ws.contact.constraint_rows, &start.v);
    let a0 = mode.amplitude(&lin.coordinates(&start)).norm();
    let mut sim = s.simulator(&start, 1e-3);
    let mut samples = vec![(0.0, a0)];
    sim.run_until(t_end, |sim| {
        if sim.steps() % 10 == 0 {
            samples.push((sim.t(), mode.amplitude(&lin.coordinates(sim.state())).norm()));
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    // Least-squares slope of ln|a(t)|.
    let m = samples.len() as f64;
    let (st, sl) = samples.iter().fold((0.0, 0.0), |(a, b), (t, x)| (a + t, b + x.ln()));
    let (tm, lm) = (st / m, sl / m);
    let num: f64 = samples.iter().map(|(t, x)| (t - tm) * (x.ln() - lm)).sum();
    let den: f64 = samples.iter().map(|(t, _)| (t - tm) * (t - tm)).sum();
    num / den
}

#[test]
fn the_slowest_mode_decays_at_the_predicted_rate() {
    let mut s = grasp(0.05, 0.02);
    let eq = equilibrium(&mut s);
    let lin = linearize_checked(&s.system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let sp = Spectrum::new(&lin, DEFAULT_ZERO_TOLERANCE).unwrap();
    assert!(sp.of_kind(ModeKind::Dynamic).all(|l| l.re < 0.0));
    let slowest = sp.of_kind(ModeKind::Dynamic).next().unwrap();
    assert_eq!(slowest.re, sp.spectral_abscissa());
    let rate = measured_rate(&s, &lin, slowest, 1e-6, 3.0);
    println!("slowest mode {slowest}: measured rate {rate:e}");
    assert!((rate - slowest.re).abs() < 1e-3 * slowest.re.abs(), "{rate} vs {}", slowest.re);

    // And above the critical gain the rightmost mode grows as predicted (a complex pair).
    let mut s = grasp(1.0, 0.02);
    let eq = equilibrium(&mut s);
    let lin = linearize_checked(&s.system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let sp = Spectrum::new(&lin, DEFAULT_ZERO_TOLERANCE).unwrap();
    let fastest = sp.of_kind(ModeKind::Dynamic).next().unwrap();
    assert!(fastest.re > 0.0 && fastest.im != 0.0);
    let rate = measured_rate(&s, &lin, fastest, 1e-8, 0.3);
    println!("unstable mode {fastest}: measured rate {rate:e}");
    assert!((rate - fastest.re).abs() < 1e-3 * fastest.re, "{rate} vs {}", fastest.re);
}

#[test]
fn zero_modes_are_the_family_of_equilibria() {
    let mut s = grasp(0.05, 0.02);
    let eq = equilibrium(&mut s);
    let lin = linearize_checked(&s.system, &mut s.controller, &eq.state, 0.0, 1e-6).unwrap();
    let sp = Spectrum::new(&lin, DEFAULT_ZERO_TOLERANCE).unwrap();
    let (zero_max, dynamic_min) = sp.zero_gap();
    println!(
        "zero modes {}, family {}, gap {zero_max:e} .. {dynamic_min:e}",
        sp.count(ModeKind::Zero),
        eq.family_dimension
    );
    assert_eq!(sp.count(ModeKind::Zero), eq.family_dimension);
    assert_eq!(eq.family_dimension, 7);
    assert!(dynamic_min > 1e6 * zero_max);
    // Rank of the linearization's own K agrees with Newton's Jacobian.
    let k = lin.equilibrium_jacobian();
    let sv = k.clone().svd(false, false).singular_values;
    assert_eq!(sv.iter().filter(|&&x| x > 1e-8 * sv.max()).count(), 12 - 7);

    // The family, direction by direction (coordinates (δq, δx, θ)).
    let n = s.system.n_joints();
    let nq = n + 6;
    s.evaluate(&eq.state).unwrap();
    let mut j0 = DMatrix::zeros(6, n);
    for (i, tip) in s.ws.fingertips.iter().enumerate() {
        j0.view_mut((3 * i, 0), (3, n)).copy_from(&tip.jacobian_linear);
    }
    let j0_inv = j0.try_inverse().unwrap();
    let mut known = DMatrix::zeros(nq, 6);
    for k in 0..3 {
        // Translation of fingertips and object together along axis k.
        let mut d = DVector::zeros(6);
        d[k] = 1.0;
        d[3 + k] = 1.0;
        known.view_mut((0, k), (n, 1)).copy_from(&(&j0_inv * d));
        known[(n + k, k)] = 1.0;
    }
    known[(n, 3)] = 1.0; // the object sliding along x on both faces
    known[(n + 2, 4)] = 1.0; // ... and along z
    known[(n + 4, 5)] = 1.0; // its spin about y, the line through both contacts
    let k_scale = k.amax();
    for c in 0..6 {
        let dir = known.column(c);
        let r = (&k * dir).amax() / (k_scale * dir.amax());
        assert!(r < 1e-8, "direction {c}: |K d| / |K||d| = {r:e}");
    }
    let family = &eq.family_tangent;
    assert_eq!(intersection_dim(family, &known), 6);
    // The seventh: the object turned about z with both fingers yawing, R ≠ R_d.
    let theta_rank = family.rows(n + 3, 3).into_owned().svd(false, false).singular_values;
    assert!(theta_rank[1] > 0.1 && theta_rank[2] < 1e-6, "{theta_rank}");

    // Not the rolling directions: of the 8 admissible velocities only 3 are neutral (rolling
    // the object between the fingertips along x and z, and its spin about the contact line),
    // and the translations and slides are neutral without being admissible (a fingertip turns
    // as its centre moves, so its contact point slips).
    let a = &s.ws.contact.constraint_rows;
    let eig = (a.transpose() * a).symmetric_eigen();
    let keep: Vec<usize> =
        (0..nq).filter(|&i| eig.eigenvalues[i] < 1e-12 * eig.eigenvalues.amax()).collect();
    let rolling = eig.eigenvectors.select_columns(&keep);
    assert_eq!(rolling.ncols(), nq - 2 * s.system.n_fingers());
    let shared = intersection_dim(family, &rolling);
    println!("family ∩ rolling-admissible directions: {shared} of {}", rolling.ncols());
    assert_eq!(shared, 3);
    for c in 0..5 {
        assert!((a * known.column(c)).amax() > 0.1, "direction {c} is rolling-admissible");
    }
}

#[test]
fn critical_gain_finds_the_sign_change() {
    let build = |k: f64| {
        let s = grasp(k, 0.02);
        Ok((s.system, s.controller, nominal()))
    };
    let settings = StabilitySettings::default();
    let k = critical_gain(build, (0.3, 1.0), 1e-4, &settings).unwrap();
    println!(
        "K_o* = {} (bracket {:?}, abscissa {:?}, {} analyses)",
        k.gain, k.bracket, k.abscissa, k.evaluations
    );
    assert!(k.abscissa.0 < 0.0 && k.abscissa.1 > 0.0);
    assert!((k.bracket.1 - k.bracket.0).abs() <= 1e-4 * k.gain);
    assert!(k.evaluations < 30);
    let abscissa = |gain: f64| {
        let mut s = grasp(gain, 0.02);
        stability(&s.system, &mut s.controller, &nominal(), 0.0, &settings)
            .unwrap()
            .spectrum
            .spectral_abscissa()
    };
    assert!(abscissa(0.99 * k.gain) < 0.0 && abscissa(1.01 * k.gain) > 0.0);
    // A bracket without a sign change is refused.
    let err = critical_gain(build, (0.01, 0.1), 1e-4, &settings).unwrap_err();
    assert_eq!(err.kind(), "InvalidParameter");
}
