//! Identities of the dynamics algorithms, on the project's robots and random trees: each
//! algorithm checked against another, independent one or against finite differences.

use crate::common::{Rng, max_abs_diff, models, state};
use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use softgrasp_multibody::{self as mb, BodyId, Data, FrameId, Model};
use softgrasp_spatial::so3;

const SAMPLES: usize = 4;

/// Each frame of the model with a point offset from its origin.
fn frame_points(model: &Model, rng: &mut Rng) -> Vec<(FrameId, Vector3<f64>)> {
    (0..model.frames.len())
        .map(|f| {
            (
                FrameId(f),
                Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)),
            )
        })
        .collect()
}

fn step(q: &[f64], dir: &[f64], h: f64) -> Vec<f64> {
    q.iter().zip(dir).map(|(a, b)| a + h * b).collect()
}

/// World position of a point and rotation of its frame.
fn point_pose(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    f: FrameId,
    p: &Vector3<f64>,
) -> (Vector3<f64>, nalgebra::Matrix3<f64>) {
    mb::forward_kinematics(model, data, q).unwrap();
    let x = mb::frame_placement(model, data, f);
    (x.act_point(p), x.rotation)
}

#[test]
fn point_jacobians_match_finite_differences_of_kinematics() {
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(11);
        let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        for _ in 0..SAMPLES {
            let (q, _, _) = state(&mut rng, nv);
            for (f, p) in frame_points(&model, &mut rng) {
                mb::forward_kinematics(&model, &mut data, &q).unwrap();
                mb::point_jacobian(&model, &data, f, &p, &mut jl, &mut ja).unwrap();
                let h = 1e-6;
                for k in 0..nv {
                    let e: Vec<f64> = (0..nv).map(|i| if i == k { 1.0 } else { 0.0 }).collect();
                    let (pp, rp) = point_pose(&model, &mut data, &step(&q, &e, h), f, &p);
                    let (pm, rm) = point_pose(&model, &mut data, &step(&q, &e, -h), f, &p);
                    let lin = (pp - pm) / (2.0 * h);
                    let ang = so3::log(&(rp * rm.transpose())) / (2.0 * h);
                    let (el, ea) = ((lin - jl.column(k)).amax(), (ang - ja.column(k)).amax());
                    assert!(
                        el < 1e-7 && ea < 1e-7,
                        "{name}: frame {} joint {k}: linear {el:e}, angular {ea:e}",
                        model.frame(f).name
                    );
                }
            }
        }
    }
}

/// The point Jacobian assembled from the per-body joint Jacobian columns: each body `a`
/// supporting the frame adds its column, shifted to the point, into column `coordinates[a]`.
#[test]
fn joint_jacobians_agree_with_point_jacobians() {
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(12);
        let (q, _, _) = state(&mut rng, nv);
        mb::joint_jacobians(&model, &mut data, &q).unwrap();
        let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        for (f, p) in frame_points(&model, &mut rng) {
            mb::point_jacobian(&model, &data, f, &p, &mut jl, &mut ja).unwrap();
            let p_W = mb::frame_placement(&model, &data, f).act_point(&p);
            let (mut al, mut aa) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
            for a in 0..model.nbodies() {
                if !model.frame(f).body.is_some_and(|b| model.supports(BodyId(a), b)) {
                    continue;
                }
                let col = data.joint_jacobian.column(a);
                let (w, v_o) =
                    (col.fixed_rows::<3>(0).into_owned(), col.fixed_rows::<3>(3).into_owned());
                let c = model.coordinates[a];
                let mut l = al.column_mut(c);
                l += v_o + w.cross(&p_W);
                let mut r = aa.column_mut(c);
                r += w;
            }
            let err = (al - &jl).amax().max((aa - &ja).amax());
            assert!(err < 1e-12, "{name}: frame {}: {err:e}", model.frame(f).name);
        }
    }
}

