//! The constrained choice of the internal forces `y` (see the parent module): the dense QP
//!
//! ```text
//! min ‖c − A y‖² + ρ‖y‖²   s.t.   G (f0 + W y) ≥ e,   −τ_max ≤ c − A y ≤ τ_max,   A = J_jᵀ W
//! ```
//!
//! built in the torque solver's buffers and solved by `qp/`, and its least-violating
//! fallback when no `y` meets every row.

use super::TorqueSolver;
use crate::qp::{QpProblem, QpReport, QpStatus};

/// One inequality on the supporting forces: `Σₖ coef[k]·f_s[col[k]] ≥ e` (at most 6 terms:
/// the rows of one contact).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SupportRow {
    /// Indices into `f_s`.
    pub col: [u16; 6],
    /// Coefficients.
    pub coef: [f64; 6],
    /// Terms used.
    pub len: u8,
    /// Bound.
    pub e: f64,
}

/// How the internal forces of the last solve were chosen (the wire's enum: `off`, `free`,
/// `optimal`, `infeasible`, `failed`).
pub use pfc_proto::messages::QpOutcomeView as QpOutcome;

/// What the QP did in the last solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QpInfo {
    /// How `y` was chosen.
    pub outcome: QpOutcome,
    /// Active-set changes.
    pub iterations: usize,
    /// Active constraints at the solution.
    pub active: usize,
    /// Constraints in the QP.
    pub constraints: usize,
    /// Largest violation of a QP row at the chosen `y` (unit-scaled rows: N, N·m), ≥ 0.
    pub violation: f64,
}

/// Weight of the slack of the least-violating fallback, relative to the Hessian's trace.
const SLACK_WEIGHT: f64 = 1e8;

impl TorqueSolver {
    /// Builds and solves the QP over `y` (into `self.y`); false if it gave no usable `y` (the
    /// caller then takes the least-norm one).
    pub(super) fn choose_y(
        &mut self,
        nw: usize,
        rows: &[SupportRow],
        tau_max: &[f64],
        slot: usize,
    ) -> bool {
        let n = self.n;
        if rows.len() + 2 * n + 1 > self.qp_d.len() {
            self.info.outcome = QpOutcome::Failed;
            return false;
        }
        let trace = self.fill_objective(nw);
        let m = self.fill_rows(nw, rows, tau_max);
        self.info.constraints = m;
        if m == 0 {
            return false;
        }
        if !self.solve_qp(nw, m, slot, trace) {
            return false;
        }
        // The largest violation at the chosen y.
        let y = &self.y.as_slice()[..nw];
        self.info.violation = (0..m)
            .map(|i| {
                let row = &self.qp_c[i * nw..(i + 1) * nw];
                self.qp_d[i] - row.iter().zip(y).map(|(a, b)| a * b).sum::<f64>()
            })
            .fold(0.0, f64::max);
        true
    }

    /// `H = AᵀA + ρI` (column-major nw × nw) and `g = −Aᵀc`; returns the trace of `AᵀA`.
    fn fill_objective(&mut self, nw: usize) -> f64 {
        let a = self.jw.columns(0, nw);
        let mut trace = 0.0;
        for j in 0..nw {
            for i in j..nw {
                let v = a.column(i).dot(&a.column(j));
                self.qp_h[i + j * nw] = v;
                self.qp_h[j + i * nw] = v;
            }
            trace += self.qp_h[j + j * nw];
            self.qp_g[j] = -a.column(j).dot(&self.c);
        }
        let rho = 1e-12 * trace / nw as f64 + f64::MIN_POSITIVE;
        for j in 0..nw {
            self.qp_h[j + j * nw] += rho;
        }
        trace
    }

    /// The rows: `G (f0 + W y) ≥ e → (G W) y ≥ e − G f0`, and the torque bounds on `c − A y`;
    /// returns their number.
    fn fill_rows(&mut self, nw: usize, rows: &[SupportRow], tau_max: &[f64]) -> usize {
        let mut m = 0;
        for r in rows {
            let crow = &mut self.qp_c[m * nw..(m + 1) * nw];
            crow.fill(0.0);
            let mut d = r.e;
            for k in 0..r.len as usize {
                let (col, coef) = (r.col[k] as usize, r.coef[k]);
                d -= coef * self.f0[col];
                for (j, x) in crow.iter_mut().enumerate() {
                    *x += coef * self.w[(col, j)];
                }
            }
            self.qp_d[m] = d;
            m += 1;
        }
        for (k, &limit) in tau_max.iter().enumerate().take(self.n) {
            if !limit.is_finite() {
                continue;
            }
            for (sign, row) in [(1.0, m), (-1.0, m + 1)] {
                for j in 0..nw {
                    self.qp_c[row * nw + j] = sign * self.jw[(k, j)];
                }
                self.qp_d[row] = sign * self.c[k] - limit;
            }
            m += 2;
        }
        m
    }

