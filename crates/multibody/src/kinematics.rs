//! Forward kinematics, body velocities and bias accelerations, and Jacobians of points fixed on
//! links, all world-aligned (the paper's `x_0i`, `J_0i`, `J_Ωi` and `J̇ q̇`).

use crate::error::{SizeError, check_size};
use crate::model::JointMotion;
use crate::{BodyId, Data, FrameId, JointKind, Model};
use nalgebra::{Matrix3, Matrix3xX, Vector3};
use softgrasp_spatial::{Force, Motion, Transform};

/// Motion subspace of a joint times a rate: `S s`.
#[inline]
pub(crate) fn subspace(kind: &JointKind, s: f64) -> Motion {
    match kind {
        JointKind::Revolute { axis } => Motion::new(axis * s, Vector3::zeros()),
        JointKind::Prismatic { axis } => Motion::new(Vector3::zeros(), axis * s),
    }
}

/// The joint coordinate of a force: `Sᵀ f`.
#[inline]
pub(crate) fn project(kind: &JointKind, f: &Force) -> f64 {
    match kind {
        JointKind::Revolute { axis } => axis.dot(&f.angular),
        JointKind::Prismatic { axis } => axis.dot(&f.linear),
    }
}

/// `X_PB(q_i) = X_PJ X_J(q_i)`: body `i`'s placement in its parent.
#[inline]
pub(crate) fn joint_placement(model: &Model, i: usize, q_i: f64) -> Transform {
    let x_PJ = &model.x_parent_joint[i];
    let r = &x_PJ.rotation;
    let (a0, a1, a2) = (r.column(0), r.column(1), r.column(2));
    let rotated =
        |c0, c1, c2| Transform::new(Matrix3::from_columns(&[c0, c1, c2]), x_PJ.translation);
    match &model.motions[i] {
        // R_PJ Rx(q): columns (a0, c a1 + s a2, c a2 - s a1), and likewise about y and z.
        JointMotion::RevoluteX => {
            let (s, c) = q_i.sin_cos();
            rotated(a0.into(), a1 * c + a2 * s, a2 * c - a1 * s)
        }
        JointMotion::RevoluteY => {
            let (s, c) = q_i.sin_cos();
            rotated(a0 * c - a2 * s, a1.into(), a0 * s + a2 * c)
        }
        JointMotion::RevoluteZ => {
            let (s, c) = q_i.sin_cos();
            rotated(a0 * c + a1 * s, a1 * c - a0 * s, a2.into())
        }
        // Rodrigues: R_J = 1 + s [a]x + (1 - c) [a]x².
        JointMotion::Revolute { k, k2 } => {
            let (s, c) = q_i.sin_cos();
            Transform::new(r * (Matrix3::identity() + k * s + k2 * (1.0 - c)), x_PJ.translation)
        }
        JointMotion::Prismatic { axis } => Transform::new(*r, x_PJ.translation + r * (axis * q_i)),
    }
}

/// Body `i`'s joint value `multiplier · q[coordinate] + offset` (exactly `q[i]` without
/// mimic joints).
#[inline]
pub(crate) fn body_q(model: &Model, i: usize, q: &[f64]) -> f64 {
    model.multipliers[i] * q[model.coordinates[i]] + model.offsets[i]
}

/// Body `i`'s joint rate `multiplier · v[coordinate]` (also for accelerations).
#[inline]
pub(crate) fn body_rate(model: &Model, i: usize, v: &[f64]) -> f64 {
    model.multipliers[i] * v[model.coordinates[i]]
}

/// `data` made for `model` and `q` of length nq.
#[inline]
pub(crate) fn check_q(model: &Model, data: &Data, q: &[f64]) -> Result<(), SizeError> {
    data.check(model)?;
    check_size("q", model.nq(), q.len())
}

/// Placements of every body: `data.x_parent` and `data.x_world`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), SizeError> {
    check_q(model, data, q)?;
    for i in 0..model.nbodies() {
        place_body(model, data, i, body_q(model, i, q));
    }
    Ok(())
}

/// Body `i`'s placements `X_PB(q_i)` and `X_WB = X_WP X_PB`; needs its parent's `X_WP`.
#[inline]
pub(crate) fn place_body(model: &Model, data: &mut Data, i: usize, q_i: f64) {
    let x_PB = joint_placement(model, i, q_i);
    data.x_parent[i] = x_PB;
    data.x_world[i] = match model.parents[i] {
        Some(p) => data.x_world[p.0] * x_PB,
        None => x_PB,
    };
}

/// Body `i`'s velocity `v_B = X_BP v_P + S q̇_i` and bias acceleration
/// `a_B = X_BP a_P + v_B × S q̇_i` (`q̈ = 0`, no gravity); needs `X_PB` and its parent's.
#[inline]
pub(crate) fn propagate_velocity(model: &Model, data: &mut Data, i: usize, qd_i: f64) {
    let s_qd = subspace(&model.kinds[i], qd_i);
    let x_PB = &data.x_parent[i];
    let (v_B, a_B) = match model.parents[i] {
        Some(p) => {
            let v_B = x_PB.act_inv_motion(&data.velocity[p.0]) + s_qd;
            (v_B, x_PB.act_inv_motion(&data.acceleration[p.0]) + v_B.cross(&s_qd))
        }
        None => (s_qd, Motion::zeros()),
    };
    data.velocity[i] = v_B;
    data.acceleration[i] = a_B;
}

