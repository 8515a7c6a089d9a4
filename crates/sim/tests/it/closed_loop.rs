//! Identities of the closed loop at random admissible states of a two-finger grasp: the exact
//! power balance (docs/model.md §5), the nominal external forces of eqs. (36)-(38), the
//! constraint acceleration and the integrator's group structure.

use crate::common::*;
use nalgebra::{DVector, Matrix3, Vector3};
use softgrasp_control::{ControlError, ControlInput, Controller};
use softgrasp_sim::SimError;
use softgrasp_spatial::so3;
use softgrasp_testkit::five_point_derivative;

/// Step of the five-point difference of `E`. `E` sums terms of order 1 J, so it carries
/// round-off near 1e-14 J, which the difference divides by `12 h`: at `h = 1e-6` that is ~1e-9 W,
/// up to 1e-6 of the smallest dissipation drawn. Its truncation error, `h⁴ E⁽⁵⁾ / 30` with the
/// ~45 Hz contact vibration, stays below 1e-13 W at `h = 1e-5`, where round-off is ~1e-10 W.
const FD_STEP: f64 = 1e-5;

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]

    /// dE/dt by a central difference along the computed motion equals
    /// `-(q̇ᵀCq̇ + Σ b_i s_i² + Σ ξ_i Δṙ_i² + D)` at random admissible states (random `R_d`,
    /// attitude term on so `D ≠ 0`, gravity on or off).
    #[test]
    fn power_balance_at_random_admissible_states(
        seed in proptest::prelude::any::<u64>(),
        gravity in proptest::prelude::any::<bool>(),
    ) {
        let mut rng = Rng::new(seed);
        let r_d = so3::exp(&rng.vec3(0.4));
        // With gravity, its potential belongs to E.
        let g = if gravity { Vector3::new(0.0, 0.0, -9.81) } else { Vector3::zeros() };
        let mut s = setup_with_gravity(10.0, 0.05, r_d, 0.02, 0.01, 0.05, g);
        let state = random_admissible_state(&mut s, &mut rng, 0.3);
        proptest::prop_assume!(state.is_some());
        let state = state.unwrap();
        s.diagnostics(&state, 0.0).unwrap();
        let d = s.diag.clone();
        proptest::prop_assert!(d.constraint_residual < 1e-12, "|A v| = {}", d.constraint_residual);
        proptest::prop_assert!(d.control_other_power.abs() > 0.0);
        // Five-point central difference: the contact vibration (~45 Hz) makes E''' ~ 1e5 W/s²,
        // so a three-point stencil's h²E'''/6 would be far too large (see FD_STEP).
        let fd = five_point_derivative(|h| energy_after(&mut s, &state, h), FD_STEP);
        let scale = d.control_dissipation
            + d.twist_power
            + d.normal_damping_power
            + d.control_other_power.abs();
        let rel = (fd - d.energy_rate).abs() / scale;
        proptest::prop_assert!(rel < 1e-6, "dE/dt fd {fd:e} vs balance {:e} (rel {rel:e})", d.energy_rate);
    }
}