#[test]
fn velocity_and_bias_acceleration_match_differentiated_kinematics() {
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(13);
        let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        let (mut jl2, mut ja2) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        for _ in 0..SAMPLES {
            let (q, v, _) = state(&mut rng, nv);
            let vv = DVector::from_column_slice(&v);
            for (f, p) in frame_points(&model, &mut rng) {
                mb::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
                let (lin, ang) = mb::point_velocity(&model, &data, f, &p);
                let (bl, ba) = mb::point_bias_acceleration(&model, &data, f, &p);
                mb::point_jacobian(&model, &data, f, &p, &mut jl, &mut ja).unwrap();
                assert!(
                    (lin - &jl * &vv).amax() < 1e-12 && (ang - &ja * &vv).amax() < 1e-12,
                    "{name}: velocity"
                );
                // J̇ q̇ = d/dt (J(q) q̇) along q(t) = q + t q̇ with q̇ fixed (q̈ = 0).
                let h = 1e-6;
                mb::forward_kinematics(&model, &mut data, &step(&q, &v, h)).unwrap();
                mb::point_jacobian(&model, &data, f, &p, &mut jl2, &mut ja2).unwrap();
                let (vp, wp) = (&jl2 * &vv, &ja2 * &vv);
                mb::forward_kinematics(&model, &mut data, &step(&q, &v, -h)).unwrap();
                mb::point_jacobian(&model, &data, f, &p, &mut jl2, &mut ja2).unwrap();
                let (vm, wm) = (&jl2 * &vv, &ja2 * &vv);
                let fd_lin = (vp - vm) / (2.0 * h);
                let fd_ang = (wp - wm) / (2.0 * h);
                let scale = 1.0 + fd_lin.amax();
                let (el, ea) = ((bl - fd_lin).amax(), (ba - fd_ang).amax());
                assert!(
                    el < 1e-6 * scale && ea < 1e-6 * scale,
                    "{name}: frame {}: J̇q̇ linear {el:e}, angular {ea:e}",
                    model.frame(f).name
                );
            }
        }
    }
}

/// `H_ij` from the kinetic energy alone: KE is quadratic in `q̇`, so its Hessian is exact from
/// `KE(e_i + e_j) - KE(e_i) - KE(e_j)` (polarization), with no truncation error.
#[test]
fn mass_matrix_is_the_hessian_of_kinetic_energy() {
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(14);
        for _ in 0..SAMPLES {
            let (q, _, _) = state(&mut rng, nv);
            let h = mb::crba(&model, &mut data, &q).unwrap().clone();
            let unit = |i: usize| -> Vec<f64> {
                (0..nv).map(|k| if k == i { 1.0 } else { 0.0 }).collect()
            };
            let ke_i: Vec<f64> = (0..nv)
                .map(|i| mb::kinetic_energy(&model, &mut data, &q, &unit(i)).unwrap())
                .collect();
            for i in 0..nv {
                for j in 0..nv {
                    let expected = if i == j {
                        2.0 * ke_i[i]
                    } else {
                        let both: Vec<f64> =
                            (0..nv).map(|k| if k == i || k == j { 1.0 } else { 0.0 }).collect();
                        mb::kinetic_energy(&model, &mut data, &q, &both).unwrap()
                            - ke_i[i]
                            - ke_i[j]
                    };
                    assert!(
                        (h[(i, j)] - expected).abs() < 1e-11 * (1.0 + h[(i, i)]),
                        "{name}: H[{i},{j}] = {} vs {expected}",
                        h[(i, j)]
                    );
                }
            }
        }
    }
}

#[test]
fn rnea_is_mass_matrix_times_acceleration_plus_bias() {
    let g = Vector3::new(0.3, -0.5, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(15);
        for _ in 0..SAMPLES {
            let (q, v, a) = state(&mut rng, nv);
            let tau = mb::rnea(&model, &mut data, &q, &v, &a, &g).unwrap().clone();
            let bias = mb::nonlinear_effects(&model, &mut data, &q, &v, &g).unwrap().clone();
            let h = mb::crba(&model, &mut data, &q).unwrap();
            let expected = h * DVector::from_column_slice(&a) + bias;
            let err = max_abs_diff(tau.iter(), expected.iter());
            assert!(err < 1e-11 * (1.0 + tau.amax()), "{name}: {err:e}");
        }
    }
}

#[test]
fn aba_inverts_crba_and_rnea() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(16);
        for _ in 0..SAMPLES {
            let (q, v, tau) = state(&mut rng, nv);
            let ddq = mb::aba(&model, &mut data, &q, &v, &tau, &g).unwrap().clone();
            let bias = mb::nonlinear_effects(&model, &mut data, &q, &v, &g).unwrap().clone();
            let h = mb::crba(&model, &mut data, &q).unwrap().clone();
            let solved = h
                .cholesky()
                .expect("H is positive definite")
                .solve(&(DVector::from_column_slice(&tau) - bias));
            let err = max_abs_diff(ddq.iter(), solved.iter());
            assert!(err < 1e-9 * (1.0 + solved.amax()), "{name}: {err:e}");
            // And RNEA of the result gives back τ.
            let back = mb::rnea(&model, &mut data, &q, &v, ddq.as_slice(), &g).unwrap();
            let err = max_abs_diff(back.iter(), tau.iter());
            assert!(err < 1e-9 * (1.0 + back.amax()), "{name}: RNEA(ABA(τ)) - τ = {err:e}");
        }
    }
}

