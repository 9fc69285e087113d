//! The factorisation of the active-set solver: `H = LLᵀ`, `J = L⁻ᵀQ` and the
//! upper-triangular `R` of `JᵀN = [R; 0]` (`N` the active normals), with the step directions
//! `z = J₂J₂ᵀnₚ` (primal) and `r = R⁻¹J₁ᵀnₚ` (dual) of the constraint `p` being added, and
//! the Givens updates of `J` and `R` when a constraint is added to or dropped from the
//! active set.

use super::{ActiveSetQp, QpError, QpProblem};

impl ActiveSetQp {
    /// Cholesky `H = LLᵀ` and `J = L⁻ᵀ` (upper triangular), in `self.j`.
    pub(super) fn factor(&mut self, p: &QpProblem) -> Result<(), QpError> {
        let (n, nm) = (p.n, self.nmax);
        // L in self.r (lower, column-major, stride nm) as scratch.
        let l = &mut self.r;
        let h = p.h;
        let mut trace = 0.0;
        for k in 0..n {
            trace += h[k + k * n].abs();
        }
        for jc in 0..n {
            let mut diag = h[jc + jc * n];
            for k in 0..jc {
                diag -= l[jc + k * nm] * l[jc + k * nm];
            }
            // Not `diag <= …`: a NaN pivot must fail too.
            if diag.is_nan() || diag <= 1e-14 * trace {
                return Err(QpError::NotPositiveDefinite {
                    pivot: jc,
                    value: diag,
                });
            }
            let ljj = diag.sqrt();
            l[jc + jc * nm] = ljj;
            for i in jc + 1..n {
                let mut v = h[i + jc * n];
                for k in 0..jc {
                    v -= l[i + k * nm] * l[jc + k * nm];
                }
                l[i + jc * nm] = v / ljj;
            }
        }
        // J = L⁻ᵀ: solve L Y = I (Y = L⁻¹ lower), J = Yᵀ.
        let j = &mut self.j;
        for c in 0..n {
            // Column c of Y: Y[i][c] for i ≥ c.
            for i in 0..n {
                let mut v = if i == c { 1.0 } else { 0.0 };
                if i < c {
                    j[c + i * nm] = 0.0; // J[c][i] = Y[i][c] = 0
                    continue;
                }
                for k in c..i {
                    v -= l[i + k * nm] * j[c + k * nm];
                }
                j[c + i * nm] = v / l[i + i * nm];
            }
        }
        // j[c + i·nm] = Y[i][c]: row c, column i of J is (L⁻¹)ᵀ[c][i].
        self.r_norm = 0.0;
        Ok(())
    }

    pub(super) fn jm(&self, row: usize, col: usize) -> f64 {
        self.j[row + col * self.nmax]
    }

    /// `x = −J Jᵀ g`.
    pub(super) fn unconstrained(&mut self, p: &QpProblem) {
        let n = p.n;
        for c in 0..n {
            let mut v = 0.0;
            for k in 0..n {
                v += self.jm(k, c) * p.g[k];
            }
            self.tmp[c] = v;
        }
        for i in 0..n {
            let mut v = 0.0;
            for c in 0..n {
                v += self.jm(i, c) * self.tmp[c];
            }
            self.x[i] = -v;
        }
    }

    /// `d = Jᵀ np`.
    pub(super) fn compute_d(&mut self, np: &[f64]) {
        let (n, nm) = (self.n, self.nmax);
        for c in 0..n {
            let col = &self.j[c * nm..c * nm + n];
            self.dv[c] = dot(col, np);
        }
    }

    /// `z = J₂ d₂` (columns q..n); returns `‖d₂‖²`.
    pub(super) fn update_z(&mut self, q: usize) -> f64 {
        let (n, nm) = (self.n, self.nmax);
        self.z[..n].fill(0.0);
        let mut norm2 = 0.0;
        for c in q..n {
            let dc = self.dv[c];
            norm2 += dc * dc;
            let col = &self.j[c * nm..c * nm + n];
            for (zi, jc) in self.z[..n].iter_mut().zip(col) {
                *zi += jc * dc;
            }
        }
        norm2
    }

    /// `r = R⁻¹ d₁` (back substitution on the q × q upper triangle).
    pub(super) fn update_r(&mut self, q: usize) {
        let nm = self.nmax;
        for i in (0..q).rev() {
            let mut v = self.dv[i];
            for k in i + 1..q {
                v -= self.r[i + k * nm] * self.rv[k];
            }
            self.rv[i] = v / self.r[i + i * nm];
        }
    }

    /// Adds the constraint whose `d = Jᵀn` is in `dv` as column `q` of R, rotating `J`'s
    /// columns `q..n` so that `d[q+1..] = 0`. False if it is numerically dependent.
    pub(super) fn add_constraint(&mut self, q: usize) -> bool {
        let (n, nm) = (self.n, self.nmax);
        if q >= n {
            return false;
        }
        for jc in (q + 1..n).rev() {
            let (a, b) = (self.dv[jc - 1], self.dv[jc]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (cc, ss) = (a / h, b / h);
            self.dv[jc - 1] = h;
            self.dv[jc] = 0.0;
            rotate_columns(&mut self.j, nm, n, jc - 1, jc, cc, ss);
        }
        let diag = self.dv[q].abs();
        self.r_norm = self.r_norm.max(diag);
        if diag == 0.0 || diag <= 1e-13 * self.r_norm {
            return false;
        }
        for i in 0..=q {
            self.r[i + q * nm] = self.dv[i];
        }
        true
    }

    /// Drops the active constraint at position `k`: R loses column k and is made upper
    /// triangular again by Givens rotations on its rows (and on `J`'s columns).
    pub(super) fn drop_constraint(&mut self, k: usize) {
        let (n, nm) = (self.n, self.nmax);
        let q = self.active.len();
        let removed = self.active.remove(k);
        self.is_active[removed] = false;
        for i in k..q - 1 {
            self.u[i] = self.u[i + 1];
        }
        // The multiplier of the constraint being added (at position q) moves down too.
        self.u[q - 1] = self.u[q];
        for c in k..q - 1 {
            for i in 0..=c + 1 {
                self.r[i + c * nm] = self.r[i + (c + 1) * nm];
            }
        }
        for jr in k..q - 1 {
            let (a, b) = (self.r[jr + jr * nm], self.r[jr + 1 + jr * nm]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (cc, ss) = (a / h, b / h);
            for c in jr..q - 1 {
                let (x, y) = (self.r[jr + c * nm], self.r[jr + 1 + c * nm]);
                self.r[jr + c * nm] = cc * x + ss * y;
                self.r[jr + 1 + c * nm] = -ss * x + cc * y;
            }
            self.r[jr + 1 + jr * nm] = 0.0;
            rotate_columns(&mut self.j, nm, n, jr, jr + 1, cc, ss);
        }
    }
}

/// Rotates columns `a` and `b` of the column-major `j` (stride `nm`, `n` rows):
/// `(j_a, j_b) ← (c·j_a + s·j_b, −s·j_a + c·j_b)`.
fn rotate_columns(j: &mut [f64], nm: usize, n: usize, a: usize, b: usize, c: f64, s: f64) {
    for i in 0..n {
        let (x, y) = (j[i + a * nm], j[i + b * nm]);
        j[i + a * nm] = c * x + s * y;
        j[i + b * nm] = -s * x + c * y;
    }
}

/// `aᵀb`.
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
