//! The Householder QR with column pivoting of `G = Aᵀ`, stopped at the rank cut.

use super::Cod;
use crate::linalg::kernels::{argmax, dot, make_householder, swap_columns};
use crate::linalg::reflect::apply_to_columns;

impl Cod {
    /// Continues the QR with column pivoting while the next pivot is above the cut and above
    /// the rounding level.
    ///
    /// The trailing column norms are kept squared and downdated by `‖y‖² ← ‖y‖² − y₀²`
    /// (no division or square root per column and step); a norm is recomputed when the
    /// downdated value has fallen to `√ε` of its last recomputed one, which is LAPACK
    /// `dgeqp3`'s test `(1 − (y₀/‖y‖)²)·(‖y‖/‖y‖_last)² ≤ √ε` written in squares.
    pub(super) fn advance(&mut self) {
        let (m, n) = (self.rows, self.cols);
        let kmax = m.min(n);
        if self.steps >= kmax {
            return;
        }
        let inv_scale = 1.0 / self.scale;
        let cut = self.threshold() * inv_scale;
        let cut_sq = cut * cut;
        let noise = (m.max(n) as f64).sqrt() * f64::EPSILON * self.r00 * inv_scale;
        let noise_sq = noise * noise;
        let tol3z = f64::EPSILON.sqrt();
        let g = &mut self.qr[..n * m];
        let (sq1, sq2) = (&mut self.vn1[..m], &mut self.vn2[..m]);
        while self.steps < kmax {
            let k = self.steps;
            let best = argmax(&sq1[k..]) + k;
            let pivot_sq = sq1[best];
            if pivot_sq <= cut_sq || pivot_sq * (m - k) as f64 <= noise_sq {
                break;
            }
            if best != k {
                swap_columns(g, n, n, k, best);
                self.perm.swap(k, best);
                sq1.swap(k, best);
                sq2.swap(k, best);
            }
            let (done, rest) = g.split_at_mut((k + 1) * n);
            let col = &mut done[k * n + k..];
            let tau = make_householder(col);
            self.tau[k] = tau;
            self.diag[k] = col[0].abs() * self.scale;
            let v_tail = &col[1..];
            let trailing = m - k - 1;
            apply_to_columns(v_tail, tau, &mut rest[..trailing * n], n, k, 0..trailing);
            for (c, j) in (k + 1..m).enumerate() {
                let y = &rest[c * n + k..c * n + n];
                let updated = (sq1[j] - y[0] * y[0]).max(0.0);
                if updated <= tol3z * sq2[j] {
                    let fresh = dot(&y[1..], &y[1..]);
                    sq1[j] = fresh;
                    sq2[j] = fresh;
                } else {
                    sq1[j] = updated;
                }
            }
            self.steps += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::pseudo_random;
    use super::Cod;
    use crate::linalg::Tolerance;

    #[test]
    fn noise_costs_no_qr_step() {
        let a = pseudo_random(6, 17, 3) * 1e-17;
        let mut cod = Cod::new(6, 17);
        cod.compute(&a).unwrap();
        assert_eq!((cod.rank(), cod.r_diagonal().len()), (0, 0));
        // A relative tolerance makes the same matrix full rank: the QR resumes.
        cod.set_tolerance(Tolerance::relative(1e-10));
        assert_eq!((cod.rank(), cod.r_diagonal().len()), (6, 6));
        cod.set_tolerance(Tolerance::DEFAULT);
        assert_eq!((cod.rank(), cod.r_diagonal().len()), (0, 6));
    }
}