/// `H(q + h e_k)` by central differences: `∂H/∂q_k`.
fn mass_matrix_derivatives(model: &Model, data: &mut Data, q: &[f64]) -> Vec<DMatrix<f64>> {
    let nv = model.nv();
    let h = 1e-6;
    (0..nv)
        .map(|k| {
            let e: Vec<f64> = (0..nv).map(|i| if i == k { 1.0 } else { 0.0 }).collect();
            let hp = mb::crba(model, data, &step(q, &e, h)).unwrap().clone();
            let hm = mb::crba(model, data, &step(q, &e, -h)).unwrap().clone();
            (hp - hm) / (2.0 * h)
        })
        .collect()
}

/// Passivity: with the Christoffel-symbol Coriolis matrix `C` built from finite differences of
/// CRBA, `C q̇` equals RNEA's velocity terms and `Ḣ - 2C` is skew-symmetric.
#[test]
fn coriolis_matrix_from_crba_matches_rnea_and_is_passive() {
    let zero_g = Vector3::zeros();
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(17);
        let (q, v, _) = state(&mut rng, nv);
        let dh = mass_matrix_derivatives(&model, &mut data, &q);
        let mut c = DMatrix::<f64>::zeros(nv, nv);
        let mut h_dot = DMatrix::<f64>::zeros(nv, nv);
        for k in 0..nv {
            h_dot += &dh[k] * v[k];
            for i in 0..nv {
                for j in 0..nv {
                    c[(i, j)] += 0.5 * (dh[k][(i, j)] + dh[j][(i, k)] - dh[i][(j, k)]) * v[k];
                }
            }
        }
        let coriolis = mb::nonlinear_effects(&model, &mut data, &q, &v, &zero_g).unwrap().clone();
        let cv: DVector<f64> = &c * DVector::from_column_slice(&v);
        let scale = 1.0 + coriolis.amax();
        let err = max_abs_diff(cv.iter(), coriolis.iter());
        assert!(err < 1e-6 * scale, "{name}: C q̇ vs RNEA: {err:e}");
        let n = &h_dot - &c * 2.0;
        let asym = (&n + n.transpose()).amax();
        assert!(asym < 1e-6 * scale, "{name}: Ḣ - 2C not skew: {asym:e}");
        // The same property without C: q̇ᵀ Ḣ q̇ = 2 q̇ᵀ h(q, q̇) (RNEA alone, no Christoffel sums).
        let vv = DVector::from_column_slice(&v);
        let lhs = vv.dot(&(&h_dot * &vv));
        let rhs = 2.0 * vv.dot(&coriolis);
        assert!((lhs - rhs).abs() < 1e-6 * (1.0 + lhs.abs()), "{name}: q̇ᵀḢq̇ = {lhs}, 2q̇ᵀh = {rhs}");
    }
}

#[test]
fn gravity_torque_is_the_gradient_of_potential_energy() {
    let g = Vector3::new(1.0, -2.0, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(18);
        let (q, _, _) = state(&mut rng, nv);
        let zeros = vec![0.0; nv];
        let tau_g = mb::rnea(&model, &mut data, &q, &zeros, &zeros, &g).unwrap().clone();
        for k in 0..nv {
            let e: Vec<f64> = (0..nv).map(|i| if i == k { 1.0 } else { 0.0 }).collect();
            let h = 1e-6;
            let dp = (mb::potential_energy(&model, &mut data, &step(&q, &e, h), &g).unwrap()
                - mb::potential_energy(&model, &mut data, &step(&q, &e, -h), &g).unwrap())
                / (2.0 * h);
            assert!(
                (dp - tau_g[k]).abs() < 1e-6 * (1.0 + dp.abs()),
                "{name}: joint {k}: {dp} vs {}",
                tau_g[k]
            );
        }
    }
}

