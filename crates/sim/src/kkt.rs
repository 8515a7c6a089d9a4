//! The constrained dynamics of eqs. (13)-(15): `M v̇ = τ̃ - Aᵀ λ`, `A v̇ = -Ȧ v - α A v`
//! (docs/model.md §2), by a factorization `M = Lᵀ L` that follows the kinematic tree.
//!
//! `M = blockdiag(H, m I₃, I_W)` with `I_W = R Ī Rᵀ`: `H = L_Hᵀ L_H` by the tree
//! factorization of the multibody crate (the branches stay uncoupled), `m I₃ = (√m)²`, and
//! `I_W = L_Iᵀ L_I` with `L_I = C̄ᵀ Rᵀ`, `Ī = C̄ C̄ᵀ` (a Cholesky factor of the constant body
//! inertia). With `Y = L⁻ᵀ Aᵀ` and `z = L⁻ᵀ τ̃`, the Schur complement is `S = A M⁻¹ Aᵀ = Yᵀ Y`,
//! `S λ = Yᵀ z + Ȧ v + α A v`, and `v̇ = L⁻¹ (z - Y λ)`. A constraint row of finger `i` has
//! joint entries only on the coordinates supporting its fingertip, and so does its column of
//! `Y` (`L⁻ᵀ` moves entries toward the root only): the products run over those coordinates.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Matrix3, Vector3};
use softgrasp_multibody::{self as mb, Data, Model};

use crate::{Fault, KktBlock, SimError, System};

/// Preallocated buffers and the constant structure of the solve.
#[derive(Debug, Clone)]
pub(crate) struct Kkt {
    /// `Y = L⁻ᵀ Aᵀ`, `(n+6) × 2N`.
    y: DMatrix<f64>,
    /// `z = L⁻ᵀ τ̃`, then `z - Y λ`.
    z: DVector<f64>,
    /// `S = Yᵀ Y`, factored in place (the buffer travels through nalgebra's Cholesky).
    schur: Option<DMatrix<f64>>,
    /// The joint coordinates supporting each finger's fingertip (where its rows of `A` and
    /// columns of `Y` can be nonzero), ascending.
    support: Vec<Vec<usize>>,
    /// `shared_support[i][j]`: the coordinates supporting both finger `i` and finger `j`
    /// (those of their common ancestors), ascending.
    shared_support: Vec<Vec<Vec<usize>>>,
    /// `C̄⁻¹` and its transpose, and the pivots `C̄_kk` (`Ī = C̄ C̄ᵀ`).
    inertia_factor_inv: Matrix3<f64>,
    inertia_pivots: Vector3<f64>,
}

impl Kkt {
    pub(crate) fn new(system: &System) -> Self {
        let n = system.n_joints();
        let nc = 2 * system.n_fingers();
        let model = system.model();
        // With mimic joints the factorization is dense: every coordinate is in every column.
        let support = system
            .fingers()
            .iter()
            .map(|f| match model.has_mimics() {
                true => (0..n).collect(),
                false => supporting_coordinates(model, model.frame(f.frame).body),
            })
            .collect::<Vec<Vec<usize>>>();
        let shared_support = support
            .iter()
            .map(|si| support.iter().map(|sj| shared(si, sj).collect()).collect())
            .collect();
        // The object's inertia is checked positive definite when it is built.
        let c = Cholesky::new(*system.contact().object().inertia_O())
            .map_or_else(Matrix3::identity, |c| c.l());
        Self {
            y: DMatrix::zeros(n + 6, nc),
            z: DVector::zeros(n + 6),
            schur: Some(DMatrix::zeros(nc, nc)),
            support,
            shared_support,
            inertia_factor_inv: c.try_inverse().unwrap_or_else(Matrix3::identity),
            inertia_pivots: c.diagonal(),
        }
    }

