//! The artificial potentials of the control law and the attitude coupling power, for the energy
//! identity of docs/model.md §5:
//! `dE/dt = -q̇ᵀCq̇ - Σ b_i (C_iYᵀ(ω - ω_i))² - Σ ξ_i Δṙ_i² - D`, `E = K + V_s + V_o + P`.

use nalgebra::{Matrix3, Vector3};
use softgrasp_contact::FingertipKinematics;
use softgrasp_spatial::so3::attitude_error;

/// Gain of the grasping term, `A_s = f_d / Σ_j r_j` (eq. 16; docs/model.md errata 1: the same
/// `A` appears in eq. 23).
pub fn grasp_gain(desired_force: f64, fingertip_radii: &[f64]) -> f64 {
    desired_force / fingertip_radii.iter().sum::<f64>()
}

/// Centroid of the fingertip centres, `x_d = (1/N) Σ_i x_0i` (eq. 17); zero for no fingers.
pub fn fingertip_centroid(fingertips: &[FingertipKinematics]) -> Vector3<f64> {
    if fingertips.is_empty() {
        return Vector3::zeros();
    }
    fingertips.iter().map(|t| t.p_W).sum::<Vector3<f64>>() / fingertips.len() as f64
}

/// Grasping potential `V_s = (A_s/2) Σ_i ||x_0i - x_d||²` (docs/model.md errata 5; equal to
/// `(A_s/(2N)) Σ_{i<j} ||x_0i - x_0j||²`). Its negative gradient in `q` is the grasping part of
/// `u_s` (eq. 16).
pub fn grasp_potential(grasp_gain: f64, fingertips: &[FingertipKinematics]) -> f64 {
    let x_d = fingertip_centroid(fingertips);
    0.5 * grasp_gain * fingertips.iter().map(|t| (t.p_W - x_d).norm_squared()).sum::<f64>()
}

/// Attitude potential `V_o = (N K_o/2) Σ_k ||r_k - r_kd||² = N K_o (3 - tr(R_dᵀ R))` (eq. 30).
/// Along `Ṙ = [ω]× R`, `dV_o/dt = -N K_o ωᵀ Σ_k (r_k × r_kd)`.
pub fn attitude_potential(
    attitude_gain: f64,
    n_fingers: usize,
    R_WO: &Matrix3<f64>,
    R_d: &Matrix3<f64>,
) -> f64 {
    n_fingers as f64 * attitude_gain * (3.0 - (R_d.transpose() * R_WO).trace())
}

/// The sign-indefinite coupling power `D = K_o Σ_i (ω_i - ω)ᵀ B` of the energy identity, with
/// `B = -Σ_k r_k × r_kd` (eq. 23): the attitude term's power is `q̇ᵀ u_o = -dV_o/dt - D`.
pub fn attitude_coupling_power(
    attitude_gain: f64,
    fingertips: &[FingertipKinematics],
    omega_W: &Vector3<f64>,
    R_WO: &Matrix3<f64>,
    R_d: &Matrix3<f64>,
) -> f64 {
    let b = -attitude_error(R_WO, R_d);
    attitude_gain * fingertips.iter().map(|t| (t.omega_W - omega_W).dot(&b)).sum::<f64>()
}
