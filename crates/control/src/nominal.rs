//! The paper's nominal external forces `Δλ_∞` (eqs. 35-38, docs/model.md §5): the record's
//! diagnostic columns of [`PaperController`], computed two ways.

use nalgebra::DVectorViewMut;
use softgrasp_record::{ColumnGroup, Presence, Repeat};

use crate::{PaperController, PlantState};

/// The paper's law's diagnostic columns, in record order: `Δλ_q`, `Δλ_x`, `Δλ_ω`, then the
/// largest difference between the two ways of computing them.
pub const PAPER_COLUMNS: &[ColumnGroup] =
    &[DELTA_LAMBDA_Q, DELTA_LAMBDA_X, DELTA_LAMBDA_W, DL_MISMATCH];

/// `dlq_<joint>`.
pub const DELTA_LAMBDA_Q: ColumnGroup = ColumnGroup {
    key: "dlq_",
    symbol: "Δλ_q",
    repeat: Repeat::PerJoint,
    unit: "N·m or N",
    meaning: "`Δλ_q` from eq. (36)",
    presence: Presence::Controller,
};
/// `dlx_x`, `dlx_y`, `dlx_z`.
pub const DELTA_LAMBDA_X: ColumnGroup = ColumnGroup {
    key: "dlx_",
    symbol: "Δλ_x",
    repeat: Repeat::Xyz,
    unit: "N",
    meaning: "`Δλ_x` from eq. (37)",
    presence: Presence::Controller,
};
/// `dlw_x`, `dlw_y`, `dlw_z`.
pub const DELTA_LAMBDA_W: ColumnGroup = ColumnGroup {
    key: "dlw_",
    symbol: "Δλ_ω",
    repeat: Repeat::Xyz,
    unit: "N·m",
    meaning: "`Δλ_ω` from eq. (38)",
    presence: Presence::Controller,
};
/// `dl_mismatch`.
pub const DL_MISMATCH: ColumnGroup = ColumnGroup {
    key: "dl_mismatch",
    symbol: "Δλ mismatch",
    repeat: Repeat::Once,
    unit: "",
    meaning: "max abs difference between Δλ from eqs. (36)-(38) and from the accelerations",
    presence: Presence::Controller,
};

/// Writes `Δλ_∞ = (Δλ_q, Δλ_x, Δλ_ω)` (n + 6) from eqs. (36)-(38) as printed, with
/// docs/model.md errata 1-2, into `out[..n + 6]`, and into `out[n + 6]` its largest absolute
/// difference from `-(M v̇ + h + blockdiag(C, 0, 0) v + Σ ∂T_i/∂v)` of the computed
/// accelerations (the model notes §5: the two agree where the law's equations hold).
pub(crate) fn nominal_forces(paper: &PaperController, plant: &PlantState<'_>, out: &mut [f64]) {
    let input = &plant.input;
    let n = input.q.len();
    let nv = n + 6;
    // One value per column of PAPER_COLUMNS, from a plant of the law's sizes, or none to give.
    let fingers = input.fingertips.len();
    let contact = plant.contact;
    let sized = out.len() == nv + 1
        && paper.n_joints() == n
        && paper.n_fingers() == fingers
        && [plant.v.len(), plant.bias.len(), plant.inertial_force.len()] == [nv; 3]
        && contact.twist_generalized_force.len() == nv
        && contact.contacts.len() == fingers
        && plant.lambda.len() == 2 * fingers
        && contact.constraint_rows.shape() == (2 * fingers, nv)
        && input
            .fingertips
            .iter()
            .all(|t| t.jacobian_linear.ncols() == n && t.jacobian_angular.ncols() == n);
    if !sized {
        out.fill(f64::NAN);
        return;
    }
    let gains = paper.gains();
    // A term switched off contributes nothing: its gain is zero in eqs. (23), (36)-(38).
    let terms = paper.terms();
    let a_s = if terms.grasp { paper.grasp_gain() } else { 0.0 };
    let k_o = if terms.attitude { gains.attitude_gain } else { 0.0 };
    let tips = input.fingertips;
    let x_d = crate::fingertip_centroid(tips);
    let b = -softgrasp_spatial::so3::attitude_error(&plant.R_WO, &paper.desired(input.t).0);

    // Δλ from eqs. (36)-(38) with Δf_i, Δλ_iX, Δλ_iZ of eq. (23) (docs/model.md errata 1, 2).
    let (dl, rest) = out.split_at_mut(nv);
    dl.fill(0.0);
    for (i, (tip, c)) in tips.iter().zip(&plant.contact.contacts).enumerate() {
        let (cx, cy, cz) = (
            c.frame_W.column(0).into_owned(),
            c.frame_W.column(1).into_owned(),
            c.frame_W.column(2).into_owned(),
        );
        let d = x_d - tip.p_W;
        let k_dr = k_o / c.delta_r;
        let df = c.normal_force - a_s * cy.dot(&d);
        let dlx = plant.lambda[2 * i] + a_s * cx.dot(&d) + k_dr * cz.dot(&b);
        let dlz = plant.lambda[2 * i + 1] + a_s * cz.dot(&d) - k_dr * cx.dot(&b);
        // X_iᵀ Δλ_iX + Z_iᵀ Δλ_iZ over all of (q, x, ω).
        let a = &plant.contact.constraint_rows;
        for col in 0..nv {
            dl[col] += a[(2 * i, col)] * dlx + a[(2 * i + 1, col)] * dlz;
        }
        let b_x_cy = b.cross(&cy);
        // (36): J_0ᵀ C_Y Δf + A J_Ωᵀ (x_i - x_0i) × (x_d - x_0i)
        //       + K_o (C_Yᵀ B) J_Ωᵀ C_Y - (K_o/Δr) J_0ᵀ (B × C_Y).
        let mut dq = DVectorViewMut::from_slice(&mut dl[..n], n);
        dq.gemv_tr(1.0, &tip.jacobian_linear, &(cy * df - b_x_cy * k_dr), 1.0);
        let w = (cy * c.delta_r).cross(&d) * a_s + cy * (k_o * cy.dot(&b));
        dq.gemv_tr(1.0, &tip.jacobian_angular, &w, 1.0);
        // (37): -Δf C_Y - (A (x_d - x_0i) - (K_o/Δr) B × C_Y).
        let push = d * a_s - b_x_cy * k_dr;
        let dx = -cy * df - push;
        // (38): -(C_Y × (x - x_0i)) Δf + (x - x_i) × (A (x_d - x_0i) - (K_o/Δr) B × C_Y).
        let dw = -cy.cross(&(plant.p_WO - tip.p_W)) * df + (plant.p_WO - c.point_W).cross(&push);
        for k in 0..3 {
            dl[n + k] += dx[k];
            dl[n + 3 + k] += dw[k];
        }
    }

    // Δλ from the dynamics, -(M v̇ + h + C̃ v + Σ ∂T/∂v), and the largest difference.
    let twist = &plant.contact.twist_generalized_force;
    let mut mismatch: f64 = 0.0;
    for c in 0..nv {
        let damping =
            if c < n && terms.damping { gains.joint_damping[c] * plant.v[c] } else { 0.0 };
        let dynamics = -(plant.inertial_force[c] + plant.bias[c] + damping + twist[c]);
        mismatch = mismatch.max((dl[c] - dynamics).abs());
    }
    rest[0] = mismatch;
}