    /// Solves for `accel` and `lambda` at the attitude `R_WO`, given `H` (in `data`, factored
    /// here), the object mass, `τ̃` (`applied`), `A`, `Ȧ v + α A v` (`rate`); fault events at
    /// time `t` for a singular `M` or `S` (pivot ratio below `tol`) or non-finite results.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        model: &Model,
        data: &mut Data,
        (mass, R_WO): (f64, &Matrix3<f64>),
        applied: &DVector<f64>,
        a: &DMatrix<f64>,
        rate: &DVector<f64>,
        (accel, lambda): (&mut DVector<f64>, &mut DVector<f64>),
        (tol, t): (f64, f64),
    ) -> Result<(), SimError> {
        let n = model.nv();
        let singular = |block, ratio: f64| {
            let pivot_ratio = if ratio.is_nan() { 0.0 } else { ratio };
            SimError::fault(t, Fault::SingularKkt { block, pivot_ratio })
        };
        // M = Lᵀ L, and the pivot-ratio test over all its pivots.
        if mb::factor_mass_matrix(model, data).is_err() {
            return Err(singular(KktBlock::MassMatrix, 0.0));
        }
        let object = [mass; 3].into_iter().chain(self.inertia_pivots.iter().map(|c| c * c));
        let ratio = pivot_ratio(mb::mass_factor_diagonal(data).map(|l| l * l).chain(object));
        if ratio.is_nan() || ratio < tol {
            return Err(singular(KktBlock::MassMatrix, ratio));
        }
        let inv_sqrt_m = 1.0 / mass.sqrt();
        // Y = L⁻ᵀ Aᵀ, column by column, on each finger's support.
        let lt_inv_rotation = self.inertia_factor_inv * R_WO.transpose();
        for (k, mut col) in self.y.column_iter_mut().enumerate() {
            col.fill(0.0);
            for &c in &self.support[k / 2] {
                col[c] = a[(k, c)];
            }
            // Sizes are the model's: the solve cannot fail.
            let _ = mb::mass_factor_solve_transposed(model, data, &mut col.as_mut_slice()[..n]);
            let a_rot = Vector3::new(a[(k, n + 3)], a[(k, n + 4)], a[(k, n + 5)]);
            let rot = lt_inv_rotation * a_rot;
            for i in 0..3 {
                col[n + i] = a[(k, n + i)] * inv_sqrt_m;
                col[n + 3 + i] = rot[i];
            }
        }
        // z = L⁻ᵀ τ̃.
        self.z.copy_from(applied);
        let _ = mb::mass_factor_solve_transposed(model, data, &mut self.z.as_mut_slice()[..n]);
        self.object_lt_inv(inv_sqrt_m, R_WO);
        // S = Yᵀ Y on the shared supports, and S λ = Yᵀ z + Ȧ v + α A v.
        let nc = self.y.ncols();
        let mut s = self.schur.take().unwrap_or_else(|| DMatrix::zeros(nc, nc));
        for k in 0..nc {
            for l in 0..=k {
                let v = self.dot_yy(n, k, l);
                s[(k, l)] = v;
                s[(l, k)] = v;
            }
            lambda[k] = self.dot_yz(n, k) + rate[k];
        }
        let Some(chol) = Cholesky::<f64, Dyn>::new(s) else {
            self.schur = Some(DMatrix::zeros(nc, nc));
            return Err(singular(KktBlock::SchurComplement, 0.0));
        };
        let l = chol.l_dirty();
        let ratio = pivot_ratio((0..nc).map(|i| l[(i, i)] * l[(i, i)]));
        if ratio.is_nan() || ratio < tol {
            self.schur = Some(chol.unpack_dirty());
            return Err(singular(KktBlock::SchurComplement, ratio));
        }
        chol.solve_mut(lambda);
        self.schur = Some(chol.unpack_dirty());
        // v̇ = L⁻¹ (z - Y λ).
        self.z.gemv(-1.0, &self.y, lambda, 1.0);
        accel.copy_from(&self.z);
        let _ = mb::mass_factor_solve(model, data, &mut accel.as_mut_slice()[..n]);
        for i in 0..3 {
            accel[n + i] *= inv_sqrt_m;
        }
        let w = Vector3::new(accel[n + 3], accel[n + 4], accel[n + 5]);
        let w = R_WO * (self.inertia_factor_inv.transpose() * w);
        for i in 0..3 {
            accel[n + 3 + i] = w[i];
        }
        if !accel.iter().chain(lambda.iter()).all(|c| c.is_finite()) {
            return Err(SimError::fault(t, Fault::NonFinite { what: "accelerations" }));
        }
        Ok(())
    }

    /// The object rows of `z ← L⁻ᵀ z`, with `L_m⁻ᵀ = 1/√m` and `L_I⁻ᵀ = C̄⁻¹ Rᵀ`
    /// (`L_I = C̄ᵀ Rᵀ`).
    fn object_lt_inv(&mut self, inv_sqrt_m: f64, R_WO: &Matrix3<f64>) {
        let n = self.z.len() - 6;
        for i in 0..3 {
            self.z[n + i] *= inv_sqrt_m;
        }
        let rot = Vector3::new(self.z[n + 3], self.z[n + 4], self.z[n + 5]);
        let rot = self.inertia_factor_inv * R_WO.tr_mul(&rot);
        for i in 0..3 {
            self.z[n + 3 + i] = rot[i];
        }
    }

    /// `y_kᵀ y_l` over the coordinates both supports share, and the object rows.
    fn dot_yy(&self, n: usize, k: usize, l: usize) -> f64 {
        let (yk, yl) = (self.y.column(k), self.y.column(l));
        let joints = self.shared_support[k / 2][l / 2].iter().map(|&c| yk[c] * yl[c]).sum::<f64>();
        joints + (n..n + 6).map(|c| yk[c] * yl[c]).sum::<f64>()
    }

    /// `y_kᵀ z` (on `y_k`'s support and the object rows).
    fn dot_yz(&self, n: usize, k: usize) -> f64 {
        let yk = self.y.column(k);
        let joints = self.support[k / 2].iter().map(|&c| yk[c] * self.z[c]).sum::<f64>();
        joints + (n..n + 6).map(|c| yk[c] * self.z[c]).sum::<f64>()
    }
}

/// The coordinates of the joints on `body`'s path to the world, ascending.
fn supporting_coordinates(model: &Model, body: Option<mb::BodyId>) -> Vec<usize> {
    let mut out = Vec::new();
    let mut b = body;
    while let Some(i) = b {
        out.push(model.coordinates[i.0]);
        b = model.parents[i.0];
    }
    // Mimic joints put several bodies on one coordinate.
    out.sort_unstable();
    out.dedup();
    out
}

/// The elements of two ascending lists both hold.
fn shared<'a>(a: &'a [usize], b: &'a [usize]) -> impl Iterator<Item = usize> + 'a {
    let (mut i, mut j) = (0, 0);
    std::iter::from_fn(move || {
        while i < a.len() && j < b.len() {
            match a[i].cmp(&b[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    i += 1;
                    j += 1;
                    return Some(a[i - 1]);
                }
            }
        }
        None
    })
}

/// `min p / max p` over the squared pivots `p` (NaN if any is NaN).
fn pivot_ratio(pivots: impl Iterator<Item = f64>) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for p in pivots {
        if p.is_nan() {
            return f64::NAN;
        }
        (lo, hi) = (lo.min(p), hi.max(p));
    }
    lo / hi
}
