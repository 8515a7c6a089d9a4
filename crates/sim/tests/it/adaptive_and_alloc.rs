//! Dormand-Prince against fine RK4, and no heap allocation in `evaluate` or a simulator step
//! (RK4, Dormand-Prince, Rosenbrock).

use crate::common::*;
use nalgebra::Vector3;
use softgrasp_control::AttitudeTrajectory;
use softgrasp_sim::{
    AdaptiveSettings, Diagnostics, Disturbance, Integration, SensorSettings, Simulator,
    compute_diagnostics,
};
use softgrasp_testkit::allocations;
use std::ops::ControlFlow;

#[test]
fn evaluate_and_steps_do_not_allocate() {
    let mut s = setup(
        10.0,
        0.05,
        softgrasp_spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2)),
        0.02,
        0.01,
        0.05,
    );
    let mut rng = Rng::new(1);
    let state = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    let settings = AdaptiveSettings { rtol: 1e-9, atol: 1e-12, ..Default::default() };
    // The Rosenbrock method recomputes its Jacobian every third step: inside the window.
    let rosenbrock = Integration::Rosenbrock { step: 1e-4, jacobian_steps: 3 };
    let methods =
        [Integration::Rk4 { step: 1e-4 }, Integration::DormandPrince(settings), rosenbrock];
    for integration in methods {
        let (system, controller) = (s.system.clone(), s.controller.clone());
        let mut sim = Simulator::new(system, controller, integration, state.clone(), 0.0)
            .unwrap()
            .with_sample_interval(1e-3)
            .unwrap();
        let mut diag = Diagnostics::new(sim.system(), sim.controller());
        sim.step().unwrap();
        let before = allocations();
        for _ in 0..20 {
            s.evaluate(sim.state()).unwrap();
            sim.step().unwrap();
            let t = sim.t();
            compute_diagnostics(
                sim.system(),
                sim.workspace(),
                sim.controller(),
                sim.state(),
                t,
                &mut diag,
            );
        }
        sim.run_until(sim.t() + 2e-3, |_| ControlFlow::Continue(())).unwrap();
        let after = allocations();
        assert_eq!(after - before, 0, "allocations in evaluate/step/diagnostics ({integration:?})");
    }
}

/// The same with every input beyond the paper on: gravity and its compensation, friction
/// margins, a noisy delayed sensor (its samples taken and delivered over the steps), a
/// disturbance pulse and a moving `R_d(t)`.
#[test]
fn steps_with_every_extra_input_do_not_allocate() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut s = setup_with_gravity(10.0, 0.05, nalgebra::Matrix3::identity(), 0.02, 0.01, 0.05, g);
    let mut rng = Rng::new(2);
    let state = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    let sensor = SensorSettings { rate: 200.0, latency: 0.012, noise: 0.01, seed: 5 };
    let pulse = Disturbance {
        start: 0.003,
        duration: 0.004,
        force_W: Vector3::new(0.1, 0.0, 0.0),
        torque_W: Vector3::new(0.0, 0.0, 0.01),
    };
    let system = s
        .system
        .clone()
        .with_gravity_compensation(0.06)
        .and_then(|s| s.with_friction(vec![0.5, 0.5]))
        .and_then(|s| s.with_sensor(sensor))
        .and_then(|s| s.with_disturbances(vec![pulse]))
        .unwrap();
    let turn = softgrasp_spatial::so3::exp(&Vector3::new(0.0, 0.0, 0.2));
    let controller = s
        .controller
        .clone()
        .with_trajectory(AttitudeTrajectory::Waypoints(vec![(0.01, turn)]))
        .unwrap();
    let settings = AdaptiveSettings { rtol: 1e-8, atol: 1e-10, ..Default::default() };
    let rosenbrock = Integration::Rosenbrock { step: 1e-4, jacobian_steps: 3 };
    let methods =
        [Integration::Rk4 { step: 1e-4 }, Integration::DormandPrince(settings), rosenbrock];
    for integration in methods {
        let (system, controller) = (system.clone(), controller.clone());
        let mut sim = Simulator::new(system, controller, integration, state.clone(), 0.0).unwrap();
        let mut diag = Diagnostics::new(sim.system(), sim.controller());
        sim.step().unwrap();
        let before = allocations();
        // 20 ms: four sensor samples and deliveries, the whole pulse, the waypoint.
        sim.run_until(0.02, |sim| {
            let (system, ws, c, x, t) =
                (sim.system(), sim.workspace(), sim.controller(), sim.state(), sim.t());
            compute_diagnostics(system, ws, c, x, t, &mut diag);
            ControlFlow::Continue(())
        })
        .unwrap();
        let after = allocations();
        assert_eq!(after - before, 0, "allocations with every extra input ({integration:?})");
        assert!(diag.slip_margin.len() == 2 && diag.compensation_potential != 0.0);
    }
}

