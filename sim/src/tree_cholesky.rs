//! Factorisation of a joint-space matrix with the sparsity of the kinematic tree.
//!
//! `M(q)` — and `M + dt·Σ JᵢᵀKᵢJᵢ` when each `Jᵢ` is the Jacobian of a point of the robot —
//! has a non-zero `(i, j)` only when DoF `i` is an ancestor of DoF `j` or the reverse
//! (Featherstone, *Rigid Body Dynamics Algorithms*, 6.5). The `LᵀL` factorisation that walks
//! the parent array keeps that sparsity (no fill-in): about `Σ depth²` operations instead of
//! `n³/6` for a dense Cholesky, the limbs of a humanoid being independent of each other.

use nalgebra::{DMatrix, DVector};

/// Factorises the symmetric positive-definite `h` (nv × nv, tree sparsity given by
/// `parent`, `usize::MAX` for a root DoF) in place into `h = LᵀL`, `L` lower triangular in
/// the lower triangle of `h`. Returns `false` if `h` is not positive definite.
pub fn factor(h: &mut DMatrix<f64>, parent: &[usize]) -> bool {
    let n = parent.len();
    for k in (0..n).rev() {
        let d = h[(k, k)];
        if d.is_nan() || d <= 0.0 {
            return false;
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
    true
}

/// Solves `LᵀL x = b` in place (`x` holds `b` on entry), with `L` from [`factor`].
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
    use pfc_dynamics::{crba, models, Data};

    #[test]
    fn tree_factorisation_solves_the_mass_matrix() {
        let model = models::coman23();
        let mut data = Data::new(&model);
        let mut q = model.neutral();
        for k in 7..model.nq {
            q[k] = 0.3 * (k as f64).sin();
        }
        q[3] = 0.2;
        q[6] = (1.0f64 - 0.04).sqrt();
        let m = crba(&model, &mut data, &q).clone();
        let b = DVector::from_fn(model.nv, |i, _| (i as f64 * 0.7).cos());
        let mut l = m.clone();
        assert!(factor(&mut l, &model.parent_dof));
        let mut x = b.clone();
        solve(&l, &model.parent_dof, &mut x);
        assert!((&m * &x - &b).norm() < 1e-10 * b.norm());
        let dense = m.clone().cholesky().unwrap().solve(&b);
        assert!((x - dense).norm() < 1e-10);
    }
}
