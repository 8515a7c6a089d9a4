//! The mass matrix factored along the kinematic tree (Featherstone, RBDA §6.5, the "LTL"
//! factorization; Pinocchio's `cholesky::decompose` does the same as `U D Uᵀ`):
//! `H = Lᵀ L` with `L` lower triangular and `L_ij ≠ 0` only where coordinate `j` supports
//! coordinate `i` (lies on its path to the world). The tree's branches stay uncoupled, so the
//! cost is `Σ_i depth(i)²` instead of `n³/3`: a hand of N fingers on an arm costs linearly in
//! N. With mimic joints the coupling no longer follows the tree, and the factorization is
//! done densely (as if the coordinates were one chain).
//!
//! Row `i` of `L` is stored compactly along the chain of `i` to the root, `(i, p(i), p(p(i)),
//! …)`; the chain of an ancestor `a` of `i` is a tail of `i`'s, so the update of row `a` by row
//! `i` is one contiguous `axpy`.

use nalgebra::DMatrix;

use crate::error::{SizeError, check_size};
use crate::{Data, Model};

/// `H` is not positive definite: the pivot of `coordinate` was `pivot ≤ 0` (or NaN).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the mass matrix is not positive definite (pivot {pivot:e} at coordinate {coordinate})")]
pub struct NotPositiveDefinite {
    /// The coordinate (row of `H`) whose pivot failed.
    pub coordinate: usize,
    /// The pivot, `L_ii²` before its square root.
    pub pivot: f64,
}

/// Why [`factor_mass_matrix`] failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FactorError {
    /// An argument's length does not fit the model.
    #[error(transparent)]
    Size(#[from] SizeError),
    /// `H` is not positive definite.
    #[error(transparent)]
    NotPositiveDefinite(NotPositiveDefinite),
}

/// The compact factor: each row's entries along its chain to the root.
#[derive(Clone, Debug)]
pub(crate) struct TreeFactor {
    /// Row `i`'s entries are `values[offsets[i]..offsets[i + 1]]`, for the coordinates
    /// `chain[offsets[i]..offsets[i + 1]]` (`i` first).
    values: Vec<f64>,
    chain: Vec<usize>,
    offsets: Vec<usize>,
    /// For each entry: its index in the column-major `H` (`row + column · n`).
    h_index: Vec<usize>,
    /// `1 / L_ii`, so that the solves multiply instead of dividing; NaN until a factorization
    /// succeeds (a solve without one gives NaN, as dividing by the zero `L_ii` gave inf/NaN).
    inverse_diagonal: Vec<f64>,
}

impl TreeFactor {
    /// The structure for `model`: each coordinate's chain through the coordinates of its
    /// supporting joints (with mimic joints, all lower coordinates: dense).
    pub(crate) fn new(model: &Model) -> Self {
        let nv = model.nv();
        let parent = |c: usize| -> Option<usize> {
            if model.has_mimics() {
                c.checked_sub(1)
            } else {
                model.parents[model.joints[c].body.0].map(|p| model.coordinates[p.0])
            }
        };
        let (mut chain, mut offsets) = (Vec::new(), vec![0]);
        for c in 0..nv {
            let mut at = Some(c);
            while let Some(i) = at {
                chain.push(i);
                at = parent(i);
            }
            offsets.push(chain.len());
        }
        let h_index = row_columns(&offsets, &chain).map(|(k, c)| k + c * nv).collect();
        Self {
            values: vec![0.0; chain.len()],
            chain,
            offsets,
            h_index,
            inverse_diagonal: vec![f64::NAN; nv],
        }
    }

    fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i]..self.offsets[i + 1]
    }
}