#[test]
fn dormand_prince_matches_fine_rk4() {
    let mut s = setup(
        10.0,
        0.05,
        softgrasp_spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2)),
        0.02,
        0.01,
        0.05,
    );
    let mut rng = Rng::new(2);
    let start = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    let t_end = 0.05;
    let mut fine = s.simulator(&start, 2e-5);
    fine.run_until(t_end, |_| ControlFlow::Continue(())).unwrap();
    let settings = AdaptiveSettings { rtol: 1e-9, atol: 1e-12, ..Default::default() };
    let (system, controller) = (s.system.clone(), s.controller.clone());
    let mut adaptive =
        Simulator::new(system, controller, Integration::DormandPrince(settings), start, 0.0)
            .unwrap()
            .with_sample_interval(0.01)
            .unwrap();
    let mut records = vec![0.0];
    let reached = adaptive
        .run_until(t_end, |sim| {
            // Samples land exactly on the interval's multiples.
            let t = sim.t();
            if ((t / 0.01).round() * 0.01 - t).abs() < 1e-12 {
                records.push(t);
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    let (a, f) = (adaptive.state(), fine.state());
    let dq = (&a.q - &f.q).amax();
    let dv = (&a.v - &f.v).amax();
    let dr = (a.R_WO - f.R_WO).amax();
    println!("DP45: {} steps, |Δq| {dq:e}, |Δv| {dv:e}, |ΔR| {dr:e}", adaptive.steps());
    assert!(reached && (adaptive.t() - t_end).abs() < 1e-12);
    assert_eq!(records.len(), 6);
    assert!(
        records.iter().zip([0.0, 0.01, 0.02, 0.03, 0.04, 0.05]).all(|(a, b)| (a - b).abs() < 1e-12)
    );
    assert!(dq < 1e-8 && dr < 1e-8 && dv < 1e-6, "{dq:e} {dv:e} {dr:e}");
    assert!(softgrasp_spatial::so3::is_rotation(&a.R_WO, 1e-12));
}

/// `atol = 0` is refused: a state component at zero would make the error norm 0/0, a NaN on
/// which no step is ever accepted (once a hang that ignored signals).
#[test]
fn dormand_prince_refuses_a_zero_absolute_tolerance() {
    let mut s = setup(
        10.0,
        0.05,
        softgrasp_spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2)),
        0.02,
        0.01,
        0.05,
    );
    let mut rng = Rng::new(3);
    let start = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    let settings = AdaptiveSettings { atol: 0.0, ..Default::default() };
    let (system, controller) = (s.system.clone(), s.controller.clone());
    let made = Simulator::new(system, controller, Integration::DormandPrince(settings), start, 0.0);
    let Err(e) = made else { panic!("atol = 0 accepted") };
    assert_eq!(e.kind(), "InvalidParameter");
    assert!(e.to_string().contains("atol finite and > 0"), "{e}");
}
