//! Joint-space dynamics: CRBA, RNEA, ABA and energies (Featherstone, RBDA ch. 5-7).

use crate::kinematics::{forward_kinematics, joint_placement, project, subspace};
use crate::{Data, JointKind, Model};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use spatial::{Force, Motion, articulated};

/// The spatial acceleration that stands in for gravity at the root: `a_0 = (0, -g)`.
#[inline]
fn root_acceleration(gravity: &Vector3<f64>) -> Motion {
    Motion::new(Vector3::zeros(), -gravity)
}

/// Mass matrix `H(q)` by the composite-rigid-body algorithm, both triangles filled.
///
/// Backward over the bodies: `I^c_i` is complete once all children are added; then
/// `H_ii = S_iᵀ I^c_i S_i` and, carrying `F = I^c_i S_i` down the ancestors `j`,
/// `H_ij = H_ji = S_jᵀ F`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    data.composite.copy_from_slice(&model.inertias);
    // Entries of bodies on different branches stay zero.
    data.mass_matrix.fill(0.0);
    for i in (0..model.nv()).rev() {
        let mut f = data.composite[i].mul_motion(&subspace(&model.kinds[i], 1.0));
        data.mass_matrix[(i, i)] = project(&model.kinds[i], &f);
        let mut j = i;
        while let Some(p) = model.parents[j] {
            f = data.x_parent[j].act_force(&f);
            j = p;
            let h_ij = project(&model.kinds[j], &f);
            data.mass_matrix[(i, j)] = h_ij;
            data.mass_matrix[(j, i)] = h_ij;
        }
        if let Some(p) = model.parents[i] {
            let ic = data.composite[i].transformed(&data.x_parent[i]);
            data.composite[p] += ic;
        }
    }
    &data.mass_matrix
}

/// Inverse dynamics by the recursive Newton-Euler algorithm: `τ = H q̈ + h(q, q̇)`, with
/// gravity `gravity` (world frame; zero to ignore it).
///
/// Forward: `v_i = X_iP v_P + S q̇`, `a_i = X_iP a_P + S q̈ + v_i × S q̇` with `a_0 = -g`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`. Backward: `τ_i = S_iᵀ f_i`, `f_P += X_Pi* f_i`.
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
        let (v_P, a_P, x_WP) = match model.parents[i] {
            Some(p) => (data.velocity[p], data.acceleration[p], data.x_world[p]),
            None => (Motion::zeros(), a_root, spatial::Transform::identity()),
        };
        let v_B = x_PB.act_inv_motion(&v_P) + s_qd;
        let mut a_B = x_PB.act_inv_motion(&a_P) + v_B.cross(&s_qd);
        if let Some(a) = a {
            a_B += subspace(kind, a[i]);
        }
        let inertia = &model.inertias[i];
        data.force[i] = inertia.mul_motion(&a_B) + v_B.cross_force(&inertia.mul_motion(&v_B));
        data.x_parent[i] = x_PB;
        data.x_world[i] = x_WP * x_PB;
        data.velocity[i] = v_B;
        data.acceleration[i] = a_B;
    }
    // Backward pass: joint torques, forces carried to the parents.
    for i in (0..model.nv()).rev() {
        data.tau[i] = project(&model.kinds[i], &data.force[i]);
        if let Some(p) = model.parents[i] {
            let f_P = data.x_parent[i].act_force(&data.force[i]);
            data.force[p] += f_P;
        }
    }
    &data.tau
}

/// The 6-vector `I S` of an articulated inertia and a joint axis.
#[inline]
fn inertia_times_subspace(ia: &nalgebra::Matrix6<f64>, kind: &JointKind) -> Vector6<f64> {
    match kind {
        JointKind::Revolute { axis } => ia.fixed_view::<6, 3>(0, 0) * axis,
        JointKind::Prismatic { axis } => ia.fixed_view::<6, 3>(0, 3) * axis,
    }
}

/// Forward dynamics by the articulated-body algorithm: `q̈` from `τ`, into `data.ddq`.
///
/// Pass 1: velocities, velocity-product accelerations `c_i = v_i × S q̇`, bias forces
/// `p_i = v_i ×* I_i v_i`. Pass 2 (leaves to root): `U = I^A S`, `D = Sᵀ U`, `u = τ - Sᵀ p^A`,
/// `I^a = I^A - U Uᵀ / D`, `p^a = p^A + I^a c + U u / D`, both carried to the parent. Pass 3:
/// `a_i = X_iP a_P + c_i`, `q̈_i = (u_i - Uᵀ a_i) / D_i`, `a_i += S q̈_i`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    debug_assert!(q.len() == model.nq() && v.len() == model.nv() && tau.len() == model.nv());
    // Pass 1.
    for i in 0..model.nv() {
        let x_PB = joint_placement(model, i, q[i]);
        let s_qd = subspace(&model.kinds[i], v[i]);
        let (v_B, x_WP) = match model.parents[i] {
            Some(p) => (x_PB.act_inv_motion(&data.velocity[p]) + s_qd, data.x_world[p]),
            None => (s_qd, spatial::Transform::identity()),
        };
        let inertia = &model.inertias[i];
        data.aba_c[i] = v_B.cross(&s_qd);
        data.articulated[i] = inertia.to_matrix6();
        data.articulated_bias[i] = v_B.cross_force(&inertia.mul_motion(&v_B));
        data.x_parent[i] = x_PB;
        data.x_world[i] = x_WP * x_PB;
        data.velocity[i] = v_B;
    }
    // Pass 2.
    for i in (0..model.nv()).rev() {
        let kind = &model.kinds[i];
        let u_vec = inertia_times_subspace(&data.articulated[i], kind);
        let d = project(kind, &Force::from_vector6(&u_vec));
        let u = tau[i] - project(kind, &data.articulated_bias[i]);
        data.aba_u_vec[i] = u_vec;
        data.aba_d[i] = d;
        data.aba_u[i] = u;
        if let Some(p) = model.parents[i] {
            let ia = data.articulated[i] - u_vec * (u_vec.transpose() / d);
            let pa = data.articulated_bias[i].to_vector6()
                + ia * data.aba_c[i].to_vector6()
                + u_vec * (u / d);
            let x_PB = &data.x_parent[i];
            data.articulated[p] += articulated::transformed(&ia, x_PB);
            let pa_P = x_PB.act_force(&Force::from_vector6(&pa));
            data.articulated_bias[p] += pa_P;
        }
    }
    // Pass 3.
    let a_root = root_acceleration(gravity);
    for i in 0..model.nv() {
        let a_P = match model.parents[i] {
            Some(p) => data.acceleration[p],
            None => a_root,
        };
        let a_B = data.x_parent[i].act_inv_motion(&a_P) + data.aba_c[i];
        let u_vec = Force::from_vector6(&data.aba_u_vec[i]);
        let qdd = (data.aba_u[i] - a_B.dot(&u_vec)) / data.aba_d[i];
        data.ddq[i] = qdd;
        data.acceleration[i] = a_B + subspace(&model.kinds[i], qdd);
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
