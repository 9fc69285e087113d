//! The torques of eq. (2): `τ* = (N_sᵀSᵀ)⁺ N_sᵀ b`, `b = M q̈₁ + h − J_fᵀ f_f*`, without
//! forming `N_s` or its pseudo-inverse.
//!
//! `N_s = I − J_s⁺J_s` is the orthogonal projector onto `null(J_s)`, so `N_sᵀ x = 0` exactly
//! when `x ∈ range(J_sᵀ)`. The solutions of `N_sᵀSᵀτ = N_sᵀ b` are therefore the τ for which
//! some supporting force `f_s` gives `Sᵀτ = b − J_sᵀ f_s`: split by rows into the floating base
//! and the joints (`J_s = [J_b J_j]`),
//!
//! ```text
//! J_bᵀ f_s = b_b                      (6 equations: the supporting rows must hold the base)
//! τ = b_j − J_jᵀ f_s
//! ```
//!
//! With `f_s = (J_bᵀ)⁺ b_b + W y`, `W` a basis of `null(J_bᵀ)` (the internal forces between
//! supports), the least-norm τ — the one `(N_sᵀSᵀ)⁺` picks, truncating the singular values that
//! are zero by design when more than 6 rows support — is
//! `τ = (I − P) c`, `c = b_j − J_jᵀ (J_bᵀ)⁺ b_b`, `P` the orthogonal projector onto
//! `range(J_jᵀ W)`, and `y = (J_jᵀ W)⁺ c`. Eq. (2) has a solution iff `rank(J_b) = 6` (the
//! paper's "k_s ≥ 6"), which this checks: the systems solved are 6 × k_s and n × (k_s − 6).
//! The implied `f_s` is returned too: the supporting forces the rigid-contact model predicts.
//!
//! **The constrained choice of `y`** ([`TorqueSolver::solve_constrained`]). Every `y` gives the
//! same `q̈₁` and `f_f`; only the supporting forces and τ change. Contact limits (`limits.rs`:
//! friction pyramids, minimum normal forces, CoP in the soles) are linear in `f_s`, hence in
//! `y`, and so are torque limits (`τ = c − J_jᵀW y`). So `y` solves the dense QP
//!
//! ```text
//! min ‖c − A y‖² + ρ‖y‖²   s.t.   G (f0 + W y) ≥ e,   −τ_max ≤ c − A y ≤ τ_max,   A = J_jᵀ W
//! ```
//!
//! (`ρ = 1e-12·tr(AᵀA)/(k_s−6)` keeps the Hessian definite when `A` loses rank) by the dual
//! active-set solver of `qp/`, warm-started from the previous step's active set. Its
//! unconstrained minimum is the least-norm `y` above. If no `y` satisfies every row, the
//! least-violating one is taken: a slack `t ≥ 0` added to every row, `min ‖τ‖² + w t²` with
//! `w` large, which minimises the largest violation (in newtons: the rows are unit-scaled).

use nalgebra::{DMatrix, DMatrixView, DVector};
use pfc_dynamics::linalg::{Cod, Tolerance};

use crate::error::ControlError;
use crate::qp::ActiveSetQp;

mod internal_forces;
pub use internal_forces::{QpInfo, QpOutcome, SupportRow};

/// Workspace of the torque solve (allocated once).
#[derive(Debug, Clone)]
pub struct TorqueSolver {
    n: usize,
    svd_b: Cod,
    svd_w: Cod,
    jb_t: DMatrix<f64>,
    jw: DMatrix<f64>,
    w: DMatrix<f64>,
    f0: DVector<f64>,
    y: DVector<f64>,
    c: DVector<f64>,
    // The constrained choice.
    qp: ActiveSetQp,
    qp_h: Vec<f64>,
    qp_g: Vec<f64>,
    qp_c: Vec<f64>,
    qp_d: Vec<f64>,
    warm: [Vec<usize>; 2],
    active: Vec<usize>,
    base_rank: usize,
    info: QpInfo,
}

impl TorqueSolver {
    /// A workspace for `nv` velocities (`n = nv − 6` joints) and up to `max_rows` supporting
    /// rows.
    pub fn new(nv: usize, max_rows: usize, tolerance: Tolerance) -> Self {
        Self::with_limits(nv, max_rows, 0, tolerance)
    }

    /// A workspace for `nv` velocities, up to `max_rows` supporting rows and up to
    /// `max_support_rows` inequalities on them (plus two per joint for the torque limits).
    pub fn with_limits(
        nv: usize,
        max_rows: usize,
        max_support_rows: usize,
        tolerance: Tolerance,
    ) -> Self {
        let n = nv - 6;
        let nmax = max_rows.saturating_sub(6) + 1;
        let mmax = max_support_rows + 2 * n + 1;
        Self {
            n,
            svd_b: Cod::new(6, max_rows).with_tolerance(tolerance),
            svd_w: Cod::new(n, max_rows).with_tolerance(tolerance),
            jb_t: DMatrix::zeros(6, max_rows),
            jw: DMatrix::zeros(n, max_rows),
            w: DMatrix::zeros(max_rows, max_rows),
            f0: DVector::zeros(max_rows),
            y: DVector::zeros(max_rows),
            c: DVector::zeros(n),
            qp: ActiveSetQp::new(nmax, mmax),
            qp_h: vec![0.0; nmax * nmax],
            qp_g: vec![0.0; nmax],
            qp_c: vec![0.0; mmax * nmax],
            qp_d: vec![0.0; mmax],
            warm: [Vec::with_capacity(nmax), Vec::with_capacity(nmax)],
            active: Vec::with_capacity(nmax),
            base_rank: 0,
            info: QpInfo::default(),
        }
    }

