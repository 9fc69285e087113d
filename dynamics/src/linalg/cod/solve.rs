//! The minimum-norm solve `x = A⁺ b` of a decomposition, and the RZ step it needs when `A`
//! is not of full row rank.

use super::Cod;
use crate::linalg::kernels::{axpy, dot, scal};
use crate::linalg::reflect::{householder_split, reflect1, reflect4};

impl Cod {
    /// The RZ step, if `r < m` and not done yet.
    pub(super) fn prepare_solve(&mut self) {
        let (m, n, r) = (self.rows, self.cols, self.rank);
        if r == m || self.rz_ready {
            return;
        }
        // rz = [R₁₁ R₁₂]ᵀ (m×r): column i is row i of R.
        let g = &self.qr[..n * m];
        let rz = &mut self.rz[..m * r];
        for i in 0..r {
            let c = &mut rz[i * m..i * m + m];
            c[..i].fill(0.0);
            for (j, cj) in c.iter_mut().enumerate().skip(i) {
                *cj = g[j * n + i];
            }
        }
        // Bottom up: reflector k acts on entries {k} ∪ {r..m} and annihilates rz[r..m, k].
        for k in (0..r).rev() {
            let (head, tail) = rz.split_at_mut(k * m);
            let ck = &mut tail[..m];
            let (alpha, z) = {
                let (left, right) = ck.split_at_mut(r);
                (&mut left[k], right)
            };
            let tau = householder_split(alpha, z);
            self.rz_tau[k] = tau;
            if tau != 0.0 {
                // Columns i < k: entry k and entries r..m.
                let mut quads = head.chunks_exact_mut(4 * m);
                for quad in &mut quads {
                    let (c01, c23) = quad.split_at_mut(2 * m);
                    let (c0, c1) = c01.split_at_mut(m);
                    let (c2, c3) = c23.split_at_mut(m);
                    let (l0, t0) = c0.split_at_mut(r);
                    let (l1, t1) = c1.split_at_mut(r);
                    let (l2, t2) = c2.split_at_mut(r);
                    let (l3, t3) = c3.split_at_mut(r);
                    reflect4(
                        z,
                        tau,
                        [&mut l0[k], &mut l1[k], &mut l2[k], &mut l3[k]],
                        [t0, t1, t2, t3],
                    );
                }
                for ci in quads.into_remainder().chunks_exact_mut(m) {
                    let (left, right) = ci.split_at_mut(r);
                    reflect1(z, tau, &mut left[k], right);
                }
            }
        }
        self.rz_ready = true;
    }

    /// `sol = A⁺ b` from `rhs = Pᵀ b` (overwritten).
    pub(super) fn solve_rhs(&mut self) {
        let (m, n, r) = (self.rows, self.cols, self.rank);
        let c = &mut self.rhs[..m];
        let g = &self.qr[..n * m];
        if r == m {
            // R₁₁ᵀ y = c, row by row: y_j = (c_j − R[0..j, j]ᵀ y[0..j]) / R_jj.
            for j in 0..r {
                let rj = &g[j * n..j * n + j + 1];
                let (done, rest) = c.split_at_mut(j);
                rest[0] = (rest[0] - dot(&rj[..j], done)) / rj[j];
            }
        } else {
            let rz = &self.rz[..m * r];
            // c ← Z c = H₀(H₁(…H_{r−1} c)).
            for k in (0..r).rev() {
                let tau = self.rz_tau[k];
                if tau == 0.0 {
                    continue;
                }
                let z = &rz[k * m + r..k * m + m];
                let (left, right) = c.split_at_mut(r);
                let s = tau * (left[k] + dot(z, right));
                left[k] -= s;
                axpy(-s, z, right);
            }
            // Tᵀ y = c[0..r], column by column: column i of Tᵀ is rz[i..r, i].
            for i in 0..r {
                let li = &rz[i * m + i..i * m + r];
                let yi = c[i] / li[0];
                c[i] = yi;
                axpy(-yi, &li[1..], &mut c[i + 1..r]);
            }
        }
        // x = 2^(−e)·Q₁ y = 2^(−e)·H₀…H_{r−1} [y; 0].
        let sol = &mut self.sol[..n];
        sol[..r].copy_from_slice(&c[..r]);
        sol[r..].fill(0.0);
        for j in (0..r).rev() {
            let tau = self.tau[j];
            if tau == 0.0 {
                continue;
            }
            let v_tail = &g[j * n + j + 1..j * n + n];
            let y = &mut sol[j..];
            let s = tau * (y[0] + dot(v_tail, &y[1..]));
            y[0] -= s;
            axpy(-s, v_tail, &mut y[1..]);
        }
        if self.scale != 1.0 {
            scal(1.0 / self.scale, sol);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::pseudo_random;
    use super::Cod;
    use nalgebra::DMatrix;

    /// `[R₁₁ R₁₂] = [T 0] Z` with `Z = H₀…H_{r−1}` from the stored RZ reflectors, and the QR
    /// itself: `G P = Q R` on the kept block.
    #[test]
    fn rz_step_reproduces_the_trapezoid() {
        for &(m, n, r) in &[(23, 12, 12), (15, 29, 9), (6, 6, 3), (29, 12, 5), (8, 3, 3)] {
            let a = pseudo_random(m, r, 1) * pseudo_random(r, n, 2);
            let mut cod = Cod::new(m, n);
            cod.compute(&a).unwrap();
            assert_eq!(cod.rank(), r);
            cod.prepare_solve();
            let g = &cod.qr[..n * m];
            let rz = &cod.rz[..m * r];
            let trapezoid = DMatrix::from_fn(r, m, |i, j| if j >= i { g[j * n + i] } else { 0.0 });
            let mut w = DMatrix::from_fn(
                r,
                m,
                |i, j| if j >= i && j < r { rz[i * m + j] } else { 0.0 },
            );
            // W ← W H₀ H₁ … H_{r−1}, each H_k = I − τ u uᵀ with u = e_k + Σ_{j≥r} z_j e_j.
            for k in 0..r {
                let tau = cod.rz_tau[k];
                let z = &rz[k * m + r..k * m + m];
                for i in 0..r {
                    let s =
                        tau * (w[(i, k)] + (0..m - r).map(|j| w[(i, r + j)] * z[j]).sum::<f64>());
                    w[(i, k)] -= s;
                    for j in 0..m - r {
                        w[(i, r + j)] -= s * z[j];
                    }
                }
            }
            let scale = trapezoid.amax();
            assert!(
                (&w - &trapezoid).amax() <= 1e-13 * scale,
                "{m}×{n} rank {r}"
            );
        }
    }
}
