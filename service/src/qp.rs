//! A small dense convex QP solver: the dual active-set method of Goldfarb and Idnani (1983),
//! as in eiquadprog (TSID) and QuadProg++, with a warm start from a previous active set.
//!
//! ```text
//! minimise ½ xᵀ H x + gᵀ x    subject to  cᵢᵀ x ≥ dᵢ,  i = 1 … m        (H positive definite)
//! ```
//!
//! The method keeps a pair `(x, A)` where `x` minimises the objective with the constraints of
//! the active set `A` as equalities and their multipliers `u ≥ 0` (dual feasible). It starts
//! from the unconstrained minimum `x = −H⁻¹g`, adds the most violated constraint by a step in
//! the primal and the dual (dropping an active constraint whose multiplier would turn
//! negative), and stops when no constraint is violated: then `(x, u)` satisfies the KKT
//! conditions. With `H = LLᵀ` it keeps `J = L⁻ᵀQ` and the upper-triangular `R` of
//! `JᵀN = [R; 0]` (`N` the active normals), updated by Givens rotations: each iteration costs
//! O(n²) plus O(mn) to find the most violated constraint.
//!
//! **Warm start.** Any active set whose equality-constrained minimiser has multipliers `≥ 0`
//! is a valid starting pair. [`ActiveSetQp::solve`] takes the previous step's active set,
//! adds its (independent) constraints to the factorisation without stepping, solves
//! `x = J₁R⁻ᵀb − J₂J₂ᵀg`, `u = R⁻¹(R⁻ᵀb + J₁ᵀg)`, drops the most negative multiplier until
//! all are `≥ 0`, and continues from there. When the active set does not change from one
//! step to the next, the solve is one factorisation and one scan of the constraints.
//!
//! **Infeasible problems** are detected (a violated constraint that no step can satisfy:
//! its normal lies in the span of the active ones with no multiplier to release) and
//! reported as [`QpStatus::Infeasible`], leaving `x` at the last dual-feasible point.
//!
//! Every buffer is allocated in [`ActiveSetQp::new`]: a solve allocates nothing.

use thiserror::Error;

/// Why a QP could not be solved.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum QpError {
    /// The problem is larger than the workspace.
    #[error("QP of {n} variables and {m} constraints exceeds the workspace ({nmax} × {mmax})")]
    Capacity {
        /// Variables asked.
        n: usize,
        /// Constraints asked.
        m: usize,
        /// Workspace variables.
        nmax: usize,
        /// Workspace constraints.
        mmax: usize,
    },
    /// `H` is not (numerically) positive definite.
    #[error("the QP's Hessian is not positive definite (pivot {pivot} of the Cholesky factor is {value:e})")]
    NotPositiveDefinite {
        /// The failing pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// A non-finite number in the data.
    #[error("non-finite number in the QP data")]
    NonFinite,
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// `x` is the minimiser: every constraint holds to the tolerance, multipliers `≥ 0`.
    Optimal,
    /// No `x` satisfies every constraint.
    Infeasible,
    /// The iteration limit was reached (degenerate cycling); `x` is not certified.
    MaxIterations,
}

/// The data of one QP: `min ½xᵀHx + gᵀx` s.t. `C x ≥ d`.
#[derive(Clone, Copy, Debug)]
pub struct QpProblem<'a> {
    /// Number of variables.
    pub n: usize,
    /// `H`, n × n, column-major (only the lower triangle is read).
    pub h: &'a [f64],
    /// `g`, n.
    pub g: &'a [f64],
    /// `C`, m × n, row-major: constraint `i` is `C[i·n .. (i+1)·n]`.
    pub c: &'a [f64],
    /// `d`, m.
    pub d: &'a [f64],
}

impl QpProblem<'_> {
    /// Number of constraints.
    pub fn m(&self) -> usize {
        self.d.len()
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.c[i * self.n..(i + 1) * self.n]
    }
}

/// The Goldfarb–Idnani solver's workspace (sized once for at most `nmax` variables and
/// `mmax` constraints).
#[derive(Clone, Debug)]
pub struct ActiveSetQp {
    nmax: usize,
    mmax: usize,
    n: usize,
    /// `J`, nmax × nmax column-major (its n × n corner is used).
    j: Vec<f64>,
    /// `R`, nmax × nmax column-major upper triangular (its q × q corner).
    r: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    dv: Vec<f64>,
    rv: Vec<f64>,
    tmp: Vec<f64>,
    /// Multipliers of the active constraints (by position in `active`), and of the one being
    /// added (at position `q`).
    u: Vec<f64>,
    active: Vec<usize>,
    is_active: Vec<bool>,
    s: Vec<f64>,
    tol: Vec<f64>,
    r_norm: f64,
    iterations: usize,
    /// Relative feasibility tolerance.
    feasibility: f64,
}

/// The outcome of one solve (the solution itself is read with [`ActiveSetQp::x`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QpReport {
    /// How it ended.
    pub status: QpStatus,
    /// Constraints added or dropped (warm start included).
    pub iterations: usize,
    /// Size of the final active set.
    pub active: usize,
    /// Constraints of the warm start kept in the starting active set.
    pub warm: usize,
}