    /// The rank of the supporting rows' base block `J_b` in the last solve.
    pub fn last_base_rank(&self) -> usize {
        self.base_rank
    }

    /// What the QP did in the last solve.
    pub fn qp_info(&self) -> QpInfo {
        self.info
    }

    /// Changes the pseudo-inverse tolerance.
    pub fn set_tolerance(&mut self, tolerance: Tolerance) {
        self.svd_b.set_tolerance(tolerance);
        self.svd_w.set_tolerance(tolerance);
    }

    /// The rank of the base columns of `J_s` (k_s × nv): 6 when the supporting rows can hold
    /// the floating base.
    pub fn base_rank(&mut self, j_s: &DMatrixView<f64>) -> Result<usize, ControlError> {
        let ks = j_s.nrows();
        if ks == 0 {
            return Ok(0);
        }
        self.load_base(j_s);
        self.svd_b.compute(&self.jb_t.columns(0, ks))?;
        self.base_rank = self.svd_b.rank();
        Ok(self.base_rank)
    }

    fn load_base(&mut self, j_s: &DMatrixView<f64>) {
        for r in 0..j_s.nrows() {
            for c in 0..6 {
                self.jb_t[(c, r)] = j_s[(r, c)];
            }
        }
    }

    /// Solves for the least-norm τ (n) and the implied supporting forces `f_s` (k_s) given the
    /// supporting rows `J_s` (k_s × nv) and `b = M q̈₁ + h − J_fᵀ f_f*` (nv).
    pub fn solve(
        &mut self,
        j_s: &DMatrixView<f64>,
        b: &DVector<f64>,
        tau: &mut DVector<f64>,
        f_s: &mut [f64],
    ) -> Result<(), ControlError> {
        self.solve_constrained(j_s, b, None, tau, f_s)
    }

    /// As [`TorqueSolver::solve`], with `y` chosen by the QP when `limits` is given:
    /// `(rows, torque_limits, slot)` are the inequalities on `f_s`, the joints' torque bounds
    /// (infinite: none; `&[]`: not in the QP) and the warm-start slot (one per row layout
    /// solved in a step). See the module documentation.
    pub fn solve_constrained(
        &mut self,
        j_s: &DMatrixView<f64>,
        b: &DVector<f64>,
        limits: Option<(&[SupportRow], &[f64], usize)>,
        tau: &mut DVector<f64>,
        f_s: &mut [f64],
    ) -> Result<(), ControlError> {
        let ks = j_s.nrows();
        let rank = self.base_rank(j_s)?;
        if rank < 6 {
            return Err(ControlError::CannotHoldBase { rank });
        }
        let n = self.n;
        let j_j = j_s.columns(6, n);
        // f0 = (J_bᵀ)⁺ b_b, c = b_j − J_jᵀ f0.
        let mut f0 = self.f0.rows_mut(0, ks);
        self.svd_b.solve_min_norm(&b.rows(0, 6), &mut f0)?;
        self.c.copy_from(&b.rows(6, n));
        self.c.gemv_tr(-1.0, &j_j, &self.f0.rows(0, ks), 1.0);
        tau.copy_from(&self.c);
        f_s[..ks].copy_from_slice(self.f0.rows(0, ks).as_slice());
        self.info = QpInfo {
            outcome: if limits.is_some() {
                QpOutcome::Free
            } else {
                QpOutcome::Off
            },
            ..QpInfo::default()
        };
        let nw = ks - 6;
        if nw == 0 {
            return Ok(());
        }
        let w = self.svd_b.null_space();
        self.w.view_mut((0, 0), (ks, nw)).copy_from(&w);
        // J_jᵀ W (n × nw).
        let mut jw = self.jw.columns_mut(0, nw);
        jw.gemm_tr(1.0, &j_j, &self.w.view((0, 0), (ks, nw)), 0.0);
        let chosen = match limits {
            Some((rows, tau_max, slot)) if !rows.is_empty() || !tau_max.is_empty() => {
                self.choose_y(nw, rows, tau_max, slot.min(1))
            }
            _ => false,
        };
        if !chosen {
            // y = (J_jᵀ W)⁺ c: the least-norm τ.
            self.svd_w.compute(&self.jw.columns(0, nw))?;
            let mut y = self.y.rows_mut(0, nw);
            self.svd_w.solve_min_norm(&self.c, &mut y)?;
        }
        // τ = c − J_jᵀ W y, f_s = f0 + W y.
        tau.gemv(-1.0, &self.jw.columns(0, nw), &self.y.rows(0, nw), 1.0);
        let mut fs = nalgebra::DVectorViewMut::from_slice(&mut f_s[..ks], ks);
        fs.gemv(
            1.0,
            &self.w.view((0, 0), (ks, nw)),
            &self.y.rows(0, nw),
            1.0,
        );
        Ok(())
    }
}
