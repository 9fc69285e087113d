//! The strict priority hierarchy of eq. (2), in null-space-basis form.
//!
//! Eq. (2) computes, from the lowest priority `i = N` (the constraints `J_c`) up to `i = 1`,
//! `q̈ᵢ = q̈ᵢ₊₁ + (Jᵢ N_p(i))⁺ (ẍᵢ* − J̇ᵢq̇ − Jᵢ q̈ᵢ₊₁)` with the projectors
//! `N_p(i) = N_p(i+1) − (Jᵢ₊₁N_p(i+1))⁺ Jᵢ₊₁N_p(i+1)`, `N_p(N) = I`. Each `N_p` is the orthogonal
//! projector onto what the levels above leave free, so `N_p = Z Zᵀ` for an orthonormal basis `Z`
//! (nv × r), and `(J N_p)⁺ = Z (J Z)⁺` exactly. Working with `Z` is cheaper (`J Z` is
//! m × r with r shrinking level by level) and keeps every projector exactly orthogonal:
//!
//! ```text
//! Z ← I;  q̈ ← 0
//! for each level (J, ẍ* − J̇q̇), constraints first:
//!     A = J Z;  q̈ ← q̈ + Z A⁺ (ẍ* − J̇q̇ − J q̈);  Z ← Z · null(A)
//! ```
//!
//! (The paper numbers the levels from the bottom; here they are pushed from the top.)

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut, DVector};
use pfc_dynamics::linalg::{Cod, LinalgError, Tolerance};

/// Workspace of the hierarchy for one robot (allocated once).
#[derive(Debug, Clone)]
pub struct Hierarchy {
    nv: usize,
    svd: Cod,
    z: DMatrix<f64>,
    zw: DMatrix<f64>,
    a: DMatrix<f64>,
    e: DVector<f64>,
    x: DVector<f64>,
    free: usize,
    /// `Z = I` (no level pushed since the reset): `J Z = J` and `Z W = W`, no products.
    identity: bool,
}

/// What one level achieved.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LevelReport {
    /// Rank of `J Z`: the DoFs this level used.
    pub rank: usize,
    /// DoFs left to the levels below.
    pub free: usize,
}

impl Hierarchy {
    /// A workspace for `nv` velocities and levels of up to `max_rows` rows.
    pub fn new(nv: usize, max_rows: usize, tolerance: Tolerance) -> Self {
        Self {
            nv,
            svd: Cod::new(max_rows.max(nv), nv).with_tolerance(tolerance),
            z: DMatrix::identity(nv, nv),
            zw: DMatrix::zeros(nv, nv),
            a: DMatrix::zeros(max_rows.max(nv), nv),
            e: DVector::zeros(max_rows.max(nv)),
            x: DVector::zeros(nv),
            free: nv,
            identity: true,
        }
    }

    /// Changes the pseudo-inverse tolerance.
    pub fn set_tolerance(&mut self, tolerance: Tolerance) {
        self.svd.set_tolerance(tolerance);
    }

    /// Starts a new hierarchy: `Z = I`, `q̈ = 0`.
    pub fn reset(&mut self, qdd: &mut DVector<f64>) {
        self.z.fill_with_identity();
        self.free = self.nv;
        self.identity = true;
        qdd.fill(0.0);
    }

    /// DoFs not yet used by the levels pushed so far.
    pub fn free(&self) -> usize {
        self.free
    }

    /// Pushes the next level (below every level pushed before): `J q̈ = rhs` with `J` m × nv
    /// and `rhs` the first m entries of `rhs`, solved in the least-squares sense within what
    /// the higher levels leave free. Updates `q̈` and the free basis.
    pub fn push(
        &mut self,
        j: &DMatrixView<f64>,
        rhs: &[f64],
        qdd: &mut DVector<f64>,
    ) -> Result<LevelReport, LinalgError> {
        let (m, r) = (j.nrows(), self.free);
        if m == 0 || r == 0 {
            return Ok(LevelReport { rank: 0, free: r });
        }
        let z = self.z.columns(0, r);
        let mut a = self.a.view_mut((0, 0), (m, r));
        let identity = self.identity;
        if identity {
            a.copy_from(j);
        } else {
            mul_to(j, &z, &mut a);
        }
        let mut e = self.e.rows_mut(0, m);
        e.copy_from_slice(&rhs[..m]);
        e.gemv(-1.0, j, qdd, 1.0);
        self.svd.compute(&self.a.view((0, 0), (m, r)))?;
        let mut x = self.x.rows_mut(0, r);
        self.svd.solve_min_norm(&self.e.rows(0, m), &mut x)?;
        if identity {
            *qdd += &self.x.rows(0, r);
        } else {
            qdd.gemv(1.0, &self.z.columns(0, r), &self.x.rows(0, r), 1.0);
        }
        let rank = self.svd.rank();
        let left = r - rank;
        if left > 0 {
            let w = self.svd.null_space();
            let mut zw = self.zw.columns_mut(0, left);
            if identity {
                zw.copy_from(&w);
            } else {
                mul_to(&self.z.columns(0, r), &w, &mut zw);
            }
            std::mem::swap(&mut self.z, &mut self.zw);
        }
        self.free = left;
        self.identity = false;
        Ok(LevelReport { rank, free: left })
    }

    /// Pushes a level whose Jacobian is the identity (a posture task over all `nv`):
    /// `J Z = Z` has orthonormal columns, so `(J Z)⁺ = Zᵀ` and no decomposition is needed:
    /// `q̈ ← q̈ + Z Zᵀ (rhs − q̈)`. Nothing is left free below it.
    pub fn push_identity(&mut self, rhs: &[f64], qdd: &mut DVector<f64>) -> LevelReport {
        let (nv, r) = (self.nv, self.free);
        if r == 0 {
            return LevelReport { rank: 0, free: 0 };
        }
        let mut e = self.e.rows_mut(0, nv);
        e.copy_from_slice(&rhs[..nv]);
        e -= &*qdd;
        let mut x = self.x.rows_mut(0, r);
        x.gemv_tr(1.0, &self.z.columns(0, r), &self.e.rows(0, nv), 0.0);
        qdd.gemv(1.0, &self.z.columns(0, r), &self.x.rows(0, r), 1.0);
        self.free = 0;
        self.identity = false;
        LevelReport { rank: r, free: 0 }
    }
}

/// `c = a·b`, column by column. nalgebra's `gemm` on dynamic sizes goes through
/// matrixmultiply, whose packing buffers are allocated on every call; `gemv` is not.
fn mul_to(a: &DMatrixView<f64>, b: &DMatrixView<f64>, c: &mut DMatrixViewMut<f64>) {
    for k in 0..b.ncols() {
        c.column_mut(k).gemv(1.0, a, &b.column(k), 0.0);
    }
}