    /// Solves the QP of `nw` variables and `m` rows into `self.y` (the least-violating `y`
    /// when it is infeasible); false if it gave no usable `y`.
    fn solve_qp(&mut self, nw: usize, m: usize, slot: usize, trace: f64) -> bool {
        let Some((report, steady)) = self.solve_path_free(nw, m, slot) else {
            self.info.outcome = QpOutcome::Failed;
            self.warm[slot].clear();
            return false;
        };
        self.info.iterations = report.iterations;
        self.info.active = report.active;
        match report.status {
            QpStatus::Optimal => {
                self.info.outcome = QpOutcome::Optimal;
                if !steady && !self.resolve_sorted(nw, m, slot) {
                    self.info.outcome = QpOutcome::Failed;
                    self.warm[slot].clear();
                    return false;
                }
                self.y.rows_mut(0, nw).copy_from_slice(self.qp.x());
            }
            QpStatus::MaxIterations => {
                self.info.outcome = QpOutcome::Failed;
                self.warm[slot].clear();
                return false;
            }
            QpStatus::Infeasible => {
                self.info.outcome = QpOutcome::Infeasible;
                self.warm[slot].clear();
                if !self.least_violating(nw, m, trace) {
                    self.info.outcome = QpOutcome::Failed;
                    return false;
                }
            }
        }
        true
    }

    /// The answer is a function of the problem alone, not of the path (the warm start of a
    /// previous step): a warm solve that only re-added the sorted warm set is the solve from
    /// that set (`steady`); any other solve is redone cold. None if the solve failed.
    fn solve_path_free(&mut self, nw: usize, m: usize, slot: usize) -> Option<(QpReport, bool)> {
        let problem = problem(&self.qp_h, &self.qp_g, &self.qp_c, &self.qp_d, nw, m);
        let warm_solve = self.qp.solve(&problem, &self.warm[slot]);
        let steady = match &warm_solve {
            Ok(r) => {
                self.active.clear();
                self.active.extend_from_slice(self.qp.active_set());
                self.active.sort_unstable();
                r.status == QpStatus::Optimal
                    && r.iterations == r.warm
                    && self.active == self.warm[slot]
            }
            Err(_) => false,
        };
        let report = if steady || self.warm[slot].is_empty() {
            warm_solve
        } else {
            self.qp.solve(&problem, &[])
        };
        report.ok().map(|r| (r, steady))
    }

    /// An optimum found by a search is solved once more from its active set, sorted (the next
    /// warm start); false if that solve is not optimal.
    fn resolve_sorted(&mut self, nw: usize, m: usize, slot: usize) -> bool {
        self.warm[slot].clear();
        self.warm[slot].extend_from_slice(self.qp.active_set());
        self.warm[slot].sort_unstable();
        let problem = problem(&self.qp_h, &self.qp_g, &self.qp_c, &self.qp_d, nw, m);
        match self.qp.solve(&problem, &self.warm[slot]) {
            Ok(r) if r.status == QpStatus::Optimal => {
                self.info.iterations += r.iterations;
                self.info.active = r.active;
                true
            }
            _ => false,
        }
    }

    /// The least-violating `y`: the QP of `m` rows with one slack `t ≥ 0` on every row,
    /// `min ½‖·‖_H² + ½ w t²`, rebuilt in place (nw + 1 variables, m + 1 rows).
    fn least_violating(&mut self, nw: usize, m: usize, trace: f64) -> bool {
        let nt = nw + 1;
        // H: move the nw × nw block to stride nt, add the slack's weight.
        for j in (0..nw).rev() {
            for i in (0..nw).rev() {
                self.qp_h[i + j * nt] = self.qp_h[i + j * nw];
            }
        }
        for k in 0..nt {
            self.qp_h[nw + k * nt] = 0.0;
            self.qp_h[k + nw * nt] = 0.0;
        }
        self.qp_h[nw + nw * nt] = SLACK_WEIGHT * (1.0 + trace);
        self.qp_g[nw] = 0.0;
        // C: rows to stride nt with a 1 for the slack; then t ≥ 0.
        for i in (0..m).rev() {
            for j in (0..nw).rev() {
                self.qp_c[i * nt + j] = self.qp_c[i * nw + j];
            }
            self.qp_c[i * nt + nw] = 1.0;
        }
        self.qp_c[m * nt..(m + 1) * nt].fill(0.0);
        self.qp_c[m * nt + nw] = 1.0;
        self.qp_d[m] = 0.0;
        let problem = QpProblem {
            n: nt,
            h: &self.qp_h[..nt * nt],
            g: &self.qp_g[..nt],
            c: &self.qp_c[..(m + 1) * nt],
            d: &self.qp_d[..m + 1],
        };
        match self.qp.solve(&problem, &[]) {
            Ok(r) if r.status == QpStatus::Optimal => {
                self.info.iterations += r.iterations;
                self.info.active = r.active;
                self.y.rows_mut(0, nw).copy_from_slice(&self.qp.x()[..nw]);
                // Restore the rows without the slack, for the violation report.
                for i in 0..m {
                    for j in 0..nw {
                        self.qp_c[i * nw + j] = self.qp_c[i * nt + j];
                    }
                }
                true
            }
            _ => false,
        }
    }
}

/// The QP of `n` variables and `m` rows held in the solver's buffers.
fn problem<'a>(
    h: &'a [f64],
    g: &'a [f64],
    c: &'a [f64],
    d: &'a [f64],
    n: usize,
    m: usize,
) -> QpProblem<'a> {
    QpProblem {
        n,
        h: &h[..n * n],
        g: &g[..n],
        c: &c[..m * n],
        d: &d[..m],
    }
}
