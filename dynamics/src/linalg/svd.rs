//! One-sided Jacobi (Hestenes) SVD on preallocated buffers.

use nalgebra::{DMatrixView, DVectorView, Dim, Matrix, RawStorage, RawStorageMut};

use super::error::{check_capacity, check_dims, LinalgError};
use super::kernels::{
    apply_householder, axpy, dot, make_householder, rotate, scal, swap_columns, two_columns_mut,
};
use super::tolerance::Tolerance;

/// Sweeps after which [`JacobiSvd::compute`] gives up. Finite input converges in well under 20.
const MAX_SWEEPS: usize = 60;

/// Columns of `X` whose norm is at most this (the input being scaled so that
/// `max |aᵢⱼ| ∈ [1, 2)`) are taken as exactly zero: they are not rotated, their singular value is
/// reported as 0, and their singular vector is replaced by an orthonormal completion. (Step 2 of
/// the method already zeroes anything below `√p·ε`; this guards the arithmetic: `α·β` stays a
/// normal number.)
const TINY: f64 = 1e-75;

/// Thin singular value decomposition `A = U Σ Vᵀ` of an `m×n` matrix by one-sided Jacobi
/// (Hestenes) rotations, on buffers allocated once by [`JacobiSvd::new`].
///
/// # Result
/// With `k = min(m, n)`: `U` is `m×k` with orthonormal columns, `Σ = diag(σ₀ ≥ σ₁ ≥ … ≥ σ_{k−1}
/// ≥ 0)`, `V` is `n×k` with orthonormal columns (`n×n`, i.e. complete, when `m ≥ n`). Singular
/// vectors of zero singular values are still orthonormal (completed by Gram–Schmidt on unit
/// vectors). The numerical rank `r` follows the [`Tolerance`] held by the workspace.
///
/// # Method
/// Drmač–Veselić's preconditioned one-sided Jacobi:
///
/// 1. `G = A` if `m ≥ n`, else `G = Aᵀ`, so `G` is `p×q`, `p = max(m, n)`, `q = min(m, n)`;
///    it is scaled by a power of two (exactly) so that squared norms cannot overflow or
///    underflow.
/// 2. Householder QR with column pivoting `G P = Q R`. The trailing block is dropped once
///    `√(q−k)·max_j ‖G⁽ᵏ⁾[k.., j]‖ ≤ √p·ε·max_j ‖gⱼ‖` (a perturbation at the level of the
///    rounding errors of the QR itself): the corresponding singular values come out as exactly
///    0 and their vectors as the matching columns of `Q` and `P`.
/// 3. One-sided Jacobi (Hestenes) on `X = Rᵀ` (`q×q`): for pairs of columns `xᵢ, xⱼ`
///
///    ```text
///    α = ‖xᵢ‖², β = ‖xⱼ‖², γ = xᵢᵀxⱼ,  ζ = (β − α) / 2γ,  t = sign(ζ) / (|ζ| + √(1 + ζ²)),
///    c = 1/√(1 + t²),  s = c·t,  [xᵢ xⱼ] ← [xᵢ xⱼ]·[c s; −s c],  α ← α − tγ,  β ← β + tγ
///    ```
///
///    makes them orthogonal; the same rotations accumulate in `J` (from `I`). A pair is skipped
///    when `|γ| ≤ √q·ε·√(αβ)` (LAPACK `dgesvj`'s criterion) and the iteration stops after a
///    sweep without any rotation, so every pair of final columns is orthogonal to `√q·ε` in
///    cosine: `X J = Ũ Σ`, `σᵢ = ‖xᵢ‖`. The pairs follow a round-robin ordering (each round a
///    set of disjoint pairs, processed in batches).
/// 4. `Rᵀ = Ũ Σ Jᵀ` gives `G = Q R Pᵀ = (Q J) Σ (P Ũ)ᵀ`: the left singular vectors of `G` are
///    `Q J` (the reflectors applied to `J`), the right ones `P Ũ` (a row permutation). For
///    `m ≥ n`, `U = QJ`, `V = PŨ`; for `m < n`, `U = PŨ`, `V = QJ`.
///
/// The QR step shrinks the rotated columns from length `p` to `q` and, on rank-deficient input,
/// removes the null columns from the iteration; on `Rᵀ` the iteration usually needs fewer sweeps
/// than on `G` (markedly so on rank-deficient or graded input; 6–8 sweeps on dense random
/// matrices of these sizes, the last one only checking convergence).
///
/// The method is backward stable (`‖A − UΣVᵀ‖ ≈ ε‖A‖`) and, down to the cut of step 2, computes
/// the small singular values of `A = B D` (`B` well conditioned, `D` diagonal) to high relative
/// accuracy.
///
/// # Cost
/// About `2pq²` flops for the QR, `7q³` per sweep of Jacobi (`q²/2` pairs, each an inner
/// product and a rotation of two stacked columns of `X` and `J`) and `4pq²` for `QJ`.
///
/// # Allocation
/// None after [`JacobiSvd::new`]: every method works in the buffers sized for
/// `max_rows × max_cols`; any `m ≤ max_rows`, `n ≤ max_cols` can be decomposed, in any order.
#[derive(Debug, Clone)]
pub struct JacobiSvd {
    max_rows: usize,
    max_cols: usize,
    /// `m` of the current decomposition (0 when there is none).
    rows: usize,
    /// `n` of the current decomposition (0 when there is none).
    cols: usize,
    /// `m < n`: the rotations ran on `Aᵀ`.
    transposed: bool,
    valid: bool,
    /// `p×q`, column stride `p`: `G`, then its Householder QR (`R` on and above the diagonal,
    /// the reflectors below).
    qr: Vec<f64>,
    /// `q` Householder coefficients of the QR.
    qr_tau: Vec<f64>,
    /// `q` column permutation of the QR.
    perm: Vec<usize>,
    /// `q` partial column norms of the QR, and their values at the last recomputation.
    vn1: Vec<f64>,
    vn2: Vec<f64>,
    /// `2q₄×q` with `q₄ = q` rounded up to a multiple of 4, column stride `2q₄`: `X = Rᵀ`
    /// (rows `0..q`, normalised to `Ũ` at the end) stacked over the accumulated rotations `J`
    /// (rows `q₄..q₄+q`), zero-padded, so that one rotation is one loop over a contiguous,
    /// remainder-free column.
    xw: Vec<f64>,
    /// `p×q`, column stride `p`: the left singular vectors `Q·J` of `G` (`U`, or `V` if wide).
    left: Vec<f64>,
    /// `q×q`: the right singular vectors `P·Ũ` of `G` (`V`, or `U` if wide).
    right: Vec<f64>,
    /// `q` singular values, descending.
    sigma: Vec<f64>,
    /// `q` squared column norms during the sweeps.
    norms: Vec<f64>,
    /// `p` scratch entries.
    scratch: Vec<f64>,
    /// `max_rows` entries: a right-hand side, contiguous.
    rhs: Vec<f64>,
    /// `max_cols` entries: a solution, contiguous.
    sol: Vec<f64>,
    /// The rotations of one round.
    round: Round,
    /// `n×r` Householder vectors of the row-space basis (null space of a wide matrix).
    hh: Vec<f64>,
    /// `r` Householder coefficients.
    tau: Vec<f64>,
    /// `n×(n−r)` null-space basis of a wide matrix.
    null: Vec<f64>,
    null_ready: bool,
    tolerance: Tolerance,
    rank: usize,
    sweeps: usize,
}

