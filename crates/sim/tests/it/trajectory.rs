//! Runs of the two-finger grasp: energy decay with `K_o = 0`, the squeeze settling, fault events.

use crate::common::*;
use nalgebra::{Matrix3, Vector3};
use softgrasp_contact::ContactError;
use softgrasp_multibody::Model;
use softgrasp_sim::{Diagnostics, Fault, KktBlock, SimError, State, System, compute_diagnostics};
use std::ops::ControlFlow;

/// Opposing fingers squeeze a box from rest, the object given an admissible kick. With
/// `K_o = 0` (`D = 0`) the exact balance says `dE/dt ≤ 0`: E must not rise beyond the RK4
/// error, the grasp must hold, the motion must die out (joint damping) and `A v` stay ~0.
#[test]
fn squeeze_settles_and_energy_never_rises() {
    let mut s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
    let mut rng = Rng::new(21);
    let mut state = State::at_rest(nominal_q(), Vector3::zeros(), Matrix3::identity());
    s.evaluate(&state).unwrap();
    state.v = project_admissible(&s.ws.contact.constraint_rows, &rng.dvec(12, 0.2));
    let mut diag = Diagnostics::new(&s.system, &s.controller);
    let mut log: Vec<(f64, f64, f64, f64, f64)> = Vec::new(); // t, E, K, |A v|, |x|
    let (dt, t_end) = (1e-4, 1.5);
    let mut sim = s.simulator(&state, dt);
    let mut record = |sim: &softgrasp_sim::Simulator<_>| {
        let (system, ws, x) = (sim.system(), sim.workspace(), sim.state());
        compute_diagnostics(system, ws, sim.controller(), x, sim.t(), &mut diag);
        log.push((
            sim.t(),
            diag.energy,
            diag.kinetic_energy,
            diag.constraint_residual,
            x.p_WO.norm(),
        ));
    };
    record(&sim);
    let reached = sim
        .run_until(t_end, |sim| {
            if sim.steps() % 10 == 0 {
                record(sim);
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(reached && (sim.t() - t_end).abs() < 1e-9);
    assert_eq!(log.len(), 1501);
    let e0 = log[0].1;
    let max_rise = log.windows(2).map(|w| w[1].1 - w[0].1).fold(f64::NEG_INFINITY, f64::max);
    let k0 = log[0].2;
    let k_end = log.last().unwrap().2;
    let worst_residual = log.iter().map(|r| r.3).fold(0.0, f64::max);
    let max_disp = log.iter().map(|r| r.4).fold(0.0, f64::max);
    println!(
        "squeeze: E {e0:.6e} -> {:.6e}, largest rise per record {max_rise:e}, K {k0:e} -> {k_end:e}, \
         max |A v| {worst_residual:e}, max |x| {max_disp:e}",
        log.last().unwrap().1
    );
    assert!(max_rise <= 1e-9 * e0, "E rose by {max_rise:e}");
    assert!(log.last().unwrap().1 < e0);
    assert!(k_end < 1e-3 * k0, "kinetic energy {k0:e} -> {k_end:e}");
    assert!(worst_residual < 1e-9);
    assert!(max_disp < 0.01, "object wandered {max_disp} m");
    // The fingertips still press: both normal forces positive, equal and opposite at rest.
    let f: Vec<f64> = sim.workspace().contact.contacts.iter().map(|c| c.normal_force).collect();
    assert!(f[0] > 1.0 && f[1] > 1.0 && (f[0] - f[1]).abs() < 1e-3 * f[0], "forces {f:?}");
}

/// Without grasping force the squeezed fingertips spring apart: the run stops with a
/// `ContactLost` event, its time after the last record.
#[test]
fn releasing_the_grasp_is_a_contact_lost_event() {
    let s = setup(0.0, 0.0, Matrix3::identity(), 0.002, 0.01, 0.05);
    let state = State::at_rest(nominal_q(), Vector3::zeros(), Matrix3::identity());
    let mut sim = s.simulator(&state, 1e-4);
    let mut times = vec![0.0];
    let err = sim
        .run_until(2.0, |sim| {
            times.push(sim.t());
            ControlFlow::Continue(())
        })
        .unwrap_err();
    let SimError::Fault {
        t,
        source: Fault::Contact(ContactError::ContactLost { finger, delta_r, radius }),
    } = err
    else {
        panic!("expected ContactLost, got {err}")
    };
    println!("release: {err}");
    assert!(finger < 2 && delta_r >= radius);
    assert_eq!(err.kind(), "ContactLost");
    assert!(err.to_string().contains(&format!("finger {} lost contact", finger + 1)), "{err}");
    // The event is inside the failed step (at one of its stages); the simulator stays at the
    // last good state.
    let last = *times.last().unwrap();
    assert!(t > last && t <= last + 1e-4 + 1e-12, "event at {t}, last state at {last}");
    assert_eq!(sim.t(), *times.last().unwrap());
    assert!(times.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(err.as_fault().map(|(t, _)| t), Some(t));
}

/// An ill-conditioned KKT block is a `SingularKkt` event at the evaluation time. (A system
/// refuses massless chains, see below, so the pivot tolerance is raised above the real ratio
/// of `M`, about 1e-6 here, instead.)
#[test]
fn ill_conditioned_mass_matrix_is_a_singular_kkt_event() {
    let mut s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
    s.system = s.system.clone().with_pivot_tolerance(0.5).unwrap();
    let state = State::at_rest(nominal_q(), Vector3::zeros(), Matrix3::identity());
    let err =
        softgrasp_sim::evaluate(&s.system, &mut s.ws, &mut s.controller, &state, 0.25).unwrap_err();
    assert!(
        matches!(err, SimError::Fault { t, source: Fault::SingularKkt { block: KktBlock::MassMatrix, .. } } if t == 0.25),
        "{err}"
    );
}

/// A robot whose joints move no mass loads (with a warning per joint) but is no system: its
/// mass matrix is singular.
#[test]
fn a_robot_with_a_massless_joint_is_refused_naming_it() {
    let s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
    let model = Model::from_urdf_str(&two_finger_urdf(0.0), "two_finger.urdf").unwrap();
    assert_eq!(model.warnings.len(), model.nv());
    let fingers = System::finger_frames(&model, &["f1_tip", "f2_tip"]).unwrap();
    let err = System::new(model, fingers, s.system.contact().clone()).unwrap_err();
    assert_eq!(err.kind(), "MasslessJoint");
    assert_eq!(
        err.to_string(),
        "joint 'f1_yaw' moves no mass at q = 0: the mass matrix is singular, so the robot cannot be simulated"
    );
}

/// A NaN in the state is a `NonFinite` event.
#[test]
fn non_finite_state_is_an_event() {
    let mut s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
    let mut state = State::at_rest(nominal_q(), Vector3::zeros(), Matrix3::identity());
    state.v[3] = f64::NAN;
    let err =
        softgrasp_sim::evaluate(&s.system, &mut s.ws, &mut s.controller, &state, 1.5).unwrap_err();
    assert_eq!(err, SimError::Fault { t: 1.5, source: Fault::NonFinite { what: "state" } });
}

/// Sliding the object far along x moves the contact points off their faces: `OutsideFace`.
#[test]
fn contact_off_the_face_is_an_event() {
    let mut s = setup(10.0, 0.0, Matrix3::identity(), 0.02, 0.01, 0.05);
    let state = State::at_rest(nominal_q(), Vector3::new(0.09, 0.0, 0.0), Matrix3::identity());
    let err = s.evaluate(&state).unwrap_err();
    assert!(
        matches!(err, SimError::Fault { source: Fault::Contact(ContactError::OutsideFace { finger: 0, face: 0, margin }), .. } if margin < 0.0),
        "{err}"
    );
    assert_eq!(err.as_fault().and_then(|(_, f)| f.finger()), Some(0));
}
