//! Joint-space dynamics: CRBA, RNEA, ABA and energies (Featherstone, RBDA ch. 5-7).
//!
//! Every pass runs over bodies; coordinates enter through each body's joint value
//! `m_b q[c_b] + o_b` and rate `m_b q̇[c_b]` (mimic joints: `m_b`, `o_b` from the URDF;
//! otherwise 1 and 0). Joint-space results are the bodies' ones mapped by `G` (`G[b, c_b] =
//! m_b`): `τ = Gᵀ τ_bodies`, `H = Gᵀ H_bodies G`.

use crate::error::{ForwardError, SizeError, check_size};
use crate::kinematics::{
    body_q, body_rate, check_q, forward_kinematics, joint_placement, place_body, project,
    propagate_velocity, subspace,
};
use crate::{Data, Model};
use nalgebra::{DMatrix, DVector, Vector3};
use softgrasp_spatial::{Force, Motion};

/// The spatial acceleration that stands in for gravity at the root: `a_0 = (0, -g)`.
#[inline]
fn root_acceleration(gravity: &Vector3<f64>) -> Motion {
    Motion::new(Vector3::zeros(), -gravity)
}

/// `data` made for `model`, `q` of length nq and `v` of length nv.
#[inline]
fn check_qv(model: &Model, data: &Data, q: &[f64], v: &[f64]) -> Result<(), SizeError> {
    check_q(model, data, q)?;
    check_size("v", model.nv(), v.len())
}

/// Placements `X_PB`, `X_WB` and world motion subspaces `s_i = X_WB S_i` of every body.
#[inline]
fn world_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 0..model.nbodies() {
        place_body(model, data, i, body_q(model, i, q));
        world_subspace(model, data, i);
    }
}

/// `s_i = X_WB S_i` (per unit rate of the joint itself); needs `X_WB`.
#[inline]
fn world_subspace(model: &Model, data: &mut Data, i: usize) {
    data.subspace_world[i] = data.x_world[i].act_motion(&subspace(&model.kinds[i], 1.0));
}

/// Mass matrix `H(q)` by the composite-rigid-body algorithm, both triangles filled.
///
/// In world coordinates (as Pinocchio's `Convention::WORLD`), so composite inertias add
/// without transforms: backward over the bodies, `I^c_i` is complete once all children are
/// added; then with `F = I^c_i s_i`, body `i` and each ancestor `j` add `m_i m_j s_jᵀ F` to
/// `H[c_i, c_j]` and `H[c_j, c_i]` (`H_ij = H_ji = s_jᵀ F` without mimic joints).
///
/// Fills `x_parent`, `x_world`, `subspace_world`, `composite` and `mass_matrix`.
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, SizeError> {
    check_q(model, data, q)?;
    world_kinematics(model, data, q);
    composite_mass_matrix(model, data);
    Ok(&data.mass_matrix)
}

/// The CRBA passes of [`crba`] on the placements and world subspaces already in `data`.
fn composite_mass_matrix(model: &Model, data: &mut Data) {
    for i in 0..model.nbodies() {
        data.composite[i] = model.inertias[i].transformed(&data.x_world[i]);
    }
    // Entries of bodies on different branches stay zero.
    data.mass_matrix.as_mut_slice().fill(0.0);
    let mimics = model.has_mimics();
    for i in (0..model.nbodies()).rev() {
        let f = data.composite[i].mul_motion(&data.subspace_world[i]);
        if mimics {
            let (c_i, m_i) = (model.coordinates[i], model.multipliers[i]);
            data.mass_matrix[(c_i, c_i)] += m_i * m_i * data.subspace_world[i].dot(&f);
            let mut j = i;
            while let Some(p) = model.parents[j] {
                j = p.0;
                let (c_j, m_j) = (model.coordinates[j], model.multipliers[j]);
                let h_ij = m_i * m_j * data.subspace_world[j].dot(&f);
                // With c_i == c_j (a mimic below its master) both land on the diagonal.
                data.mass_matrix[(c_i, c_j)] += h_ij;
                data.mass_matrix[(c_j, c_i)] += h_ij;
            }
        } else {
            // Body i is coordinate i: each entry is written once.
            data.mass_matrix[(i, i)] = data.subspace_world[i].dot(&f);
            let mut j = i;
            while let Some(p) = model.parents[j] {
                j = p.0;
                let h_ij = data.subspace_world[j].dot(&f);
                data.mass_matrix[(i, j)] = h_ij;
                data.mass_matrix[(j, i)] = h_ij;
            }
        }
        if let Some(p) = model.parents[i] {
            let ic = data.composite[i];
            data.composite[p.0] += ic;
        }
    }
}