impl JacobiSvd {
    /// A workspace for matrices of up to `max_rows × max_cols`, with the default [`Tolerance`].
    ///
    /// This is the only allocation: about `2pq + 3q² + nq + n²` doubles with
    /// `p = max(max_rows, max_cols)`, `q = min(max_rows, max_cols)`, `n = max_cols`
    /// (≈ 90 KB for 40×40).
    pub fn new(max_rows: usize, max_cols: usize) -> Self {
        let p = max_rows.max(max_cols);
        let q = max_rows.min(max_cols);
        Self {
            max_rows,
            max_cols,
            rows: 0,
            cols: 0,
            transposed: false,
            valid: false,
            qr: vec![0.0; p * q],
            qr_tau: vec![0.0; q],
            perm: vec![0; q],
            vn1: vec![0.0; q],
            vn2: vec![0.0; q],
            xw: vec![0.0; 2 * q.next_multiple_of(4) * q],
            left: vec![0.0; p * q],
            right: vec![0.0; q * q],
            sigma: vec![0.0; q],
            norms: vec![0.0; q],
            scratch: vec![0.0; p],
            rhs: vec![0.0; max_rows],
            sol: vec![0.0; max_cols],
            round: Round::new(q.div_ceil(2)),
            hh: vec![0.0; max_cols * q],
            tau: vec![0.0; q],
            null: vec![0.0; max_cols * max_cols],
            null_ready: false,
            tolerance: Tolerance::DEFAULT,
            rank: 0,
            sweeps: 0,
        }
    }

