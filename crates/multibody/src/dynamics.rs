//! Joint-space dynamics: CRBA, RNEA, ABA and energies (Featherstone, RBDA ch. 5-7).

use crate::kinematics::{
    forward_kinematics, joint_placement, place_body, project, propagate_velocity, subspace,
};
use crate::{Data, Model};
use nalgebra::{DMatrix, DVector, Vector3};
use spatial::{Force, Motion};

/// The spatial acceleration that stands in for gravity at the root: `a_0 = (0, -g)`.
#[inline]
fn root_acceleration(gravity: &Vector3<f64>) -> Motion {
    Motion::new(Vector3::zeros(), -gravity)
}

/// Placements `X_PB`, `X_WB` and world motion subspaces `s_i = X_WB S_i` of every body.
#[inline]
fn world_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.nq());
    for i in 0..model.nv() {
        place_body(model, data, i, q[i]);
        world_subspace(model, data, i);
    }
}

/// `s_i = X_WB S_i`; needs `X_WB`.
#[inline]
fn world_subspace(model: &Model, data: &mut Data, i: usize) {
    data.subspace_world[i] = data.x_world[i].act_motion(&subspace(&model.kinds[i], 1.0));
}

/// Mass matrix `H(q)` by the composite-rigid-body algorithm, both triangles filled.
///
/// In world coordinates (as Pinocchio's `Convention::WORLD`), so composite inertias add
/// without transforms: backward over the bodies, `I^c_i` is complete once all children are
/// added; then with `F = I^c_i s_i`, `H_ij = H_ji = s_jᵀ F` for `j` = `i` and its ancestors.
///
/// Fills `x_parent`, `x_world`, `subspace_world`, `composite` and `mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    world_kinematics(model, data, q);
    composite_mass_matrix(model, data);
    &data.mass_matrix
}

/// The CRBA passes of [`crba`] on the placements and world subspaces already in `data`.
fn composite_mass_matrix(model: &Model, data: &mut Data) {
    for i in 0..model.nv() {
        data.composite[i] = model.inertias[i].transformed(&data.x_world[i]);
    }
    // Entries of bodies on different branches stay zero.
    data.mass_matrix.as_mut_slice().fill(0.0);
    for i in (0..model.nv()).rev() {
        let f = data.composite[i].mul_motion(&data.subspace_world[i]);
        data.mass_matrix[(i, i)] = data.subspace_world[i].dot(&f);
        let mut j = i;
        while let Some(p) = model.parents[j] {
            j = p;
            let h_ij = data.subspace_world[j].dot(&f);
            data.mass_matrix[(i, j)] = h_ij;
            data.mass_matrix[(j, i)] = h_ij;
        }
        if let Some(p) = model.parents[i] {
            let ic = data.composite[i];
            data.composite[p] += ic;
        }
    }
}

/// Inverse dynamics by the recursive Newton-Euler algorithm: `τ = H q̈ + h(q, q̇)`, with
/// gravity `gravity` (world frame; zero to ignore it).
///
/// Forward: `v_i = X_iP v_P + S q̇`, `a_i = X_iP a_P + S q̈ + v_i × S q̇` with `a_0 = -g`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`. Backward: `τ_i = S_iᵀ f_i`, `f_P += X_Pi* f_i`.
///
/// Fills `x_parent`, `velocity`, `acceleration` (including `-g`), `force` and `tau`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    rnea_impl(model, data, q, v, Some(a), gravity)
}

/// The bias `h(q, q̇)`: RNEA with `q̈ = 0` (Coriolis, centrifugal and gravity terms).
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    rnea_impl(model, data, q, v, None, gravity)
}

fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    debug_assert!(q.len() == model.nq() && v.len() == model.nv());
    let a_root = root_acceleration(gravity);
    // Forward pass: placements, velocities, accelerations, body forces.
    for i in 0..model.nv() {
        let kind = &model.kinds[i];
        let x_PB = joint_placement(model, i, q[i]);
        let s_qd = subspace(kind, v[i]);
        let (v_P, a_P) = match model.parents[i] {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zeros(), a_root),
        };
        let v_B = x_PB.act_inv_motion(&v_P) + s_qd;
        let mut a_B = x_PB.act_inv_motion(&a_P) + v_B.cross(&s_qd);
        if let Some(a) = a {
            a_B += subspace(kind, a[i]);
        }
        let inertia = &model.inertias[i];
        data.force[i] = inertia.mul_motion(&a_B) + v_B.cross_force(&inertia.mul_motion(&v_B));
        data.x_parent[i] = x_PB;
        data.velocity[i] = v_B;
        data.acceleration[i] = a_B;
    }
    joint_torques(model, data);
    &data.tau
}

/// RNEA's backward pass on the body forces in `data.force`: `τ_i = S_iᵀ f_i`,
/// `f_P += X_Pi* f_i`.
fn joint_torques(model: &Model, data: &mut Data) {
    for i in (0..model.nv()).rev() {
        data.tau[i] = project(&model.kinds[i], &data.force[i]);
        if let Some(p) = model.parents[i] {
            let f_P = data.x_parent[i].act_force(&data.force[i]);
            data.force[p] += f_P;
        }
    }
}