/// Inverse dynamics by the recursive Newton-Euler algorithm: `τ = H q̈ + h(q, q̇)`, with
/// gravity `gravity` (world frame; zero to ignore it).
///
/// Forward: `v_i = X_iP v_P + S q̇_i`, `a_i = X_iP a_P + S q̈_i + v_i × S q̇_i` with
/// `a_0 = -g`, `f_i = I_i a_i + v_i ×* I_i v_i`. Backward: `τ[c_i] += m_i S_iᵀ f_i`,
/// `f_P += X_Pi* f_i`.
///
/// Fills `x_parent`, `velocity`, `acceleration` (including `-g`), `force` and `tau`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    gravity: &Vector3<f64>,
) -> Result<&'d DVector<f64>, SizeError> {
    check_qv(model, data, q, v)?;
    check_size("a", model.nv(), a.len())?;
    Ok(rnea_impl(model, data, q, v, Some(a), gravity))
}

/// The bias `h(q, q̇)`: RNEA with `q̈ = 0` (Coriolis, centrifugal and gravity terms).
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    gravity: &Vector3<f64>,
) -> Result<&'d DVector<f64>, SizeError> {
    check_qv(model, data, q, v)?;
    Ok(rnea_impl(model, data, q, v, None, gravity))
}

/// RNEA on checked sizes.
fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
    gravity: &Vector3<f64>,
) -> &'d DVector<f64> {
    let a_root = root_acceleration(gravity);
    // Forward pass: placements, velocities, accelerations, body forces.
    for i in 0..model.nbodies() {
        let kind = &model.kinds[i];
        let x_PB = joint_placement(model, i, body_q(model, i, q));
        let s_qd = subspace(kind, body_rate(model, i, v));
        let (v_P, a_P) = match model.parents[i] {
            Some(p) => (data.velocity[p.0], data.acceleration[p.0]),
            None => (Motion::zeros(), a_root),
        };
        let v_B = x_PB.act_inv_motion(&v_P) + s_qd;
        let mut a_B = x_PB.act_inv_motion(&a_P) + v_B.cross(&s_qd);
        if let Some(a) = a {
            a_B += subspace(kind, body_rate(model, i, a));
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

/// RNEA's backward pass on the body forces in `data.force`: `τ[c_i] += m_i S_iᵀ f_i`,
/// `f_P += X_Pi* f_i`.
fn joint_torques(model: &Model, data: &mut Data) {
    if model.has_mimics() {
        data.tau.fill(0.0);
    }
    for i in (0..model.nbodies()).rev() {
        let tau_i = model.multipliers[i] * project(&model.kinds[i], &data.force[i]);
        let c = model.coordinates[i];
        // Without mimic joints each coordinate has one body: assign, no zero-fill needed.
        if model.has_mimics() {
            data.tau[c] += tau_i;
        } else {
            data.tau[c] = tau_i;
        }
        if let Some(p) = model.parents[i] {
            let f_P = data.x_parent[i].act_force(&data.force[i]);
            data.force[p.0] += f_P;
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
) -> Result<(&'d DMatrix<f64>, &'d DVector<f64>), SizeError> {
    check_qv(model, data, q, v)?;
    for i in 0..model.nbodies() {
        place_body(model, data, i, body_q(model, i, q));
        world_subspace(model, data, i);
        propagate_velocity(model, data, i, body_rate(model, i, v));
        let gravity_B = Motion::new(Vector3::zeros(), -(data.x_world[i].rotation.tr_mul(gravity)));
        let (v_B, inertia) = (&data.velocity[i], &model.inertias[i]);
        data.force[i] = inertia.mul_motion(&(data.acceleration[i] + gravity_B))
            + v_B.cross_force(&inertia.mul_motion(v_B));
    }
    joint_torques(model, data);
    composite_mass_matrix(model, data);
    Ok((&data.mass_matrix, &data.tau))
}

/// Gravity torques `g(q) = ∂V/∂q`, the gravity part of the bias `h` (what [`rnea`] gives at
/// `q̇ = q̈ = 0`), into `out` (length nv), from the world-frame composite inertias and motion
/// subspaces [`crba`] or [`kinematics_and_dynamics`] left in `data`; no kinematics of its own.
///
/// The subtree of body `i` (mass `M_i`, first moment `h_i = M_i c_i` in world coordinates)
/// feels the gravity wrench `W_i = (h_i × g, M_i g)` about the world origin, so
/// `g[c_i] -= m_i s_iᵀ W_i` with `s_i` the body's world motion subspace and `m_i` its mimic
/// multiplier. Errors: a `data` or `out` of another size.
pub fn gravity_torques(
    model: &Model,
    data: &Data,
    gravity: &Vector3<f64>,
    out: &mut [f64],
) -> Result<(), SizeError> {
    data.check(model)?;
    check_size("out", model.nv(), out.len())?;
    out.fill(0.0);
    for i in 0..model.nbodies() {
        let subtree = &data.composite[i];
        let wrench = Force::new(subtree.first_moment.cross(gravity), gravity * subtree.mass);
        out[model.coordinates[i]] -= model.multipliers[i] * data.subspace_world[i].dot(&wrench);
    }
    Ok(())
}

/// Forward dynamics: `q̈` from `τ`, into `data.ddq`.
///
/// Without mimic joints, by the articulated-body algorithm in world coordinates, so
/// articulated inertias add without transforms. With `s_i` the world motion subspace.
/// Pass 1: `v_i = v_P + s q̇`, `c_i = v_i × s q̇`, `I^A_i = I_i`, `p^A_i = v_i ×* I_i v_i`.
/// Pass 2 (leaves to root): `U = I^A s`, `D = sᵀ U`, `u = τ - sᵀ p^A`,
/// `I^A_P += I^A - U Uᵀ / D`, `p^A_P += p^A + I^a c + U u / D`. Pass 3: `a_i = a_P + c_i`
/// with `a_0 = -g`, `q̈_i = (u_i - Uᵀ a_i) / D_i`, `a_i += s q̈_i`.
/// Fills `x_parent`, `x_world`, `subspace_world`, the articulated quantities and `ddq`.
///
/// With mimic joints (one coordinate drives several bodies, which the recursion above cannot
/// express), by solving `H q̈ = τ - h` with [`nonlinear_effects`], [`crba`] and a Cholesky
/// factorization of `H` in preallocated storage: O(n³) instead of O(n), no allocation; fills
/// what those two fill. A singular `H` gives non-finite `q̈`, as a zero `D` does in the
/// recursion; a model with a joint that moves no mass ([`Model::massless`]) is refused.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) -> Result<&'d DVector<f64>, ForwardError> {
    model.check_invertible_mass_matrix()?;
    check_qv(model, data, q, v)?;
    check_size("tau", model.nv(), tau.len())?;
    if model.has_mimics() {
        aba_by_cholesky(model, data, q, v, tau, gravity);
    } else {
        aba_recursive(model, data, q, v, tau, gravity);
    }
    Ok(&data.ddq)
}

/// `H q̈ = τ - h` by the factorization of [`crate::factor_mass_matrix`] (dense with mimic
/// joints); a singular `H` gives non-finite `q̈`.
fn aba_by_cholesky(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) {
    rnea_impl(model, data, q, v, None, gravity);
    for (ddq, (t, h)) in data.ddq.iter_mut().zip(tau.iter().zip(data.tau.iter())) {
        *ddq = t - h;
    }
    world_kinematics(model, data, q);
    composite_mass_matrix(model, data);
    if crate::factor_mass_matrix(model, data).is_err() {
        data.ddq.fill(f64::NAN);
        return;
    }
    let mut ddq = std::mem::take(&mut data.ddq);
    // Sizes are the model's: the solve cannot fail.
    let _ = crate::mass_matrix_solve(model, data, ddq.as_mut_slice());
    data.ddq = ddq;
}

/// The articulated-body recursion on a model without mimic joints (body `i` = coordinate `i`).
fn aba_recursive(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) {
    world_kinematics(model, data, q);
    // Pass 1.
    for i in 0..model.nbodies() {
        let s_qd = data.subspace_world[i] * v[i];
        let v_i = match model.parents[i] {
            Some(p) => data.aba_v[p.0] + s_qd,
            None => s_qd,
        };
        let inertia = model.inertias[i].transformed(&data.x_world[i]);
        data.aba_v[i] = v_i;
        data.aba_c[i] = v_i.cross(&s_qd);
        data.articulated[i] = inertia.to_matrix6();
        data.articulated_bias[i] = v_i.cross_force(&inertia.mul_motion(&v_i));
    }
    // Pass 2.
    for i in (0..model.nbodies()).rev() {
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
            data.articulated[p.0] += ia;
            data.articulated_bias[p.0] += Force::from_vector6(&pa);
        }
    }
    // Pass 3.
    let a_root = root_acceleration(gravity);
    for i in 0..model.nbodies() {
        let a_P = match model.parents[i] {
            Some(p) => data.aba_a[p.0],
            None => a_root,
        };
        let a_i = a_P + data.aba_c[i];
        let u_vec = Force::from_vector6(&data.aba_u_vec[i]);
        let qdd = (data.aba_u[i] - a_i.dot(&u_vec)) / data.aba_d[i];
        data.ddq[i] = qdd;
        data.aba_a[i] = a_i + data.subspace_world[i] * qdd;
    }
}

/// Kinetic energy `½ q̇ᵀ H q̇ = Σ ½ v_iᵀ I_i v_i`. Computes the body velocities.
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<f64, SizeError> {
    crate::forward_kinematics_velocity(model, data, q, v)?;
    Ok((0..model.nbodies()).map(|i| model.inertias[i].kinetic_energy(&data.velocity[i])).sum())
}

/// Potential energy of the bodies in the uniform field `gravity`: forward kinematics, then
/// [`gravity_potential`].
pub fn potential_energy(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    gravity: &Vector3<f64>,
) -> Result<f64, SizeError> {
    forward_kinematics(model, data, q)?;
    gravity_potential(model, data, gravity)
}

/// Potential energy `-gᵀ Σ m_b p_WCb` over every body (mimic ones included) from the
/// placements `data.x_world` already computed (by any algorithm that fills them: forward
/// kinematics, CRBA, ABA, [`kinematics_and_dynamics`]); no kinematics of its own. Errors: a
/// `data` made for another model.
pub fn gravity_potential(
    model: &Model,
    data: &Data,
    gravity: &Vector3<f64>,
) -> Result<f64, SizeError> {
    check_size("data", model.nbodies(), data.x_world.len())?;
    Ok((0..model.nbodies())
        .map(|i| {
            let (x_WB, inertia) = (&data.x_world[i], &model.inertias[i]);
            let mass_times_com_W =
                x_WB.rotation * inertia.first_moment + x_WB.translation * inertia.mass;
            -gravity.dot(&mass_times_com_W)
        })
        .sum())
}
