//! Factorisation of a joint-space matrix with the sparsity of the kinematic tree.
//!
//! `M(q)` — and `M + dt·Σ JᵢᵀKᵢJᵢ` when each `Jᵢ` is the Jacobian of a point of the robot —
//! has a non-zero `(i, j)` only when DoF `i` is an ancestor of DoF `j` or the reverse
//! (Featherstone, *Rigid Body Dynamics Algorithms*, §6.5). The `LᵀL` factorisation that walks
//! the parent array keeps that sparsity (no fill-in): about `Σ depth²` operations instead of
//! `n³/6` for a dense Cholesky, the limbs of a humanoid being independent of each other. The
//! simulator factorises its implicit step's system matrix with it, allocation-free.
//!
//! The parent array is [`Model::parent_dof`](crate::Model::parent_dof): `parent[k] < k`, or
//! `usize::MAX` for a DoF without a parent (a root DoF).
//!
//! ```
//! use pfc_dynamics::{crba, models, tree_cholesky, Data};
//! let model = models::coman23();
//! let mut data = Data::new(&model);
//! let m = crba(&model, &mut data, &model.neutral()).clone();
//! let mut l = m.clone();
//! tree_cholesky::factor(&mut l, &model.parent_dof)?;
//! let b = nalgebra::DVector::from_element(model.nv, 1.0);
//! let mut x = b.clone();
//! tree_cholesky::solve(&l, &model.parent_dof, &mut x);
//! assert!((&m * &x - &b).norm() < 1e-9);
//! # Ok::<(), pfc_dynamics::linalg::LinalgError>(())
//! ```

use nalgebra::{DMatrix, DVector};

use crate::linalg::LinalgError;

/// Factorises the symmetric positive-definite `h` (`n×n`, `n = parent.len()`, with the tree
/// sparsity of `parent`) in place into `h = LᵀL`, `L` lower triangular with the same sparsity,
/// stored in the lower triangle of `h`. Only the lower triangle of `h` is read; the upper one is
/// left as it was.
///
/// # Errors
/// [`LinalgError::DimensionMismatch`] if `h` is not `n×n`;
/// [`LinalgError::NotPositiveDefinite`] at the first pivot (from the last DoF down) that is not
/// strictly positive or is NaN. `h` is then partly overwritten.
pub fn factor(h: &mut DMatrix<f64>, parent: &[usize]) -> Result<(), LinalgError> {
    let n = parent.len();
    if h.shape() != (n, n) {
        return Err(LinalgError::DimensionMismatch {
            what: "tree_cholesky::factor (h)",
            expected_rows: n,
            expected_cols: n,
            rows: h.nrows(),
            cols: h.ncols(),
        });
    }
    for k in (0..n).rev() {
        let d = h[(k, k)];
        if d.is_nan() || d <= 0.0 {
            return Err(LinalgError::NotPositiveDefinite { pivot: k });
        }
        let a = d.sqrt();
        h[(k, k)] = a;
        let mut i = parent[k];
        while i != usize::MAX {
            h[(k, i)] /= a;
            i = parent[i];
        }
        let mut i = parent[k];
        while i != usize::MAX {
            let hki = h[(k, i)];
            let mut j = i;
            while j != usize::MAX {
                h[(i, j)] -= hki * h[(k, j)];
                j = parent[j];
            }
            i = parent[i];
        }
    }
    Ok(())
}

