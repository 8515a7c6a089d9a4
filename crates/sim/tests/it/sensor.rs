//! The attitude sensor: samples on their own clock, delivered after the latency and held
//! (zero-order hold), seeded noise of the stated size, the same run for the same seed.

use crate::common::*;
use nalgebra::{Matrix3, Vector3};
use softgrasp_control::PaperController;
use softgrasp_sim::{AdaptiveSettings, Integration, SensorSettings, Simulator, State};
use softgrasp_spatial::so3;
use std::ops::ControlFlow;

/// The two-finger grasp turning towards a desired attitude 0.2 rad away, so that `R` moves.
fn turning() -> (Setup, State) {
    let mut s = setup(10.0, 0.3, so3::exp(&Vector3::new(0.0, 0.2, 0.0)), 0.02, 0.01, 0.05);
    let state = random_admissible_state(&mut s, &mut Rng::new(7), 0.05).unwrap();
    (s, state)
}

/// `(t, R, R_measured)` after every step of `duration` with the sensor `sensor` (adaptive steps
/// also landing on every multiple of `landing`, if given).
fn run_landing(
    s: &Setup,
    state: &State,
    sensor: SensorSettings,
    integration: Integration,
    (duration, landing): (f64, Option<f64>),
) -> Vec<(f64, Matrix3<f64>, Matrix3<f64>)> {
    let system = s.system.clone().with_sensor(sensor).unwrap();
    let mut sim = Simulator::<PaperController>::new(
        system,
        s.controller.clone(),
        integration,
        state.clone(),
        0.0,
    )
    .unwrap();
    if let Some(dt) = landing {
        sim = sim.with_sample_interval(dt).unwrap();
    }
    let mut out = vec![(0.0, sim.state().R_WO, sim.workspace().measured_attitude)];
    sim.run_until(duration, |sim| {
        out.push((sim.t(), sim.state().R_WO, sim.workspace().measured_attitude));
        ControlFlow::Continue(())
    })
    .unwrap();
    out
}

fn run(
    s: &Setup,
    state: &State,
    sensor: SensorSettings,
    integration: Integration,
    duration: f64,
) -> Vec<(f64, Matrix3<f64>, Matrix3<f64>)> {
    run_landing(s, state, sensor, integration, (duration, None))
}

/// The true attitude at time `t` of a record on a step grid that contains `t`.
fn true_at(record: &[(f64, Matrix3<f64>, Matrix3<f64>)], t: f64) -> Matrix3<f64> {
    record.iter().find(|(tr, _, _)| (tr - t).abs() < 1e-9).map(|r| r.1).unwrap()
}

#[test]
fn samples_are_delivered_after_the_latency_and_held() {
    let (s, state) = turning();
    let (rate, latency, h) = (50.0, 0.03, 1e-3);
    let sensor = SensorSettings { rate, latency, noise: 0.0, seed: 0 };
    let record = run(&s, &state, sensor, Integration::Rk4 { step: h }, 0.2);
    let mut deliveries = 0;
    for (t, _, measured) in &record {
        // The last sample delivered by t was taken at t_k = floor((t - latency) rate) / rate;
        // before the first delivery the controller sees the start attitude.
        let expected = if *t < latency - 1e-9 {
            state.R_WO
        } else {
            let k = ((t - latency) * rate + 1e-9).floor();
            true_at(&record, k / rate)
        };
        assert!((measured - expected).amax() < 1e-12, "t = {t}");
        deliveries += usize::from(((t - latency) * rate).fract().abs() < 1e-6);
    }
    // R moved between samples, so holding is visible: a delivered value differs from R(t).
    let (t, r, measured) = record[45];
    assert!(so3::log(&(measured * r.transpose())).norm() > 1e-5, "R did not move by t = {t}");
    assert!(deliveries >= 8, "{deliveries}");
}

/// A latency below one step still delivers each sample where it is taken: the step's end is
/// evaluated again (one extra evaluation per sample).
#[test]
fn a_zero_latency_sensor_at_the_step_rate_sees_the_true_attitude() {
    let (s, state) = turning();
    let h = 1e-3;
    let sensor = SensorSettings { rate: 1.0 / h, latency: 0.0, noise: 0.0, seed: 0 };
    for (t, r, measured) in run(&s, &state, sensor, Integration::Rk4 { step: h }, 0.05) {
        assert!((measured - r).amax() < 1e-12, "t = {t}");
    }
}

#[test]
fn noise_is_seeded_and_of_the_stated_size() {
    let (s, state) = turning();
    let sigma = 0.01;
    let noisy = |seed| SensorSettings { rate: 1000.0, latency: 0.0, noise: sigma, seed };
    let rk4 = Integration::Rk4 { step: 1e-3 };
    let a = run(&s, &state, noisy(3), rk4, 0.5);
    let b = run(&s, &state, noisy(3), rk4, 0.5);
    let c = run(&s, &state, noisy(4), rk4, 0.5);
    // The same seed gives the same run, bit for bit; another seed another one.
    assert!(a.iter().zip(&b).all(|(x, y)| x.1 == y.1 && x.2 == y.2));
    assert!(a.iter().zip(&c).skip(1).all(|(x, y)| x.2 != y.2));
    // Each error's rotation vector has three N(0, σ²) components: E|θ|² = 3σ².
    let errors: Vec<Vector3<f64>> =
        a.iter().skip(1).map(|(_, r, m)| so3::log(&(m * r.transpose()))).collect();
    let mean_square = errors.iter().map(|e| e.norm_squared()).sum::<f64>() / errors.len() as f64;
    let ratio = mean_square / (3.0 * sigma * sigma);
    assert!((0.85..1.15).contains(&ratio), "E|θ|² / 3σ² = {ratio} over {} samples", errors.len());
    let mean: Vector3<f64> = errors.iter().sum::<Vector3<f64>>() / errors.len() as f64;
    assert!(mean.norm() < 4.0 * sigma / (errors.len() as f64).sqrt() * 3f64.sqrt(), "{mean}");
}

/// Adaptive steps that land on the sample and delivery times (a latency of one period) see the
/// samples fine fixed steps see (and a rejected trial step, at earlier stage times, reads the
/// same held values). Steps that land anywhere take each sample on the geodesic between their
/// ends (first order) and straddle the deliveries, where the torque jumps: they agree to about
/// 1e-5 here (measured 7.5e-6 and 9.7e-6), within the bound of 5e-5.
#[test]
fn adaptive_steps_see_the_same_samples_as_fine_fixed_steps() {
    let (s, state) = turning();
    let rate = 40.0;
    let sensor = SensorSettings { rate, latency: 1.0 / rate, noise: 0.0, seed: 0 };
    let settings = AdaptiveSettings { rtol: 1e-10, atol: 1e-12, ..Default::default() };
    let fine = run(&s, &state, sensor, Integration::Rk4 { step: 1e-4 }, 0.2);
    let (tf, rf, measured_f) = *fine.last().unwrap();
    for (landing, tolerance) in [(Some(1.0 / rate), 1e-8), (None, 5e-5)] {
        let dp = Integration::DormandPrince(settings);
        let adaptive = run_landing(&s, &state, sensor, dp, (0.2, landing));
        let (t, r, measured) = *adaptive.last().unwrap();
        assert!((t - tf).abs() < 1e-9);
        assert!((r - rf).amax() < tolerance, "{landing:?}: {:e}", (r - rf).amax());
        let off = (measured - measured_f).amax();
        assert!(off < tolerance, "{landing:?}: measured {off:e}");
    }
}