/// `gravity_torques` from the composite inertias equals RNEA at rest, after either algorithm
/// that leaves them (so it is the gradient of the potential by the test above).
#[test]
fn gravity_torques_from_composite_inertias_equal_rnea_at_rest() {
    let g = Vector3::new(0.7, -1.3, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(23);
        for _ in 0..SAMPLES {
            let (q, v, _) = state(&mut rng, nv);
            let zeros = vec![0.0; nv];
            let expected = mb::rnea(&model, &mut data, &q, &zeros, &zeros, &g).unwrap().clone();
            let mut out = vec![f64::NAN; nv];
            mb::kinematics_and_dynamics(&model, &mut data, &q, &v, &g).unwrap();
            mb::gravity_torques(&model, &data, &g, &mut out).unwrap();
            let diff = max_abs_diff(&out, expected.as_slice());
            assert!(diff < 1e-12 * (1.0 + expected.amax()), "{name}: {diff:e}");
            mb::crba(&model, &mut data, &q).unwrap();
            mb::gravity_torques(&model, &data, &g, &mut out).unwrap();
            assert!(max_abs_diff(&out, expected.as_slice()) < 1e-12 * (1.0 + expected.amax()));
        }
        let mut short = vec![0.0; nv + 1];
        assert!(mb::gravity_torques(&model, &data, &g, &mut short).is_err(), "{name}");
    }
}

/// Free motion under gravity with zero torque conserves `KE + PE`; RK4 with step `dt` drifts
/// as `dt⁴`, so halving the step must shrink the drift about 16 times.
#[test]
fn free_motion_conserves_energy_to_integrator_accuracy() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut rng = Rng::new(19);
        let (q0, v0, _) = state(&mut rng, nv);
        let energy = |data: &mut Data, q: &[f64], v: &[f64]| {
            mb::kinetic_energy(&model, data, q, v).unwrap()
                + mb::potential_energy(&model, data, q, &g).unwrap()
        };
        let e0 = energy(&mut data, &q0, &v0);
        let drift = |dt: f64, data: &mut Data| {
            let (mut q, mut v) = (DVector::from_column_slice(&q0), DVector::from_column_slice(&v0));
            let tau = vec![0.0; nv];
            let mut f = |q: &DVector<f64>, v: &DVector<f64>| {
                mb::aba(&model, data, q.as_slice(), v.as_slice(), &tau, &g).unwrap().clone()
            };
            for _ in 0..(0.5 / dt).round() as usize {
                let (k1q, k1v) = (v.clone(), f(&q, &v));
                let (q2, v2) = (&q + &k1q * (dt / 2.0), &v + &k1v * (dt / 2.0));
                let (k2q, k2v) = (v2.clone(), f(&q2, &v2));
                let (q3, v3) = (&q + &k2q * (dt / 2.0), &v + &k2v * (dt / 2.0));
                let (k3q, k3v) = (v3.clone(), f(&q3, &v3));
                let (q4, v4) = (&q + &k3q * dt, &v + &k3v * dt);
                let (k4q, k4v) = (v4.clone(), f(&q4, &v4));
                q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
                v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
            }
            (q, v)
        };
        // The step resolves the model's fastest motion: 1 ms for links of ~0.01 kg m² and
        // more, shorter as sqrt of the smallest H_ii below that (the Allegro hand's gram-scale
        // links are ~100 times faster than the project's robots).
        let h_min = mb::crba(&model, &mut data, &q0).unwrap().diagonal().min();
        let dt = 1e-3 * (h_min / 1e-2).sqrt().min(1.0);
        let (q1, v1) = drift(dt, &mut data);
        let d1 = (energy(&mut data, q1.as_slice(), v1.as_slice()) - e0).abs();
        let (q2, v2) = drift(dt / 2.0, &mut data);
        let d2 = (energy(&mut data, q2.as_slice(), v2.as_slice()) - e0).abs();
        let scale = e0.abs() + mb::kinetic_energy(&model, &mut data, &q0, &v0).unwrap();
        assert!(d1 < 1e-7 * scale, "{name}: drift {d1:e} of {scale:e}");
        // Fourth order: unless both drifts are at round-off, the ratio is near 16.
        if d1 > 1e-12 * scale {
            assert!(d1 / d2 > 8.0, "{name}: drift ratio {} (want ~16 for RK4)", d1 / d2);
        }
    }
}