    /// The same workspace with another rank tolerance.
    pub fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.set_tolerance(tolerance);
        self
    }

    /// Row capacity `max_rows`.
    pub fn max_rows(&self) -> usize {
        self.max_rows
    }

    /// Column capacity `max_cols`.
    pub fn max_cols(&self) -> usize {
        self.max_cols
    }

    /// The rank tolerance in force.
    pub fn tolerance(&self) -> Tolerance {
        self.tolerance
    }

    /// Changes the rank tolerance; the rank of the current decomposition is updated (no
    /// recomputation of the SVD is needed).
    pub fn set_tolerance(&mut self, tolerance: Tolerance) {
        self.tolerance = tolerance;
        self.update_rank();
    }

    /// Computes the SVD of `a` (`m×n`, any storage), replacing the previous one.
    ///
    /// # Errors
    /// [`LinalgError::CapacityExceeded`] if `m > max_rows` or `n > max_cols`,
    /// [`LinalgError::NonFinite`] if `a` has a NaN or infinite entry,
    /// [`LinalgError::NoConvergence`] if the sweeps do not converge (not expected for finite
    /// input). After an error the workspace holds no decomposition.
    pub fn compute<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        a: &Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "JacobiSvd::compute";
        self.valid = false;
        self.rows = 0;
        self.cols = 0;
        self.rank = 0;
        self.sweeps = 0;
        self.null_ready = false;
        let (m, n) = a.shape();
        check_capacity(WHAT, m, n, self.max_rows, self.max_cols)?;
        let transposed = m < n;
        let (p, q) = if transposed { (n, m) } else { (m, n) };

        // G = A or Aᵀ, column-major with stride p.
        let g = &mut self.qr[..p * q];
        let mut amax = 0.0_f64;
        let mut finite = true;
        for (j, col) in a.column_iter().enumerate() {
            for (i, &x) in col.iter().enumerate() {
                finite &= x.is_finite();
                amax = amax.max(x.abs());
                g[if transposed { i * p + j } else { j * p + i }] = x;
            }
        }
        if !finite {
            return Err(LinalgError::NonFinite { what: WHAT });
        }
        // Exact scaling by 2^(−e) so that max |gᵢⱼ| ∈ [1, 2).
        let e = if amax > 0.0 {
            (amax.log2().floor() as i32).clamp(-1000, 1000)
        } else {
            0
        };
        if e != 0 {
            scal(pow2(-e), g);
        }

        // G P = Q R, then X = Rᵀ (q×q, lower triangular).
        let perm = &mut self.perm[..q];
        let tau = &mut self.qr_tau[..q];
        householder_qrcp(g, p, q, tau, perm, &mut self.vn1[..q], &mut self.vn2[..q]);
        let q4 = q.next_multiple_of(4);
        let ld = 2 * q4;
        let xw = &mut self.xw[..ld * q];
        xw.fill(0.0);
        for k in 0..q {
            let col = &mut xw[k * ld..k * ld + ld];
            for (i, xi) in col[..q].iter_mut().enumerate().skip(k) {
                *xi = g[i * p + k];
            }
            col[q4 + k] = 1.0;
        }

        // Jacobi on X: X J = Ũ Σ.
        let norms = &mut self.norms[..q];
        let sweeps = jacobi_sweeps(xw, ld, q4, q, norms, &mut self.round)
            .ok_or(LinalgError::NoConvergence { sweeps: MAX_SWEEPS })?;

        // σᵢ = ‖xᵢ‖, sorted descending; then normalise (or complete) the columns of X.
        let sigma = &mut self.sigma[..q];
        for (i, s) in sigma.iter_mut().enumerate() {
            let c = &xw[i * ld..i * ld + q];
            *s = dot(c, c).sqrt();
        }
        for i in 0..q {
            let best = argmax(&sigma[i..]) + i;
            if best != i {
                sigma.swap(i, best);
                swap_columns(xw, ld, ld, i, best);
            }
        }
        let nonzero = sigma.iter().take_while(|&&s| s > TINY).count();
        for (i, &s) in sigma[..nonzero].iter().enumerate() {
            scal(1.0 / s, &mut xw[i * ld..i * ld + q]);
        }
        sigma[nonzero..].fill(0.0);
        complete_orthonormal(xw, ld, q, nonzero, q, &mut self.scratch[..q]);
        let unscale = pow2(e);
        for s in sigma.iter_mut() {
            *s *= unscale;
        }

        // G = Q R Pᵀ = (Q J) Σ (P Ũ)ᵀ.
        let left = &mut self.left[..p * q];
        for c in 0..q {
            let lc = &mut left[c * p..c * p + p];
            lc[..q].copy_from_slice(&xw[c * ld + q4..c * ld + q4 + q]);
            lc[q..].fill(0.0);
        }
        for k in (0..q).rev() {
            let v_tail = &g[k * p + k + 1..k * p + p];
            for c in 0..q {
                apply_householder(v_tail, tau[k], &mut left[c * p + k..c * p + p]);
            }
        }
        let right = &mut self.right[..q * q];
        for c in 0..q {
            for (k, &pk) in perm.iter().enumerate() {
                right[c * q + pk] = xw[c * ld + k];
            }
        }

        self.rows = m;
        self.cols = n;
        self.transposed = transposed;
        self.sweeps = sweeps;
        self.valid = true;
        self.update_rank();
        Ok(())
    }

    /// Whether the workspace holds a decomposition (the last [`compute`](Self::compute)
    /// succeeded).
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// `m` of the decomposed matrix (0 if none).
    pub fn nrows(&self) -> usize {
        self.rows
    }

    /// `n` of the decomposed matrix (0 if none).
    pub fn ncols(&self) -> usize {
        self.cols
    }

    /// Sweeps the last decomposition took (the last one checks convergence only).
    pub fn sweeps(&self) -> usize {
        self.sweeps
    }

    /// The `k = min(m, n)` singular values `σ₀ ≥ … ≥ σ_{k−1} ≥ 0`.
    pub fn singular_values(&self) -> DVectorView<'_, f64> {
        let k = self.rows.min(self.cols);
        DVectorView::from_slice(&self.sigma[..k], k)
    }

    /// Numerical rank `r = #{ i : σᵢ > max(rtol·σ₀, atol) }` (see [`Tolerance`]).
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The cut `max(rtol·σ₀, atol)` of the current decomposition (0 for an empty matrix).
    pub fn threshold(&self) -> f64 {
        let k = self.rows.min(self.cols);
        self.sigma[..k]
            .first()
            .map_or(0.0, |&s| self.tolerance.threshold(s))
    }

    /// `U`, `m×k` with orthonormal columns.
    pub fn u(&self) -> DMatrixView<'_, f64> {
        let (m, k) = (self.rows, self.rows.min(self.cols));
        DMatrixView::from_slice(&self.u_buf()[..m * k], m, k)
    }

    /// `V`, `n×k` with orthonormal columns (`n×n` orthogonal when `m ≥ n`).
    pub fn v(&self) -> DMatrixView<'_, f64> {
        let (n, k) = (self.cols, self.rows.min(self.cols));
        DMatrixView::from_slice(&self.v_buf()[..n * k], n, k)
    }

    /// Orthonormal basis of the column space `range(A)`: the first `r` columns of `U`, `m×r`.
    pub fn column_space(&self) -> DMatrixView<'_, f64> {
        let (m, r) = (self.rows, self.rank);
        DMatrixView::from_slice(&self.u_buf()[..m * r], m, r)
    }

    /// Orthonormal basis of the row space `range(Aᵀ)`: the first `r` columns of `V`, `n×r`.
    pub fn row_space(&self) -> DMatrixView<'_, f64> {
        let (n, r) = (self.cols, self.rank);
        DMatrixView::from_slice(&self.v_buf()[..n * r], n, r)
    }

    /// Orthonormal basis `N` (`n×(n−r)`) of the numerical null space of `A`, the orthogonal
    /// complement of [`row_space`](Self::row_space): `[V_r N]` is an `n×n` orthogonal matrix and
    /// `‖A N‖ ≤ σ_r + O(ε‖A‖)` (the truncated singular values).
    ///
    /// For `m ≥ n`, `V` is complete and `N` is its last `n − r` columns (no work). For `m < n`,
    /// `V` has only `m` columns, so `N` is built from Householder reflections of `V_r`:
    /// `V_r = H₀H₁…H_{r−1} [D; 0]` with `D = diag(±1)`, hence `N = H₀H₁…H_{r−1} [0; I_{n−r}]`
    /// (about `2nr² + 4nr(n−r)` flops, done once per decomposition and then cached; this is why
    /// the method takes `&mut self`).
    pub fn null_space(&mut self) -> DMatrixView<'_, f64> {
        let (n, r) = (self.cols, self.rank);
        if !self.transposed {
            return DMatrixView::from_slice(&self.right[r * n..n * n], n, n - r);
        }
        if !self.null_ready {
            self.build_null_space();
            self.null_ready = true;
        }
        DMatrixView::from_slice(&self.null[..n * (n - r)], n, n - r)
    }

    /// Copies [`null_space`](Self::null_space) into `out` (`n×(n−r)`).
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a decomposition, [`LinalgError::DimensionMismatch`]
    /// if `out` is not `n×(n−r)`.
    pub fn null_space_into<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
        &mut self,
        out: &mut Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "JacobiSvd::null_space_into (out)";
        self.check_valid(WHAT)?;
        let (n, r) = (self.cols, self.rank);
        check_dims(WHAT, out.shape(), (n, n - r))?;
        let basis = self.null_space();
        for (mut o, b) in out.column_iter_mut().zip(basis.column_iter()) {
            for (oi, bi) in o.iter_mut().zip(b.iter()) {
                *oi = *bi;
            }
        }
        Ok(())
    }

    /// Minimum-norm least-squares solution `x = A⁺ b = Σ_{i<r} vᵢ (uᵢᵀ b) / σᵢ`, without forming
    /// `A⁺`: among the minimisers of `‖A x − b‖`, the one of least `‖x‖`.
    ///
    /// `b` is `m×k` and `x` is `n×k` (any `k`, e.g. a vector): each column is solved on its own,
    /// through contiguous scratch buffers (hence `&mut self`). About `2(m + n)·r` flops per
    /// column.
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a decomposition, [`LinalgError::DimensionMismatch`]
    /// if `b` is not `m×k` or `x` is not `n×k`.
    pub fn solve_min_norm<R1, C1, S1, R2, C2, S2>(
        &mut self,
        b: &Matrix<f64, R1, C1, S1>,
        x: &mut Matrix<f64, R2, C2, S2>,
    ) -> Result<(), LinalgError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorageMut<f64, R2, C2>,
    {
        self.check_valid("JacobiSvd::solve_min_norm")?;
        let (m, n, k) = (self.rows, self.cols, b.ncols());
        check_dims("JacobiSvd::solve_min_norm (b)", b.shape(), (m, k))?;
        check_dims("JacobiSvd::solve_min_norm (x)", x.shape(), (n, k))?;
        let (u, v) = if self.transposed {
            (&self.right, &self.left)
        } else {
            (&self.left, &self.right)
        };
        let rhs = &mut self.rhs[..m];
        let sol = &mut self.sol[..n];
        for (bc, mut xc) in b.column_iter().zip(x.column_iter_mut()) {
            for (r, bi) in rhs.iter_mut().zip(bc.iter()) {
                *r = *bi;
            }
            sol.fill(0.0);
            for (i, &s) in self.sigma[..self.rank].iter().enumerate() {
                let coef = dot(&u[i * m..i * m + m], rhs) / s;
                axpy(coef, &v[i * n..i * n + n], sol);
            }
            for (xi, si) in xc.iter_mut().zip(sol.iter()) {
                *xi = *si;
            }
        }
        Ok(())
    }

    /// The truncated pseudo-inverse `A⁺ = V_r Σ_r⁻¹ U_rᵀ` (`n×m`) into `out`.
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a decomposition, [`LinalgError::DimensionMismatch`]
    /// if `out` is not `n×m`.
    pub fn pinv_into<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "JacobiSvd::pinv_into (out)";
        self.check_valid(WHAT)?;
        check_dims(WHAT, out.shape(), (self.cols, self.rows))?;
        out.fill(0.0);
        for i in 0..self.rank {
            let inv = 1.0 / self.sigma[i];
            let vi = self.v_col(i);
            for (mut oc, &uci) in out.column_iter_mut().zip(self.u_col(i)) {
                let coef = uci * inv;
                for (o, vj) in oc.iter_mut().zip(vi) {
                    *o += coef * vj;
                }
            }
        }
        Ok(())
    }

    fn check_valid(&self, what: &'static str) -> Result<(), LinalgError> {
        if self.valid {
            Ok(())
        } else {
            Err(LinalgError::NotFactored { what })
        }
    }

    fn update_rank(&mut self) {
        let k = self.rows.min(self.cols);
        self.rank = self.tolerance.rank(&self.sigma[..k]);
        self.null_ready = false;
    }

    /// Buffer of `U` (column stride `m`).
    fn u_buf(&self) -> &[f64] {
        if self.transposed {
            &self.right
        } else {
            &self.left
        }
    }

    /// Buffer of `V` (column stride `n`).
    fn v_buf(&self) -> &[f64] {
        if self.transposed {
            &self.left
        } else {
            &self.right
        }
    }

    fn u_col(&self, i: usize) -> &[f64] {
        let m = self.rows;
        &self.u_buf()[i * m..i * m + m]
    }

    fn v_col(&self, i: usize) -> &[f64] {
        let n = self.cols;
        &self.v_buf()[i * n..i * n + n]
    }

    /// `N = H₀…H_{r−1} [0; I]` from the Householder QR of `V_r` (wide case only).
    fn build_null_space(&mut self) {
        let (n, r) = (self.cols, self.rank);
        let k = n - r;
        let hh = &mut self.hh[..n * r];
        hh.copy_from_slice(&self.left[..n * r]);
        let tau = &mut self.tau[..r];
        for j in 0..r {
            let (done, rest) = hh.split_at_mut((j + 1) * n);
            let col = &mut done[j * n + j..];
            tau[j] = make_householder(col);
            let v_tail = &col[1..];
            for c in 0..r - j - 1 {
                apply_householder(v_tail, tau[j], &mut rest[c * n + j..c * n + n]);
            }
        }
        let null = &mut self.null[..n * k];
        null.fill(0.0);
        for c in 0..k {
            null[c * n + r + c] = 1.0;
        }
        for j in (0..r).rev() {
            let v_tail = &hh[j * n + j + 1..j * n + n];
            for c in 0..k {
                apply_householder(v_tail, tau[j], &mut null[c * n + j..c * n + n]);
            }
        }
    }
}

