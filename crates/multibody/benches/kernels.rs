//! Criterion benches of the dynamics kernels on the project's robots: the same kernels
//! `softgrasp bench` times, for comparison with Pinocchio (`tools/pin_bench.sh`), and the
//! tree factorization of the mass matrix with one solve.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use softgrasp_multibody::{self as mb, Data, Model};
use std::hint::black_box;

fn kernels(c: &mut Criterion) {
    for robot in ["arm7", "paper_hand_arm"] {
        let path = format!("{}/../../robots/{robot}.urdf", env!("CARGO_MANIFEST_DIR"));
        let model = Model::from_urdf_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut data = Data::new(&model);
        let wave = |phase: f64| -> Vec<f64> {
            (0..model.nv()).map(|i| (1.3 * i as f64 + phase).sin()).collect()
        };
        let (q, v, a) = (wave(0.5), wave(1.7), wave(2.9));
        let g = Vector3::new(0.0, 0.0, -9.81);
        let mut group = c.benchmark_group(robot);
        group.bench_function("fk", |b| {
            b.iter(|| mb::forward_kinematics(&model, &mut data, black_box(&q)).unwrap())
        });
        group.bench_function("jacobians", |b| {
            b.iter(|| mb::joint_jacobians(&model, &mut data, black_box(&q)).unwrap())
        });
        group.bench_function("crba", |b| {
            b.iter(|| black_box(mb::crba(&model, &mut data, black_box(&q)).unwrap())[(0, 0)])
        });
        group.bench_function("rnea", |b| {
            b.iter(|| black_box(mb::rnea(&model, &mut data, black_box(&q), &v, &a, &g).unwrap())[0])
        });
        group.bench_function("aba", |b| {
            b.iter(|| black_box(mb::aba(&model, &mut data, black_box(&q), &v, &a, &g).unwrap())[0])
        });
        // The tree factorization H = Lᵀ L and one solve H x = b (the constrained solve's core).
        mb::crba(&model, &mut data, &q).unwrap();
        let mut x = v.clone();
        group.bench_function("factor_and_solve", |b| {
            b.iter(|| {
                mb::factor_mass_matrix(&model, &mut data).unwrap();
                x.copy_from_slice(&v);
                mb::mass_matrix_solve(&model, &data, black_box(&mut x)).unwrap();
                black_box(x[0])
            })
        });
        group.finish();
    }
}

criterion_group!(benches, kernels);
criterion_main!(benches);