/// Factors `H = Lᵀ L` from `data.mass_matrix` into `data` (run [`crate::crba`] or
/// [`crate::kinematics_and_dynamics`] first).
pub fn factor_mass_matrix(model: &Model, data: &mut Data) -> Result<(), FactorError> {
    data.check(model)?;
    let (h, f) = (data.mass_matrix.as_slice(), &mut data.factor);
    // Row k of H on its chain.
    for (v, &i) in f.values.iter_mut().zip(&f.h_index) {
        *v = h[i];
    }
    // From the leaves: the pivot, the row scaled by it, the ancestors' rows updated.
    for k in (0..model.nv()).rev() {
        let row = f.row(k);
        let (before, rest) = f.values.split_at_mut(row.start);
        let row_k = &mut rest[..row.len()];
        let pivot = row_k[0];
        // Zero, negative or NaN: not positive definite.
        if pivot.is_nan() || pivot <= 0.0 {
            // No half-made factor stays usable.
            f.inverse_diagonal.fill(f64::NAN);
            let e = NotPositiveDefinite { coordinate: k, pivot };
            return Err(FactorError::NotPositiveDefinite(e));
        }
        let d = pivot.sqrt();
        let inverse = 1.0 / d;
        row_k.iter_mut().for_each(|x| *x *= inverse);
        row_k[0] = d;
        f.inverse_diagonal[k] = inverse;
        for p in 1..row_k.len() {
            let a = f.chain[row.start + p];
            let start_a = f.offsets[a];
            let row_a = &mut before[start_a..start_a + row_k.len() - p];
            let l_ka = row_k[p];
            for (x, y) in row_a.iter_mut().zip(&row_k[p..]) {
                *x -= l_ka * y;
            }
        }
    }
    Ok(())
}

/// `(row, column)` of every stored entry, in storage order.
fn row_columns<'a>(
    offsets: &'a [usize],
    chain: &'a [usize],
) -> impl Iterator<Item = (usize, usize)> + 'a {
    offsets
        .windows(2)
        .enumerate()
        .flat_map(move |(k, w)| chain[w[0]..w[1]].iter().map(move |&c| (k, c)))
}

/// `x ← L⁻ᵀ x` with the factor of [`factor_mass_matrix`] (the first half of `H⁻¹ x`;
/// `|L⁻ᵀ x|²` is `xᵀ H⁻¹ x`). An entry of `x` that is zero with all its descendants stays
/// zero, so a vector on one branch costs that branch only.
pub fn mass_factor_solve_transposed(
    model: &Model,
    data: &Data,
    x: &mut [f64],
) -> Result<(), SizeError> {
    data.check(model)?;
    check_size("x", model.nv(), x.len())?;
    let f = &data.factor;
    for i in (0..x.len()).rev() {
        if x[i] == 0.0 {
            continue;
        }
        let row = f.row(i);
        let xi = x[i] * f.inverse_diagonal[i];
        x[i] = xi;
        for (&c, l) in f.chain[row.clone()].iter().zip(&f.values[row]).skip(1) {
            x[c] -= l * xi;
        }
    }
    Ok(())
}

/// `x ← L⁻¹ x` with the factor of [`factor_mass_matrix`] (the second half of `H⁻¹ x`).
pub fn mass_factor_solve(model: &Model, data: &Data, x: &mut [f64]) -> Result<(), SizeError> {
    data.check(model)?;
    check_size("x", model.nv(), x.len())?;
    let f = &data.factor;
    for i in 0..x.len() {
        let row = f.row(i);
        let s = f.chain[row.clone()]
            .iter()
            .zip(&f.values[row.clone()])
            .skip(1)
            .fold(x[i], |s, (&c, l)| s - l * x[c]);
        x[i] = s * f.inverse_diagonal[i];
    }
    Ok(())
}

/// `x ← H⁻¹ x` with the factor of [`factor_mass_matrix`].
pub fn mass_matrix_solve(model: &Model, data: &Data, x: &mut [f64]) -> Result<(), SizeError> {
    mass_factor_solve_transposed(model, data, x)?;
    mass_factor_solve(model, data, x)
}

/// The diagonal `L_ii` of the factor (its squares are the pivots).
pub fn mass_factor_diagonal(data: &Data) -> impl Iterator<Item = f64> + '_ {
    let f = &data.factor;
    f.offsets[..f.offsets.len() - 1].iter().map(|&o| f.values[o])
}

/// The factor `L` as a dense matrix (lower triangular, zero off the tree's pattern), for
/// inspection; allocates.
pub fn mass_factor_dense(data: &Data) -> DMatrix<f64> {
    let f = &data.factor;
    let n = f.offsets.len() - 1;
    let mut l = DMatrix::zeros(n, n);
    for (v, (k, c)) in f.values.iter().zip(row_columns(&f.offsets, &f.chain)) {
        l[(k, c)] = *v;
    }
    l
}