/// The rotations of one round of [`jacobi_sweeps`], as separate arrays so that the angle
/// computation vectorises.
#[derive(Debug, Clone)]
struct Round {
    i: Vec<usize>,
    j: Vec<usize>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    gamma: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
}

impl Round {
    fn new(len: usize) -> Self {
        Self {
            i: vec![0; len],
            j: vec![0; len],
            alpha: vec![0.0; len],
            beta: vec![0.0; len],
            gamma: vec![0.0; len],
            c: vec![0.0; len],
            s: vec![0.0; len],
            t: vec![0.0; len],
        }
    }
}

/// The pair `k` of round `round` of the round-robin ("circle method") ordering of `q2` (even)
/// indices: index `q2 − 1` stays, the others turn. Over `q2 − 1` rounds every pair appears
/// once, and the pairs of one round are disjoint.
fn round_robin_pair(q2: usize, round: usize, k: usize) -> (usize, usize) {
    let turning = q2 - 1;
    // `round < turning`, `1 ≤ k < q2/2`: a conditional subtraction is the modulo (an integer
    // division costs tens of cycles, and this runs for every pair of every sweep).
    let wrap = |v: usize| if v >= turning { v - turning } else { v };
    let (a, b) = if k == 0 {
        (turning, round)
    } else {
        (wrap(round + k), wrap(round + turning - k))
    };
    (a.min(b), a.max(b))
}