impl ActiveSetQp {
    /// A workspace for up to `nmax` variables and `mmax` constraints.
    pub fn new(nmax: usize, mmax: usize) -> Self {
        Self {
            nmax,
            mmax,
            n: 0,
            j: vec![0.0; nmax * nmax],
            r: vec![0.0; nmax * nmax],
            x: vec![0.0; nmax],
            z: vec![0.0; nmax],
            dv: vec![0.0; nmax],
            rv: vec![0.0; nmax],
            tmp: vec![0.0; nmax],
            u: vec![0.0; nmax + 1],
            active: Vec::with_capacity(nmax),
            is_active: vec![false; mmax],
            s: vec![0.0; mmax],
            tol: vec![0.0; mmax],
            r_norm: 1.0,
            iterations: 0,
            feasibility: 1e-10,
        }
    }

    /// Sets the relative feasibility tolerance: constraint `i` counts as violated when
    /// `cᵢᵀx − dᵢ < −tol·max(1, |dᵢ|, ‖cᵢ‖∞‖x‖∞)` (default 1e-10).
    pub fn set_feasibility_tolerance(&mut self, tol: f64) {
        self.feasibility = tol;
    }

    /// The solution of the last solve (n values).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// The active set of the last solve (constraint indices).
    pub fn active_set(&self) -> &[usize] {
        &self.active
    }

    /// The multipliers of the active set of the last solve, in the order of
    /// [`ActiveSetQp::active_set`].
    pub fn multipliers(&self) -> &[f64] {
        &self.u[..self.active.len()]
    }

    /// Solves `p`, starting from the active set `warm` (constraint indices; out-of-range,
    /// repeated or dependent ones are skipped; `&[]` for a cold start).
    pub fn solve(&mut self, p: &QpProblem, warm: &[usize]) -> Result<QpReport, QpError> {
        let (n, m) = (p.n, p.m());
        if n > self.nmax || m > self.mmax {
            return Err(QpError::Capacity {
                n,
                m,
                nmax: self.nmax,
                mmax: self.mmax,
            });
        }
        if p.h.len() < n * n || p.g.len() < n || p.c.len() < m * n {
            return Err(QpError::Capacity {
                n,
                m,
                nmax: self.nmax,
                mmax: self.mmax,
            });
        }
        let finite = |s: &[f64]| s.iter().all(|x| x.is_finite());
        if !(finite(&p.h[..n * n]) && finite(&p.g[..n]) && finite(&p.c[..m * n]) && finite(p.d)) {
            return Err(QpError::NonFinite);
        }
        self.n = n;
        self.iterations = 0;
        self.active.clear();
        self.is_active[..m].fill(false);
        self.factor(p)?;
        for i in 0..m {
            let ci = p.row(i);
            self.tol[i] = ci.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        }
        // Unconstrained minimum: x = −J Jᵀ g.
        self.unconstrained(p);
        let warm_kept = if warm.is_empty() {
            0
        } else {
            self.warm_start(p, warm)
        };
        let max_iterations = 10 * (n + m) + 20;
        loop {
            // Step 1: the most violated constraint (scaled by its tolerance).
            let xmax = self.x[..n].iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let mut worst = 0.0;
            let mut ip = usize::MAX;
            for i in 0..m {
                if self.is_active[i] {
                    continue;
                }
                let s = dot(p.row(i), &self.x[..n]) - p.d[i];
                self.s[i] = s;
                let tol = self.feasibility * 1f64.max(p.d[i].abs()).max(self.tol[i] * xmax);
                if s < -tol {
                    let scaled = s / self.tol[i].max(f64::MIN_POSITIVE);
                    if scaled < worst {
                        worst = scaled;
                        ip = i;
                    }
                }
            }
            if ip == usize::MAX {
                return Ok(self.report(QpStatus::Optimal, warm_kept));
            }
            // Step 2: add constraint ip, dropping blocking constraints on the way.
            let q = self.active.len();
            self.u[q] = 0.0;
            loop {
                if self.iterations >= max_iterations {
                    return Ok(self.report(QpStatus::MaxIterations, warm_kept));
                }
                self.iterations += 1;
                let q = self.active.len();
                let np = p.row(ip);
                self.compute_d(np);
                let z_norm2 = self.update_z(q);
                self.update_r(q);
                // Partial step: the first active multiplier to reach zero.
                let mut t1 = f64::INFINITY;
                let mut l = usize::MAX;
                for k in 0..q {
                    if self.rv[k] > 0.0 {
                        let t = self.u[k] / self.rv[k];
                        if t < t1 {
                            t1 = t;
                            l = k;
                        }
                    }
                }
                let d_norm2: f64 = self.dv[..n].iter().map(|x| x * x).sum();
                let primal = z_norm2 > 1e-24 * d_norm2.max(f64::MIN_POSITIVE) && q < n;
                let t2 = if primal {
                    let znp = dot(&self.z[..n], np);
                    -self.s[ip] / znp
                } else {
                    f64::INFINITY
                };
                let t = t1.min(t2);
                if t == f64::INFINITY {
                    return Ok(self.report(QpStatus::Infeasible, warm_kept));
                }
                if !primal {
                    // A step in the dual only.
                    for k in 0..q {
                        self.u[k] -= t * self.rv[k];
                    }
                    self.u[q] += t;
                    self.drop_constraint(l);
                    continue;
                }
                for k in 0..n {
                    self.x[k] += t * self.z[k];
                }
                for k in 0..q {
                    self.u[k] -= t * self.rv[k];
                }
                self.u[q] += t;
                if t == t2 {
                    // Full step: ip becomes active.
                    let up = self.u[q];
                    if self.add_constraint(q) {
                        self.active.push(ip);
                        self.is_active[ip] = true;
                        self.u[q] = up;
                    } else {
                        // Numerically dependent: it cannot be made active.
                        return Ok(self.report(QpStatus::Infeasible, warm_kept));
                    }
                    break;
                }
                // Partial step: drop the blocking constraint, retry ip from the new point.
                let up = self.u[q];
                self.drop_constraint(l);
                let q = self.active.len();
                self.u[q] = up;
                self.s[ip] = dot(np, &self.x[..n]) - p.d[ip];
            }
        }
    }