/// Placements, body velocities `v_B` and bias accelerations `a_B` (the spatial acceleration
/// at `q̈ = 0`, without gravity), in body coordinates:
/// `v_B = X_BP v_P + S q̇`, `a_B = X_BP a_P + v_B × S q̇`.
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<(), SizeError> {
    check_size("v", model.nv(), v.len())?;
    forward_kinematics(model, data, q)?;
    for i in 0..model.nbodies() {
        propagate_velocity(model, data, i, body_rate(model, i, v));
    }
    Ok(())
}

/// A point `p_FP_F` of frame `frame`, in body coordinates, and the frame's body.
#[inline]
fn point_on_body(
    model: &Model,
    frame: FrameId,
    p_FP_F: &Vector3<f64>,
) -> (Option<BodyId>, Vector3<f64>) {
    let f = model.frame(frame);
    (f.body, f.x_BF.act_point(p_FP_F))
}

/// World placement `X_WF` of a frame. Needs [`forward_kinematics`].
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Transform {
    let f = model.frame(frame);
    match f.body {
        Some(b) => data.x_world[b.0] * f.x_BF,
        None => f.x_BF,
    }
}

/// World-aligned Jacobian of the point `P` fixed on `frame` at `p_FP_F` (3 x nv each):
/// `jac_linear` maps `q̇` to the velocity of `P` (`J_0i`), `jac_angular` to the angular
/// velocity of the link (`J_Ωi`). Each supporting joint `j` adds `m_j (a_j × (p_WP - p_WJ),
/// a_j)` (revolute) or `m_j (a_j, 0)` (prismatic) to the column of its coordinate, `m_j` its
/// mimic multiplier (1 for an independent joint); other columns are zero. Needs
/// [`forward_kinematics`].
pub fn point_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    p_FP_F: &Vector3<f64>,
    jac_linear: &mut Matrix3xX<f64>,
    jac_angular: &mut Matrix3xX<f64>,
) -> Result<(), SizeError> {
    data.check(model)?;
    check_size("jac_linear", model.nv(), jac_linear.ncols())?;
    check_size("jac_angular", model.nv(), jac_angular.ncols())?;
    jac_linear.as_mut_slice().fill(0.0);
    jac_angular.as_mut_slice().fill(0.0);
    let (body, p_BP) = point_on_body(model, frame, p_FP_F);
    let Some(b) = body else { return Ok(()) };
    let p_WP = data.x_world[b.0].act_point(&p_BP);
    let mut j = Some(b);
    while let Some(BodyId(i)) = j {
        let x_WJ = &data.x_world[i];
        let (c, m) = (model.coordinates[i], model.multipliers[i]);
        match &model.kinds[i] {
            JointKind::Revolute { axis } => {
                let a_W = x_WJ.rotation * (axis * m);
                let mut col = jac_linear.column_mut(c);
                col += a_W.cross(&(p_WP - x_WJ.translation));
                let mut col = jac_angular.column_mut(c);
                col += a_W;
            }
            JointKind::Prismatic { axis } => {
                let mut col = jac_linear.column_mut(c);
                col += x_WJ.rotation * (axis * m);
            }
        }
        j = model.parents[i];
    }
    Ok(())
}

/// World velocity of the point `P` fixed on `frame` at `p_FP_F`, and the link's angular
/// velocity: `(J_0 q̇, J_Ω q̇)`. Needs [`forward_kinematics_velocity`].
pub fn point_velocity(
    model: &Model,
    data: &Data,
    frame: FrameId,
    p_FP_F: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (body, p_BP) = point_on_body(model, frame, p_FP_F);
    let Some(b) = body else { return (Vector3::zeros(), Vector3::zeros()) };
    let (r_WB, v_B) = (&data.x_world[b.0].rotation, &data.velocity[b.0]);
    (r_WB * (v_B.linear + v_B.angular.cross(&p_BP)), r_WB * v_B.angular)
}

/// Classical acceleration of the point `P` fixed on `frame` at `p_FP_F` and angular
/// acceleration of the link when `q̈ = 0`, world-aligned: `(J̇_0 q̇, J̇_Ω q̇)`.
///
/// From the body's spatial bias acceleration `(α, a_o)` and velocity `(ω, v_o)`:
/// `a_P = a_o + α × p + ω × (v_o + ω × p)`. Needs [`forward_kinematics_velocity`].
pub fn point_bias_acceleration(
    model: &Model,
    data: &Data,
    frame: FrameId,
    p_FP_F: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (body, p_BP) = point_on_body(model, frame, p_FP_F);
    let Some(b) = body else { return (Vector3::zeros(), Vector3::zeros()) };
    let (v, a) = (&data.velocity[b.0], &data.acceleration[b.0]);
    let v_P = v.linear + v.angular.cross(&p_BP);
    let a_P = a.linear + a.angular.cross(&p_BP) + v.angular.cross(&v_P);
    let r_WB = &data.x_world[b.0].rotation;
    (r_WB * a_P, r_WB * a.angular)
}

/// Forward kinematics and the world Jacobian of every body's joint into
/// `data.joint_jacobian` (6 x nbodies): column `b` is `m_b X_WB S_b`, the twist of body `b`
/// per unit rate of its coordinate (`m_b` its mimic multiplier, 1 for an independent joint),
/// at the world origin, angular rows first.
pub fn joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), SizeError> {
    forward_kinematics(model, data, q)?;
    for i in 0..model.nbodies() {
        let s = subspace(&model.kinds[i], model.multipliers[i]);
        let s_W = data.x_world[i].act_motion(&s);
        data.joint_jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&s_W.angular);
        data.joint_jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&s_W.linear);
    }
    Ok(())
}