/// A user's own controller (a joint PD toward the nominal grasp, declaring no potential) plugs
/// into the simulator, and the balance still closes: `dE/dt = q̇ᵀu - contact dissipation` with
/// `E = K + P` (the record's `D` column is then `-q̇ᵀu`).
#[test]
fn power_balance_holds_for_a_plain_controller() {
    #[derive(Clone)]
    struct Pd(DVector<f64>);
    impl Controller for Pd {
        fn torques(&mut self, i: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError> {
            for k in 0..u.len() {
                u[k] = 2.0 * (self.0[k] - i.q[k]) - 0.05 * i.q_dot[k];
            }
            Ok(())
        }
    }
    let mut rng = Rng::new(77);
    let mut checked = 0;
    for _ in 0..20 {
        let mut s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
        let Some(state) = random_admissible_state(&mut s, &mut rng, 0.3) else { continue };
        let pd = Pd(nominal_q());
        let e = |h: f64| energy_after_with(&s.system, &pd, &state, h).0;
        let (e0, rate) = energy_after_with(&s.system, &pd, &state, 0.0);
        let fd = five_point_derivative(e, FD_STEP);
        // No controller potential: E is kinetic and elastic energy only.
        s.diagnostics(&state, 0.0).unwrap();
        let paper_potentials = s.diag.energy - e0;
        assert!(paper_potentials > 0.0, "the paper's law adds V_s + V_o ({paper_potentials})");
        assert!((fd - rate).abs() < 1e-6 * rate.abs().max(1e-3), "fd {fd:e} vs {rate:e}");
        checked += 1;
    }
    assert!(checked >= 15);
}

/// Δλ from eqs. (36)-(38) (docs/model.md errata 1, 2) equals `-(M v̇ + h + C̃ v + Σ ∂T/∂v)`.
#[test]
fn nominal_forces_match_the_equations_of_motion() {
    let mut rng = Rng::new(11);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    let all = softgrasp_control::Terms::ALL;
    for k in 0..40 {
        let r_d = so3::exp(&rng.vec3(0.4));
        let mut s = setup(10.0, 0.05, r_d, 0.02, 0.01, 0.05);
        // Every term switched off in turn: its gain drops out of eqs. (36)-(38) as well.
        match k % 4 {
            1 => s.controller.set_terms(softgrasp_control::Terms { grasp: false, ..all }),
            2 => s.controller.set_terms(softgrasp_control::Terms { damping: false, ..all }),
            3 => s.controller.set_terms(softgrasp_control::Terms { attitude: false, ..all }),
            _ => {}
        }
        let Some(state) = random_admissible_state(&mut s, &mut rng, 0.3) else { continue };
        s.diagnostics(&state, 0.0).unwrap();
        // The law's diagnostic columns: Δλ (n + 6) from eqs. (36)-(38), then the mismatch.
        let mut inertial_force = DVector::zeros(state.v.len());
        let plant = softgrasp_sim::plant_state(&s.system, &s.ws, &state, 0.0, &mut inertial_force);
        let mut out = vec![f64::NAN; state.v.len() + 1];
        s.controller.diagnostics(&plant, &mut out);
        let (printed, mismatch) = (&out[..state.v.len()], out[state.v.len()]);
        let f_max = s.ws.contact.contacts.iter().map(|c| c.normal_force.abs()).fold(0.0, f64::max);
        let scale = printed.iter().fold(f_max, |m, x| m.max(x.abs()));
        let rel = mismatch / scale;
        worst = worst.max(rel);
        assert!(rel < 1e-10, "Δλ mismatch {rel:e}: {printed:?}");
        checked += 1;
    }
    assert!(checked >= 30);
    println!("delta lambda: {checked} states, worst relative mismatch {worst:e}");
}

/// A state of the wrong size is refused naming the wrong one of its two lengths, by the
/// evaluation, by the simulator's `set_state` and by the linearization.
#[test]
fn a_state_of_the_wrong_size_names_its_wrong_length() {
    let mut s = setup(10.0, 0.05, Matrix3::identity(), 0.02, 0.01, 0.05);
    let good = random_admissible_state(&mut s, &mut Rng::new(3), 0.3).unwrap();
    let mut state = good.clone();
    let (n, nv) = (state.q.len(), state.v.len());
    state.v = DVector::zeros(nv + 1);
    let wrong_v = SimError::DimensionMismatch { what: "state v", expected: nv, found: nv + 1 };
    assert_eq!(s.evaluate(&state).unwrap_err(), wrong_v);
    assert_eq!(s.simulator(&good, 1e-3).set_state(&state, 0.0).unwrap_err(), wrong_v);
    let err = softgrasp_sim::linearize(&s.system, &mut s.controller, &state, 0.0, 1e-6);
    assert_eq!(err.unwrap_err(), wrong_v);
    state.v = DVector::zeros(nv);
    state.q = DVector::zeros(n - 1);
    let err = s.evaluate(&state).unwrap_err();
    assert_eq!(err, SimError::DimensionMismatch { what: "state q", expected: n, found: n - 1 });
}

/// The solve meets `A v̇ = -Ȧ v - α A v`, also off the constraint manifold, and the
/// equations of motion `M v̇ = τ̃ - Aᵀ λ`.
#[test]
fn kkt_solution_satisfies_constraints_and_dynamics() {
    let mut rng = Rng::new(3);
    let mut s = setup(10.0, 0.05, Matrix3::identity(), 0.02, 0.01, 0.05);
    let mut state = random_admissible_state(&mut s, &mut rng, 0.3).unwrap();
    state.v += rng.dvec(12, 1e-3); // A v ≠ 0
    s.evaluate(&state).unwrap();
    let acc = s.ws.accel.clone();
    let ws = &s.ws;
    let a = &ws.contact.constraint_rows;
    let lhs = a * &acc + &ws.contact.constraint_rate + s.system.baumgarte() * (a * &state.v);
    assert!(lhs.amax() < 1e-10 * (1.0 + ws.contact.constraint_rate.amax()), "{lhs}");
    let mut m_acc = acc.clone();
    ws.mass_product(s.system.contact().object().mass(), &acc, &mut m_acc);
    let eom = m_acc - &ws.applied + a.transpose() * &ws.lambda;
    assert!(eom.amax() < 1e-10 * (1.0 + ws.applied.amax()), "{eom}");
}

/// `A v = 0` is invariant (`d(Av)/dt = A v̇ + Ȧ v = 0` there): with the analytic `Ȧ v`, a step
/// forward or back from an admissible state leaves the residual at round-off.
#[test]
fn constraint_is_invariant_along_the_motion() {
    let mut rng = Rng::new(5);
    let mut s = setup(10.0, 0.05, so3::exp(&Vector3::new(0.1, 0.2, -0.1)), 0.02, 0.01, 0.05);
    let state = random_admissible_state(&mut s, &mut rng, 0.3).unwrap();
    for h in [1e-4, -1e-4] {
        let x = s.step(&state, h);
        s.evaluate(&x).unwrap();
        let r = s.ws.constraint_velocity.amax();
        assert!(r < 1e-10, "|A v| = {r:e} after a step {h}");
    }
}

/// The attitude stays on SO(3) and follows `Ṙ = [ω]× R`: over a tiny step it equals
/// `exp(ω h) R₀` to first order.
#[test]
fn attitude_stays_a_rotation() {
    let mut rng = Rng::new(9);
    let mut s = setup(10.0, 0.05, Matrix3::identity(), 0.02, 0.01, 0.05);
    let state = random_admissible_state(&mut s, &mut rng, 0.3).unwrap();
    let (r0, w0) = (state.R_WO, state.omega_WO());
    let h = 1e-6;
    let state = s.step(&state, h);
    assert!(so3::is_rotation(&state.R_WO, 1e-14));
    let expected = so3::exp(&(w0 * h)) * r0;
    assert!((state.R_WO - expected).amax() < 1e-9);
}