/// One-sided Jacobi sweeps on the `q` columns of `X` stacked over `W` in `xw` (column stride
/// `ld`; `X` in rows `0..xlen`, `W` below, zero padding allowed): the inner products use the
/// `X` part, the rotations act on whole columns, so the rotations accumulate in `W`. Returns the
/// number of sweeps, or `None` without convergence.
///
/// The pairs follow the round-robin ordering, so the pairs of a round touch disjoint columns:
/// their inner products, then their rotation angles, then the rotations themselves are computed
/// in three independent batches, which lets the processor overlap the long-latency divisions and
/// square roots instead of waiting for each pair in turn.
fn jacobi_sweeps(
    xw: &mut [f64],
    ld: usize,
    xlen: usize,
    q: usize,
    norms: &mut [f64],
    round: &mut Round,
) -> Option<usize> {
    // Skip test |γ| ≤ √q·ε·√(αβ), squared (α, β > TINY² keeps αβ a normal number).
    let ctol_sq = q as f64 * f64::EPSILON * f64::EPSILON;
    let tiny_sq = TINY * TINY;
    let q2 = q + (q & 1);
    for sweep in 1..=MAX_SWEEPS {
        // Exact squared norms at the start of each sweep (the updates below drift).
        for (i, nrm) in norms.iter_mut().enumerate() {
            let c = &xw[i * ld..i * ld + xlen];
            *nrm = dot(c, c);
        }
        let mut rotated = false;
        for r in 0..q2.saturating_sub(1) {
            let mut count = 0;
            for k in 0..q2 / 2 {
                let (i, j) = round_robin_pair(q2, r, k);
                if j >= q {
                    continue;
                }
                let (a, b) = (norms[i], norms[j]);
                if a <= tiny_sq || b <= tiny_sq {
                    continue;
                }
                let gamma = dot(&xw[i * ld..i * ld + xlen], &xw[j * ld..j * ld + xlen]);
                if gamma * gamma <= ctol_sq * a * b {
                    continue;
                }
                round.i[count] = i;
                round.j[count] = j;
                round.alpha[count] = a;
                round.beta[count] = b;
                round.gamma[count] = gamma;
                count += 1;
            }
            // Angles. |ζ| < √(max(α,β)/min(α,β)) / (2√p·ε) < 1e91 because α, β ∈ (TINY², 4p²),
            // so 1 + ζ² cannot overflow.
            let angles = round.t[..count]
                .iter_mut()
                .zip(&mut round.c[..count])
                .zip(&mut round.s[..count]);
            let inputs = round.alpha[..count]
                .iter()
                .zip(&round.beta[..count])
                .zip(&round.gamma[..count]);
            for (((t, c), s), ((&a, &b), &g)) in angles.zip(inputs) {
                let zeta = (b - a) / (2.0 * g);
                *t = 1.0_f64.copysign(zeta) / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                *c = 1.0 / (1.0 + *t * *t).sqrt();
                *s = *c * *t;
            }
            for k in 0..count {
                let (i, j, t, c, s) = (round.i[k], round.j[k], round.t[k], round.c[k], round.s[k]);
                let (xi, xj) = two_columns_mut(xw, ld, ld, i, j);
                rotate(xi, xj, c, s);
                // Norm updates; recomputed when cancellation would make them inaccurate.
                let (a, b, g) = (round.alpha[k], round.beta[k], round.gamma[k]);
                let na = a - t * g;
                let nb = b + t * g;
                norms[i] = if na < 0.1 * a {
                    dot(&xi[..xlen], &xi[..xlen])
                } else {
                    na
                };
                norms[j] = if nb < 0.1 * b {
                    dot(&xj[..xlen], &xj[..xlen])
                } else {
                    nb
                };
            }
            rotated |= count > 0;
        }
        if !rotated {
            return Some(sweep);
        }
    }
    None
}

