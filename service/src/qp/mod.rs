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

mod factor;

use thiserror::Error;

use factor::dot;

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
        self.check(p)?;
        let (n, m) = (p.n, p.m());
        let warm_kept = self.start(p, warm)?;
        let max_iterations = 10 * (n + m) + 20;
        loop {
            let ip = self.most_violated(p);
            if ip == usize::MAX {
                return Ok(self.report(QpStatus::Optimal, warm_kept));
            }
            if let Some(status) = self.add_violated(p, ip, max_iterations) {
                return Ok(self.report(status, warm_kept));
            }
        }
    }

    /// Refuses a problem over the capacity or with a number that is not finite.
    fn check(&self, p: &QpProblem) -> Result<(), QpError> {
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
        Ok(())
    }

    /// Factors `H`, takes the unconstrained minimum and the warm start; returns the number
    /// of warm constraints kept.
    fn start(&mut self, p: &QpProblem, warm: &[usize]) -> Result<usize, QpError> {
        let (n, m) = (p.n, p.m());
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
        Ok(if warm.is_empty() {
            0
        } else {
            self.warm_start(p, warm)
        })
    }

    /// Step 1: the most violated inactive constraint (scaled by its tolerance), or
    /// `usize::MAX` when none is violated (the slacks `s` of the inactive ones updated).
    fn most_violated(&mut self, p: &QpProblem) -> usize {
        let (n, m) = (p.n, p.m());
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
        ip
    }

    /// Step 2: adds the violated constraint `ip`, dropping blocking constraints on the way;
    /// None once it is active, else how the solve ends.
    fn add_violated(
        &mut self,
        p: &QpProblem,
        ip: usize,
        max_iterations: usize,
    ) -> Option<QpStatus> {
        let n = p.n;
        let q = self.active.len();
        self.u[q] = 0.0;
        loop {
            if self.iterations >= max_iterations {
                return Some(QpStatus::MaxIterations);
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
                return Some(QpStatus::Infeasible);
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
                    return Some(QpStatus::Infeasible);
                }
                return None;
            }
            // Partial step: drop the blocking constraint, retry ip from the new point.
            let up = self.u[q];
            self.drop_constraint(l);
            let q = self.active.len();
            self.u[q] = up;
            self.s[ip] = dot(np, &self.x[..n]) - p.d[ip];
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
