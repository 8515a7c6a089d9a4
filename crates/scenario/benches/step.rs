//! Criterion benches of one closed-loop evaluation and one RK4 step on the shipped scenarios,
//! at their initial grasp.

use criterion::{Criterion, criterion_group, criterion_main};
use softgrasp_scenario::Scenario;
use softgrasp_sim::{Integration, Simulator};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn step(c: &mut Criterion) {
    for name in ["paper", "four_finger_box"] {
        let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let system = &scenario.system;
        let mut ws = softgrasp_sim::Workspace::new(system);
        let mut controller = scenario.controller.clone();
        let mut group = c.benchmark_group(name);
        group.bench_function("evaluate", |b| {
            b.iter(|| {
                let initial = black_box(&scenario.initial);
                softgrasp_sim::evaluate(system, &mut ws, &mut controller, initial, 0.0)
                    .map(|a| a[0])
                    .unwrap()
            })
        });
        let (system, controller) = (scenario.system.clone(), scenario.controller.clone());
        let integration = Integration::Rk4 { step: 1e-3 };
        let mut sim =
            Simulator::new(system, controller, integration, scenario.initial.clone(), 0.0).unwrap();
        // Steps from the initial grasp, back to it every 100 steps (the reset is not timed).
        group.bench_function("rk4_step", |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for i in 0..iters {
                    if i % 100 == 0 {
                        sim.set_state(&scenario.initial, 0.0).unwrap();
                    }
                    let start = Instant::now();
                    sim.step().unwrap();
                    total += start.elapsed();
                    black_box(sim.state().q[0]);
                }
                total
            })
        });
        group.finish();
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