/// Solves `LᵀL x = b` in place (`x` holds `b` on entry), with `L` from [`factor`] and the same
/// `parent`.
///
/// # Panics
/// If `l` is smaller than `n×n` or `x` shorter than `n` (`n = parent.len()`).
pub fn solve(l: &DMatrix<f64>, parent: &[usize], x: &mut DVector<f64>) {
    let n = parent.len();
    // Lᵀ z = b.
    for i in (0..n).rev() {
        x[i] /= l[(i, i)];
        let xi = x[i];
        let mut j = parent[i];
        while j != usize::MAX {
            x[j] -= l[(i, j)] * xi;
            j = parent[j];
        }
    }
    // L x = z.
    for i in 0..n {
        let mut j = parent[i];
        let mut s = x[i];
        while j != usize::MAX {
            s -= l[(i, j)] * x[j];
            j = parent[j];
        }
        x[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{crba, models, Data};

    fn coman_mass_matrix() -> (crate::Model, DMatrix<f64>) {
        let model = models::coman23();
        let mut data = Data::new(&model);
        let mut q = model.neutral();
        for k in 7..model.nq {
            q[k] = 0.3 * (k as f64).sin();
        }
        q[3] = 0.2;
        q[6] = (1.0f64 - 0.04).sqrt();
        let m = crba(&model, &mut data, &q).clone();
        (model, m)
    }

    /// Whether DoF `i` is `j`, or an ancestor or a descendant of it.
    fn related(parent: &[usize], i: usize, j: usize) -> bool {
        let (lo, mut hi) = (i.min(j), i.max(j));
        while hi != usize::MAX && hi > lo {
            hi = parent[hi];
        }
        hi == lo
    }

    #[test]
    fn tree_factorisation_solves_the_mass_matrix() {
        let (model, m) = coman_mass_matrix();
        let b = DVector::from_fn(model.nv, |i, _| (i as f64 * 0.7).cos());
        let mut l = m.clone();
        factor(&mut l, &model.parent_dof).unwrap();
        let mut x = b.clone();
        solve(&l, &model.parent_dof, &mut x);
        assert!((&m * &x - &b).norm() < 1e-10 * b.norm());
        let dense = m.clone().cholesky().unwrap().solve(&b);
        assert!((x - dense).norm() < 1e-10);
    }

    /// `LᵀL` rebuilds the matrix, `L` keeps the tree's sparsity (no fill-in), and the upper
    /// triangle is neither read nor written — also with the simulator's contact term
    /// `dt·JᵀKJ` of a point on a foot added.
    #[test]
    fn factor_is_exact_sparse_and_reads_the_lower_triangle_only() {
        let (model, m) = coman_mass_matrix();
        let parent = &model.parent_dof;
        let n = model.nv;
        let mut h = m.clone();
        // A point Jacobian lives on the point's ancestors: the last DoF and its chain.
        let mut chain = vec![n - 1];
        while parent[chain[chain.len() - 1]] != usize::MAX {
            chain.push(parent[chain[chain.len() - 1]]);
        }
        let mut jp = DMatrix::zeros(3, n);
        for (r, &c) in chain.iter().enumerate() {
            for k in 0..3 {
                jp[(k, c)] = ((r * 3 + k) as f64 * 0.37).sin();
            }
        }
        h += 1e-3 * 2e5 * jp.transpose() * &jp;
        let mut l = h.clone();
        for i in 0..n {
            for j in i + 1..n {
                l[(i, j)] = f64::NAN; // never read
            }
        }
        factor(&mut l, parent).unwrap();
        let lower = DMatrix::from_fn(n, n, |i, j| if j <= i { l[(i, j)] } else { 0.0 });
        for i in 0..n {
            for j in 0..=i {
                if !related(parent, i, j) {
                    assert_eq!(lower[(i, j)], 0.0, "fill-in at ({i}, {j})");
                }
            }
            for j in i + 1..n {
                assert!(l[(i, j)].is_nan(), "({i}, {j}) written");
            }
        }
        let err = (lower.transpose() * &lower - &h).amax();
        assert!(err <= 1e-13 * h.amax(), "‖LᵀL − H‖ = {err:e}");
    }

    #[test]
    fn bad_input_is_refused_with_the_pivot() {
        let (model, m) = coman_mass_matrix();
        let parent = &model.parent_dof;
        let n = model.nv;
        let mut bad = m.clone();
        bad[(n - 1, n - 1)] = -1.0;
        assert_eq!(
            factor(&mut bad, parent),
            Err(LinalgError::NotPositiveDefinite { pivot: n - 1 })
        );
        let mut nan = m.clone();
        nan[(3, 3)] = f64::NAN;
        assert_eq!(
            factor(&mut nan, parent),
            Err(LinalgError::NotPositiveDefinite { pivot: 3 })
        );
        // Singular: a zero row and column at DoF 10 (a leaf's or not, the pivot becomes 0).
        let mut singular = m.clone();
        singular.row_mut(10).fill(0.0);
        singular.column_mut(10).fill(0.0);
        assert!(matches!(
            factor(&mut singular, parent),
            Err(LinalgError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            factor(&mut DMatrix::zeros(n, n - 1), parent),
            Err(LinalgError::DimensionMismatch { .. })
        ));
    }
}
