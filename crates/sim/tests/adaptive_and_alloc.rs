//! Dormand-Prince against fine RK4, and no heap allocation in `evaluate` / `rk4_step`.

mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use softgrasp_sim::{AdaptiveSettings, State, evaluate, rk4_step, simulate, simulate_adaptive};
use testkit::{CountingAllocator, allocations};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn evaluate_and_rk4_step_do_not_allocate() {
    let mut s =
        setup(10.0, 0.05, spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2)), 0.02, 0.01, 0.05);
    let mut rng = Rng::new(1);
    let mut state = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    evaluate(&s.system, &mut s.ws, &state, 0.0).unwrap();
    let before = allocations();
    for k in 0..20 {
        evaluate(&s.system, &mut s.ws, &state, 0.0).unwrap();
        rk4_step(&s.system, &mut s.ws, &mut s.integ, &mut state, k as f64 * 1e-4, 1e-4).unwrap();
        softgrasp_sim::diagnostics(&s.system, &mut s.ws, &state, 0.0, &mut s.diag).unwrap();
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in evaluate/rk4_step/diagnostics");
}

#[test]
fn dormand_prince_matches_fine_rk4() {
    let mut s =
        setup(10.0, 0.05, spatial::so3::exp(&Vector3::new(0.1, 0.0, 0.2)), 0.02, 0.01, 0.05);
    let mut rng = Rng::new(2);
    let start = random_admissible_state(&mut s, &mut rng, 0.1).unwrap();
    let t_end = 0.05;
    let mut fine = start.clone();
    simulate(&s.system, &mut s.ws, &mut s.integ, &mut fine, 0.0, t_end, 2e-5, 1000, |_, _, _| {})
        .unwrap();
    let mut adaptive = start.clone();
    let settings = AdaptiveSettings { rtol: 1e-9, atol: 1e-12, ..Default::default() };
    let mut records = Vec::new();
    let (t, steps) = simulate_adaptive(
        &s.system,
        &mut s.ws,
        &mut s.integ,
        &mut adaptive,
        0.0,
        t_end,
        &settings,
        0.01,
        |t, _: &State, _| records.push(t),
    )
    .unwrap();
    let dq = (&adaptive.q - &fine.q).amax();
    let dv = (&adaptive.v - &fine.v).amax();
    let dr = (adaptive.R_WO - fine.R_WO).amax();
    println!("DP45: {steps} steps, |Δq| {dq:e}, |Δv| {dv:e}, |ΔR| {dr:e}");
    assert!((t - t_end).abs() < 1e-12);
    assert_eq!(records.len(), 6);
    assert!(
        records.iter().zip([0.0, 0.01, 0.02, 0.03, 0.04, 0.05]).all(|(a, b)| (a - b).abs() < 1e-12)
    );
    assert!(dq < 1e-8 && dr < 1e-8 && dv < 1e-6, "{dq:e} {dv:e} {dr:e}");
    assert!(spatial::so3::is_rotation(&adaptive.R_WO, 1e-12));
    let _ = Matrix3::<f64>::identity();
}