#[test]
fn kinematics_and_dynamics_equals_the_separate_algorithms() {
    let g = Vector3::new(0.3, -0.5, -9.81);
    for (name, model) in models() {
        let (nv, mut data) = (model.nv(), Data::new(&model));
        let mut fused = Data::new(&model);
        let mut rng = Rng::new(23);
        for _ in 0..SAMPLES {
            let (q, v, _) = state(&mut rng, nv);
            let (h, bias) = mb::kinematics_and_dynamics(&model, &mut fused, &q, &v, &g).unwrap();
            let err = max_abs_diff(h.iter(), mb::crba(&model, &mut data, &q).unwrap().iter());
            assert!(err < 1e-12, "{name}: H {err:e}");
            let expected = mb::nonlinear_effects(&model, &mut data, &q, &v, &g).unwrap();
            let err = max_abs_diff(bias.iter(), expected.iter());
            assert!(err < 1e-12, "{name}: h {err:e}");
            mb::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
            for i in 0..model.nbodies() {
                let pairs = [
                    (data.x_world[i].rotation, fused.x_world[i].rotation),
                    (data.x_parent[i].rotation, fused.x_parent[i].rotation),
                ];
                for (a, b) in pairs {
                    assert!(max_abs_diff(a.iter(), b.iter()) < 1e-12, "{name}: rotation {i}");
                }
                let vectors = [
                    (data.x_world[i].translation, fused.x_world[i].translation),
                    (data.x_parent[i].translation, fused.x_parent[i].translation),
                    (data.velocity[i].angular, fused.velocity[i].angular),
                    (data.velocity[i].linear, fused.velocity[i].linear),
                    (data.acceleration[i].angular, fused.acceleration[i].angular),
                    (data.acceleration[i].linear, fused.acceleration[i].linear),
                ];
                for (a, b) in vectors {
                    assert!(max_abs_diff(a.iter(), b.iter()) < 1e-12, "{name}: body {i}");
                }
            }
        }
    }
}

/// The tree factorization `H = Lᵀ L`: it reproduces `H`, `L` is lower triangular and zero off
/// the tree's pattern (a branch's rows never touch another branch's columns), its solves agree
/// with a dense Cholesky, and `|L⁻ᵀ b|² = bᵀ H⁻¹ b`.
#[test]
fn tree_factorization_of_the_mass_matrix() {
    let mut rng = Rng::new(31);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        for _ in 0..3 {
            let (q, _, b) = state(&mut rng, model.nv());
            mb::crba(&model, &mut data, &q).unwrap();
            mb::factor_mass_matrix(&model, &mut data).unwrap();
            let h = data.mass_matrix.clone();
            let l = mb::mass_factor_dense(&data);
            let scale = h.amax();
            assert!((l.transpose() * &l - &h).amax() < 1e-12 * scale, "{name}: LᵀL ≠ H");
            for i in 0..model.nv() {
                for j in i + 1..model.nv() {
                    assert_eq!(l[(i, j)], 0.0, "{name}: L not lower triangular");
                }
            }
            if !model.has_mimics() {
                // Coordinates on different branches: L_ij = 0 unless j supports i.
                for (i, ji) in model.joints.iter().enumerate() {
                    for (j, jj) in model.joints.iter().enumerate().take(i) {
                        if !model.supports(jj.body, ji.body) {
                            assert_eq!(l[(i, j)], 0.0, "{name}: fill-in across branches");
                        }
                    }
                }
            }
            let dense = h.clone().cholesky().expect("H is positive definite");
            let expected = dense.solve(&DVector::from_column_slice(&b));
            let mut x = b.clone();
            mb::mass_matrix_solve(&model, &data, &mut x).unwrap();
            let err = max_abs_diff(&x, expected.as_slice());
            assert!(err < 1e-9 * expected.amax().max(1.0), "{name}: H⁻¹ b off by {err:e}");
            let mut half = b.clone();
            mb::mass_factor_solve_transposed(&model, &data, &mut half).unwrap();
            let quad: f64 = half.iter().map(|y| y * y).sum();
            let want = DVector::from_column_slice(&b).dot(&expected);
            assert!((quad - want).abs() < 1e-9 * want.abs(), "{name}: |L⁻ᵀ b|² ≠ bᵀH⁻¹b");
        }
    }
    // A matrix that is not positive definite is refused, naming the coordinate.
    let (_, model) = models().swap_remove(0);
    let mut data = Data::new(&model);
    mb::crba(&model, &mut data, &vec![0.0; model.nv()]).unwrap();
    data.mass_matrix[(0, 0)] = -1.0;
    assert!(matches!(
        mb::factor_mass_matrix(&model, &mut data),
        Err(mb::FactorError::NotPositiveDefinite(mb::NotPositiveDefinite { coordinate: 0, .. }))
    ));
    // The refused factor solves to NaN, not to numbers from the rows it did finish.
    let mut x = vec![1.0; model.nv()];
    mb::mass_matrix_solve(&model, &data, &mut x).unwrap();
    assert!(x.iter().all(|v| v.is_nan()), "{x:?}");
}
