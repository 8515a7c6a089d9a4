//! Criterion benches of one closed-loop evaluation and one RK4 step on the shipped scenarios,
//! at their initial grasp.

use criterion::{Criterion, criterion_group, criterion_main};
use softgrasp_scenario::Scenario;
use std::hint::black_box;

fn step(c: &mut Criterion) {
    for name in ["paper", "four_finger_box"] {
        let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let system = &scenario.system;
        let mut ws = sim::Workspace::new(system);
        let mut integ = sim::Integrator::new(system);
        let mut group = c.benchmark_group(name);
        group.bench_function("evaluate", |b| {
            b.iter(|| {
                black_box(sim::evaluate(system, &mut ws, black_box(&scenario.initial), 0.0))
                    .map(|a| a[0])
                    .unwrap()
            })
        });
        group.bench_function("rk4_step", |b| {
            b.iter(|| {
                let mut state = scenario.initial.clone();
                sim::rk4_step(system, &mut ws, &mut integ, &mut state, 0.0, 1e-3).unwrap();
                black_box(state.q[0])
            })
        });
        group.finish();
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
