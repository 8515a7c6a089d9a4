//! The Rosenbrock-W method (ROS34PW2): its order with a fresh and with a reused Jacobian, and
//! its stability on stiff damping where RK4 at the same step is unstable.

use crate::common::*;
use nalgebra::Vector3;
use softgrasp_sim::{Integration, ROS34PW2, Simulator, State};
use std::ops::ControlFlow;

/// `max |Δq|, |Δx|, |ΔR|, |Δv|` between two states.
fn distance(a: &State, b: &State) -> f64 {
    let dq = (&a.q - &b.q).amax();
    let dx = (a.p_WO - b.p_WO).amax();
    let dr = (a.R_WO - b.R_WO).amax();
    let dv = (&a.v - &b.v).amax();
    dq.max(dx).max(dr).max(dv)
}

fn run(s: &Setup, start: &State, integration: Integration, t_end: f64) -> State {
    let (system, controller) = (s.system.clone(), s.controller.clone());
    let mut sim = Simulator::new(system, controller, integration, start.clone(), 0.0).unwrap();
    sim.run_until(t_end, |_| ControlFlow::Continue(())).unwrap();
    sim.state().clone()
}

fn two_fingers(joint_damping: f64) -> (Setup, State) {
    let r_d = softgrasp_spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2));
    let mut s = setup(10.0, 0.05, r_d, joint_damping, 0.01, 0.05);
    let start = random_admissible_state(&mut s, &mut Rng::new(3), 0.1).unwrap();
    (s, start)
}

/// Order 3 for any `J` (a W-method): the error against fine RK4 falls 8-fold per halved step,
/// with the Jacobian recomputed every step and with the start's Jacobian kept for the whole
/// run.
#[test]
fn third_order_with_a_fresh_or_a_kept_jacobian() {
    let (s, start) = two_fingers(0.02);
    let t_end = 0.04;
    let reference = run(&s, &start, Integration::Rk4 { step: 1e-5 }, t_end);
    assert_eq!(ROS34PW2.order, 3);
    for jacobian_steps in [1, 1000] {
        let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
            .iter()
            .map(|&step| {
                let x = run(&s, &start, Integration::Rosenbrock { step, jacobian_steps }, t_end);
                distance(&x, &reference)
            })
            .collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!((2.7..3.3).contains(&order), "order {order} ({errors:?}, {jacobian_steps})");
        }
    }
}

/// Stiff damping: where RK4 at 1 ms loses a contact within a few steps, the linearly implicit
/// method runs on and stays near fine RK4.
#[test]
fn stable_where_rk4_is_not() {
    let (s, start) = two_fingers(2.0);
    let (t_end, step) = (0.1, 1e-3);
    let (system, controller) = (s.system.clone(), s.controller.clone());
    let mut rk4 =
        Simulator::new(system, controller, Integration::Rk4 { step }, start.clone(), 0.0).unwrap();
    let error = rk4.run_until(t_end, |_| ControlFlow::Continue(())).unwrap_err();
    assert!(error.as_fault().is_some_and(|(t, _)| t < 0.01), "{error}");
    let reference = run(&s, &start, Integration::Rk4 { step: 1e-5 }, t_end);
    let implicit = run(&s, &start, Integration::Rosenbrock { step, jacobian_steps: 10 }, t_end);
    let d = distance(&implicit, &reference);
    assert!(d < 5e-3, "{d}");
}