/// Householder QR with column pivoting, in place: `G P = Q R` with `G` `p×q` (`p ≥ q`, stride
/// `p`), `Q = H₀…H_{q−1}`. On return `R` is on and above the diagonal of `g`, the reflector
/// tails below it, `tau` holds their coefficients and `perm[k]` the original index of column `k`.
/// Pivoting picks the column of largest remaining norm (norms downdated as in LAPACK `dgeqp3`,
/// recomputed when cancellation makes the downdate unreliable).
fn householder_qrcp(
    g: &mut [f64],
    p: usize,
    q: usize,
    tau: &mut [f64],
    perm: &mut [usize],
    vn1: &mut [f64],
    vn2: &mut [f64],
) {
    let tol3z = f64::EPSILON.sqrt();
    for (j, pj) in perm.iter_mut().enumerate() {
        *pj = j;
        let c = &g[j * p..j * p + p];
        vn1[j] = dot(c, c).sqrt();
        vn2[j] = vn1[j];
    }
    // Negligible trailing block: ‖R[k.., k..]‖_F ≤ √(q−k)·max_j vn1[j] ≤ √p·ε·|R₀₀|.
    let cut = (p as f64).sqrt() * f64::EPSILON * vn1.iter().fold(0.0_f64, |m, &v| m.max(v));
    for k in 0..q {
        let best = argmax(&vn1[k..q]) + k;
        if vn1[best] * ((q - k) as f64).sqrt() <= cut {
            for j in k..q {
                g[j * p + k..j * p + p].fill(0.0);
            }
            tau[k..].fill(0.0);
            return;
        }
        if best != k {
            swap_columns(g, p, p, k, best);
            perm.swap(k, best);
            vn1.swap(k, best);
            vn2.swap(k, best);
        }
        let (done, rest) = g.split_at_mut((k + 1) * p);
        let col = &mut done[k * p + k..];
        tau[k] = make_householder(col);
        let v_tail = &col[1..];
        for (c, j) in (k + 1..q).enumerate() {
            let y = &mut rest[c * p + k..c * p + p];
            apply_householder(v_tail, tau[k], y);
            if vn1[j] != 0.0 {
                let ratio = y[0].abs() / vn1[j];
                let temp = (1.0 - ratio * ratio).max(0.0);
                let temp2 = temp * (vn1[j] / vn2[j]) * (vn1[j] / vn2[j]);
                if temp2 <= tol3z {
                    vn1[j] = dot(&y[1..], &y[1..]).sqrt();
                    vn2[j] = vn1[j];
                } else {
                    vn1[j] *= temp.sqrt();
                }
            }
        }
    }
}