/// Kinematics and joint-space dynamics at `(q, q̇)` on one set of placements (like
/// Pinocchio's `computeAllTerms`): what [`forward_kinematics_velocity`](crate::forward_kinematics_velocity),
/// [`crba`] and [`nonlinear_effects`] compute, with one forward pass instead of three.
///
/// Forward: `X_PB`, `X_WB`, `s_i = X_WB S_i`, `v_i`, the bias acceleration `a_i` (without
/// gravity, as `forward_kinematics_velocity`) and `f_i = I_i (a_i + X_BW a_0) + v_i ×* I_i v_i`,
/// where gravity enters linearly through `X_BW a_0 = (0, -R_WBᵀ g)` (RNEA's `a_0 = -g`).
/// Backward: RNEA's `τ = h(q, q̇)` and CRBA's `H(q)`.
///
/// Fills everything those three functions fill except `acceleration` holds the bias without
/// gravity; returns `(H, h)`.
pub fn kinematics_and_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    gravity: &Vector3<f64>,
) -> (&'d DMatrix<f64>, &'d DVector<f64>) {
    debug_assert!(q.len() == model.nq() && v.len() == model.nv());
    for i in 0..model.nv() {
        place_body(model, data, i, q[i]);
        world_subspace(model, data, i);
        propagate_velocity(model, data, i, v[i]);
        let gravity_B = Motion::new(Vector3::zeros(), -(data.x_world[i].rotation.tr_mul(gravity)));
        let (v_B, inertia) = (&data.velocity[i], &model.inertias[i]);
        data.force[i] = inertia.mul_motion(&(data.acceleration[i] + gravity_B))
            + v_B.cross_force(&inertia.mul_motion(v_B));
    }
    joint_torques(model, data);
    composite_mass_matrix(model, data);
    (&data.mass_matrix, &data.tau)
}

/// Forward dynamics by the articulated-body algorithm: `q̈` from `τ`, into `data.ddq`.
///
/// In world coordinates, so articulated inertias add without transforms. With `s_i` the
/// world motion subspace. Pass 1: `v_i = v_P + s q̇`, `c_i = v_i × s q̇`, `I^A_i = I_i`,
/// `p^A_i = v_i ×* I_i v_i`. Pass 2 (leaves to root): `U = I^A s`, `D = sᵀ U`,
/// `u = τ - sᵀ p^A`, `I^A_P += I^A - U Uᵀ / D`, `p^A_P += p^A + I^a c + U u / D`. Pass 3:
/// `a_i = a_P + c_i` with `a_0 = -g`, `q̈_i = (u_i - Uᵀ a_i) / D_i`, `a_i += s q̈_i`.
///
/// Fills `x_parent`, `x_world`, `subspace_world`, the articulated quantities and `ddq`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    debug_assert!(v.len() == model.nv() && tau.len() == model.nv());
    world_kinematics(model, data, q);
    // Pass 1.
    for i in 0..model.nv() {
        let s_qd = data.subspace_world[i] * v[i];
        let v_i = match model.parents[i] {
            Some(p) => data.aba_v[p] + s_qd,
            None => s_qd,
        };
        let inertia = model.inertias[i].transformed(&data.x_world[i]);
        data.aba_v[i] = v_i;
        data.aba_c[i] = v_i.cross(&s_qd);
        data.articulated[i] = inertia.to_matrix6();
        data.articulated_bias[i] = v_i.cross_force(&inertia.mul_motion(&v_i));
    }
    // Pass 2.
    for i in (0..model.nv()).rev() {
        let s = data.subspace_world[i].to_vector6();
        let u_vec = data.articulated[i] * s;
        let d = s.dot(&u_vec);
        let u = tau[i] - data.subspace_world[i].dot(&data.articulated_bias[i]);
        data.aba_u_vec[i] = u_vec;
        data.aba_d[i] = d;
        data.aba_u[i] = u;
        if let Some(p) = model.parents[i] {
            let ia = data.articulated[i] - u_vec * (u_vec.transpose() / d);
            let pa = data.articulated_bias[i].to_vector6()
                + ia * data.aba_c[i].to_vector6()
                + u_vec * (u / d);
            data.articulated[p] += ia;
            data.articulated_bias[p] += Force::from_vector6(&pa);
        }
    }
    // Pass 3.
    let a_root = root_acceleration(gravity);
    for i in 0..model.nv() {
        let a_P = match model.parents[i] {
            Some(p) => data.aba_a[p],
            None => a_root,
        };
        let a_i = a_P + data.aba_c[i];
        let u_vec = Force::from_vector6(&data.aba_u_vec[i]);
        let qdd = (data.aba_u[i] - a_i.dot(&u_vec)) / data.aba_d[i];
        data.ddq[i] = qdd;
        data.aba_a[i] = a_i + data.subspace_world[i] * qdd;
    }
    &data.ddq
}

/// Kinetic energy `½ q̇ᵀ H q̇ = Σ ½ v_iᵀ I_i v_i`. Computes the body velocities.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> f64 {
    crate::forward_kinematics_velocity(model, data, q, v);
    (0..model.nv()).map(|i| model.inertias[i].kinetic_energy(&data.velocity[i])).sum()
}

/// Potential energy of the bodies in the uniform field `gravity`: `-gᵀ Σ m_i p_WCi`.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64], gravity: &Vector3<f64>) -> f64 {
    forward_kinematics(model, data, q);
    (0..model.nv())
        .map(|i| {
            let (x_WB, inertia) = (&data.x_world[i], &model.inertias[i]);
            let mass_times_com_W =
                x_WB.rotation * inertia.first_moment + x_WB.translation * inertia.mass;
            -gravity.dot(&mass_times_com_W)
        })
        .sum()
}
