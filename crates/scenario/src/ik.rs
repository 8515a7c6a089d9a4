//! The initial grasp: joint angles that put every fingertip centre at its target point.

use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use softgrasp_multibody::{self as mb, Data, FrameId, Model, SizeError};

/// Outcome of [`solve_grasp`].
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSolution {
    /// The joint angles found.
    pub q: DVector<f64>,
    /// Largest distance of a fingertip centre from its target, m.
    pub residual: f64,
    /// Levenberg-Marquardt iterations done (rejected steps included).
    pub iterations: usize,
    /// Smallest and largest singular values of the stacked fingertip Jacobian `[J_01; …; J_0N]`.
    pub jacobian_singular_values: (f64, f64),
}

/// Damped least squares (Levenberg-Marquardt) on `Σ_i |x_0i(q) - p_i|²`: the step
/// `Δq = Jᵀ (J Jᵀ + μ² 1)⁻¹ e` is the minimum-norm one, so the redundant joints stay near the
/// guess; `μ` shrinks after a successful step and grows after a failed one. Joints with a
/// non-empty range of limits are kept inside it.
pub fn solve_grasp(
    model: &Model,
    tips: &[(FrameId, Vector3<f64>)],
    q_guess: &DVector<f64>,
    max_iterations: usize,
    tolerance: f64,
) -> Result<GraspSolution, SizeError> {
    let (n, m) = (model.nv(), 3 * tips.len());
    let mut data = Data::new(model);
    let (mut jl, mut ja) = (Matrix3xX::zeros(n), Matrix3xX::zeros(n));
    let mut jac = DMatrix::zeros(m, n);
    let mut err = DVector::zeros(m);
    // Stacked error `p_i - x_0i(q)` (and optionally the Jacobian) at `q`.
    let mut residuals =
        |q: &DVector<f64>, jac: Option<&mut DMatrix<f64>>, err: &mut DVector<f64>| {
            mb::forward_kinematics(model, &mut data, q.as_slice())?;
            let mut jac = jac;
            for (i, (frame, target)) in tips.iter().enumerate() {
                let p = mb::frame_placement(model, &data, *frame).translation;
                err.fixed_rows_mut::<3>(3 * i).copy_from(&(target - p));
                if let Some(j) = jac.as_deref_mut() {
                    mb::point_jacobian(model, &data, *frame, &Vector3::zeros(), &mut jl, &mut ja)?;
                    j.view_mut((3 * i, 0), (3, n)).copy_from(&jl);
                }
            }
            // The largest distance of a tip centre from its target.
            Ok((0..tips.len()).map(|i| err.fixed_rows::<3>(3 * i).norm()).fold(0.0, f64::max))
        };
    // An empty range (a URDF `<limit>` without bounds reads as 0..0) is no limit.
    let clamp = |q: &mut DVector<f64>| {
        for (qi, j) in q.iter_mut().zip(&model.joints) {
            if j.limits.lower < j.limits.upper {
                *qi = qi.clamp(j.limits.lower, j.limits.upper);
            }
        }
    };
    let mut q = q_guess.clone();
    clamp(&mut q);
    let mut norm = residuals(&q, Some(&mut jac), &mut err)?;
    let mut mu = 1e-2;
    let mut iterations = 0;
    // A non-finite residual (a NaN in the model) cannot improve: stop at once.
    while norm > tolerance && norm.is_finite() && iterations < max_iterations {
        iterations += 1;
        let jjt = &jac * jac.transpose() + DMatrix::identity(m, m) * (mu * mu);
        let Some(chol) = jjt.cholesky() else {
            mu *= 10.0;
            continue;
        };
        let mut trial = &q + jac.transpose() * chol.solve(&err);
        clamp(&mut trial);
        let mut trial_err = DVector::zeros(m);
        let trial_norm = residuals(&trial, None, &mut trial_err)?;
        if trial_norm < norm {
            q = trial;
            norm = residuals(&q, Some(&mut jac), &mut err)?;
            mu = (mu / 3.0).max(1e-12);
        } else {
            mu = (mu * 4.0).min(1e3);
        }
    }
    residuals(&q, Some(&mut jac), &mut err)?;
    // The caller refuses robots without joints; an empty Jacobian has no singular values. The
    // SVD's iterations are capped (it would not end on a NaN); no answer counts as singular.
    // (The tolerance is that of nalgebra's `singular_values`.)
    let sv = match nalgebra::SVD::try_new(jac, false, false, 5.0 * f64::EPSILON, 10_000) {
        Some(svd) if n > 0 => (svd.singular_values.min(), svd.singular_values.max()),
        _ => (0.0, 0.0),
    };
    let residual = if norm.is_finite() { norm } else { f64::INFINITY };
    Ok(GraspSolution { q, residual, iterations, jacobian_singular_values: sv })
}