/// Replaces columns `start..q` of `G` (`len` rows used, column stride `stride`, columns
/// `0..start` orthonormal) by an orthonormal completion: for each, the unit vector `e_k` whose row
/// of the current basis has the least norm (so `‖e_k − proj‖² ≥ 1 − i/len > 0`), orthogonalised
/// twice by Gram–Schmidt.
fn complete_orthonormal(
    g: &mut [f64],
    stride: usize,
    len: usize,
    start: usize,
    q: usize,
    row_sq: &mut [f64],
) {
    for i in start..q {
        row_sq.fill(0.0);
        for j in 0..i {
            for (r, x) in row_sq.iter_mut().zip(&g[j * stride..j * stride + len]) {
                *r += x * x;
            }
        }
        let k = argmin(row_sq);
        let (head, tail) = g.split_at_mut(i * stride);
        let col = &mut tail[..len];
        col.fill(0.0);
        col[k] = 1.0;
        for _ in 0..2 {
            for j in 0..i {
                let gj = &head[j * stride..j * stride + len];
                let d = dot(gj, col);
                axpy(-d, gj, col);
            }
        }
        let nrm = dot(col, col).sqrt();
        scal(1.0 / nrm, col);
    }
}

/// Index of the first largest entry (0 for an empty slice).
fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate() {
        if v > x[best] {
            best = i;
        }
    }
    best
}

/// Index of the first smallest entry (0 for an empty slice).
fn argmin(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate() {
        if v < x[best] {
            best = i;
        }
    }
    best
}

/// `2^e` for `|e| ≤ 1000`, exactly.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}