    fn report(&self, status: QpStatus, warm: usize) -> QpReport {
        QpReport {
            status,
            iterations: self.iterations,
            active: self.active.len(),
            warm,
        }
    }

    /// Cholesky `H = LLᵀ` and `J = L⁻ᵀ` (upper triangular), in `self.j`.
    fn factor(&mut self, p: &QpProblem) -> Result<(), QpError> {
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

    fn jm(&self, row: usize, col: usize) -> f64 {
        self.j[row + col * self.nmax]
    }

    /// `x = −J Jᵀ g`.
    fn unconstrained(&mut self, p: &QpProblem) {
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
    fn compute_d(&mut self, np: &[f64]) {
        let (n, nm) = (self.n, self.nmax);
        for c in 0..n {
            let col = &self.j[c * nm..c * nm + n];
            self.dv[c] = dot(col, np);
        }
    }

    /// `z = J₂ d₂` (columns q..n); returns `‖d₂‖²`.
    fn update_z(&mut self, q: usize) -> f64 {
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
    fn update_r(&mut self, q: usize) {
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
    fn add_constraint(&mut self, q: usize) -> bool {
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
    fn drop_constraint(&mut self, k: usize) {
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

    /// Starts from the constraints of `warm`: adds the independent ones, solves the
    /// equality-constrained problem and drops negative multipliers. Returns how many it kept.
    fn warm_start(&mut self, p: &QpProblem, warm: &[usize]) -> usize {
        let (n, m, nm) = (p.n, p.m(), self.nmax);
        for &i in warm {
            if i >= m || self.is_active[i] || self.active.len() >= n {
                continue;
            }
            self.compute_d(p.row(i));
            let q = self.active.len();
            let d_norm2: f64 = self.dv[..n].iter().map(|x| x * x).sum();
            let mut d2: f64 = 0.0;
            for c in q..n {
                d2 += self.dv[c] * self.dv[c];
            }
            if d2 <= 1e-20 * d_norm2 {
                continue;
            }
            if self.add_constraint(q) {
                self.active.push(i);
                self.is_active[i] = true;
            }
        }
        loop {
            let q = self.active.len();
            if q == 0 {
                self.unconstrained(p);
                return 0;
            }
            // v = R⁻ᵀ b (forward substitution with Rᵀ), into tmp.
            for i in 0..q {
                let mut v = p.d[self.active[i]];
                for k in 0..i {
                    v -= self.r[k + i * nm] * self.tmp[k];
                }
                self.tmp[i] = v / self.r[i + i * nm];
            }
            // w = J₁ᵀ g (into dv), x = J₁ v − J₂ J₂ᵀ g.
            for c in 0..n {
                self.dv[c] = dot(&self.j[c * nm..c * nm + n], &p.g[..n]);
            }
            self.x[..n].fill(0.0);
            for c in 0..n {
                let coef = if c < q { self.tmp[c] } else { -self.dv[c] };
                let col = &self.j[c * nm..c * nm + n];
                for (xi, jc) in self.x[..n].iter_mut().zip(col) {
                    *xi += jc * coef;
                }
            }
            // u = R⁻¹ (v + w).
            for i in 0..q {
                self.dv[i] += self.tmp[i];
            }
            self.update_r(q);
            let mut worst = 0.0;
            let mut drop = usize::MAX;
            for k in 0..q {
                self.u[k] = self.rv[k];
                if self.rv[k] < worst {
                    worst = self.rv[k];
                    drop = k;
                }
            }
            if drop == usize::MAX {
                self.iterations += q;
                return q;
            }
            self.iterations += 1;
            self.drop_constraint(drop);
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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
