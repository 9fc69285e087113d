//! Complete orthogonal decomposition by Householder QR with column pivoting of `Aᵀ`, on
//! preallocated buffers.

use nalgebra::{DMatrixView, DVectorView, Dim, Matrix, RawStorage, RawStorageMut};

use super::error::{check_capacity, check_dims, LinalgError};
use super::kernels::{axpy, dot, make_householder, scal, swap_columns};
use super::tolerance::Tolerance;

/// Complete orthogonal decomposition `A = P Zᵀ [L 0; 0 0] [Q₁ Q₂]ᵀ` of an `m×n` matrix, for the
/// minimum-norm least-squares solve `x = A⁺ b` and the row- and null-space bases, on buffers
/// allocated once by [`Cod::new`]. A faster replacement for [`JacobiSvd`](super::JacobiSvd)
/// where singular values themselves are not needed.
///
/// # Method
/// 1. `G = Aᵀ` (`n×m`, so pivoting runs over the rows of `A`); if `max |aᵢⱼ|` is outside
///    `[2^−400, 2^400]`, scaled exactly by a power of two so that `max |gᵢⱼ| ∈ [1, 2)` (squared
///    norms can then neither overflow nor underflow).
/// 2. Householder QR with column pivoting (LAPACK `dgeqp3`'s pivot rule and norm downdating):
///    `G P = Q R`, `Q = H₀H₁…`, `|R₀₀| ≥ |R₁₁| ≥ …`. The factorisation stops at the first step
///    whose pivot norm is at or below the rank cut (below), so a rank-`r` matrix costs `r` steps
///    and a matrix that is all noise costs none.
/// 3. Rank `r` from the diagonal of `R` (rule below). With `Q = [Q₁ Q₂]` (`n×r`, `n×(n−r)`) and
///    the trailing block `R₂₂` dropped, `Pᵀ A = [R₁₁ R₁₂]ᵀ Q₁ᵀ`: `Q₁` is an orthonormal basis of
///    the row space of `A` and `Q₂` of its null space, formed on request by applying the
///    reflectors `H₀…H_{r−1}` to `[I; 0]` and `[0; I]`.
/// 4. Full row rank (`r = m`, the usual case for constraints and tasks): `R₁₁` is `m×m` and
///    `x = Q₁ R₁₁⁻ᵀ Pᵀ b` (a forward substitution and `r` reflections).
///    Otherwise (`r < m`: rank-deficient, or more rows than columns), the `r×m` block
///    `[R₁₁ R₁₂]` is reduced to `[T 0] Z` by the RZ step of a COD (LAPACK `dtzrzf`:
///    reflectors from the right, one per row, bottom up, each acting on column `k` and columns
///    `r..m`, which exploits the triangle of `R₁₁`): `L = Tᵀ` and
///    `x = Q₁ T⁻ᵀ [Z Pᵀ b]_{0..r}`, the exact minimum-norm least-squares solution of the
///    truncated system. The RZ step is done once per decomposition, at the first solve.
///
/// # Rank rule
/// With `|R₀₀|` the largest row norm of `A` (the first pivot), the numerical rank is the length
/// of the leading run of
///
/// ```text
/// |R_kk| > max(rtol·|R₀₀|, atol)
/// ```
///
/// with the [`Tolerance`] of the workspace ([`Tolerance::threshold`] applied to `|R₀₀|` instead
/// of `σ_max`; Eigen's `ColPivHouseholderQR` and `CompleteOrthogonalDecomposition` use the same
/// rule). As in [`JacobiSvd`](super::JacobiSvd), a trailing block at the rounding level of the
/// factorisation (`√(m−k)·max‖col‖ ≤ √max(m,n)·ε·|R₀₀|`) counts as zero whatever the tolerance.
///
/// # When it equals the truncated-SVD pseudo-inverse
/// Write `τ_svd = max(rtol·σ_max, atol)` for the SVD's cut and `τ` for the one above. Since
/// `σ_max/√m ≤ |R₀₀| ≤ σ_max`, `τ_svd/√m ≤ τ ≤ τ_svd`. In exact arithmetic column pivoting
/// guarantees
///
/// - `σ_k ≤ √(m−k)·|R_kk|`: a singular value above `√m·τ_svd` is never dropped, and the dropped
///   block has `‖A − A_r‖₂ ≤ √(m−r)·τ`;
/// - `σ_k ≥ |R_kk|·3/√(4^{k+1} + 6k + 5)`: a kept direction has `σ_k` at most that factor below
///   `τ`. The factor is exponential only on contrived matrices (Kahan's); on random and
///   robot matrices `|R_kk|` and `σ_k` agree within a small factor (≲ 10).
///
/// Hence, **when the spectrum has a clear gap at the cut** — no singular value within a factor
/// of about `10·√m` around `τ_svd` — both give the same rank `r`; the dropped parts are then
/// `O(σ_r)` perturbations of `A`, so the two pseudo-inverses, solutions and null spaces agree to
/// `O(σ_r/σ_{r−1})` (relative, in angle; plus the usual `κ·ε`). When the dropped singular values
/// are rounding noise (exactly rank-deficient matrices such as `J N`, the controller's case),
/// the results are the same to rounding: `‖x_cod − x_svd‖ ≲ κ·ε·‖x‖` (and `κ²·ε` for the
/// residual part of an inconsistent least-squares problem), and the null spaces span the same
/// subspace (different orthonormal bases of it: compare projectors `N Nᵀ`, not columns).
///
/// They **can differ** when a singular value sits near the cut: the two rank decisions are
/// based on different quantities (`|R_kk|` and `σ_k`) and may disagree by one or more; and
/// even with equal ranks, truncating `R₂₂` is not truncating `σ_r, σ_{r+1}, …`, so the
/// solutions differ by `O(σ_r/σ_{r−1}²)·‖b‖` — large when `σ_{r−1}` is itself small. A
/// rank-revealing QR is not an SVD: for a matrix that is ill-conditioned without a gap, or
/// when the exact truncated-SVD solution (a regularisation) matters, use
/// [`JacobiSvd`](super::JacobiSvd).
///
/// # Cost
/// For `r` QR steps on `G` (`n×m`): about `4nmr − 2(n+m)r² + 4r³/3` flops (`2nm² − 2m³/3` for
/// full row rank), against `≈ 2nm² + 7m³·sweeps + 4nm²` for the Jacobi SVD; `4n(n−r)(r − r²/2n)`
/// for the null-space basis, `2nr² − 2r³/3` for the row-space one; per right-hand side
/// `≈ r² + 4nr − 2r²`. For `r < m` the RZ step adds `≈ 2r²(m−r)` once and `4r(m−r)` per
/// right-hand side. The cost is dominated by reflector applications, four columns at a time.
///
/// # Allocation
/// None after [`Cod::new`]: any `m ≤ max_rows`, `n ≤ max_cols` can be decomposed, in any order.
///
/// # Example
/// ```
/// use nalgebra::{DMatrix, DVector};
/// use pfc_dynamics::linalg::{Cod, Tolerance};
///
/// let mut cod = Cod::new(6, 29).with_tolerance(Tolerance::DEFAULT);
/// // A rank-1 2×3 matrix: the second row is twice the first.
/// let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
/// cod.compute(&a)?;
/// assert_eq!(cod.rank(), 1);
///
/// // x = A⁺ b, the least-norm least-squares solution.
/// let b = DVector::from_column_slice(&[1.0, 2.0]);
/// let mut x = DVector::zeros(3);
/// cod.solve_min_norm(&b, &mut x)?;
/// assert!((&a * &x - &b).norm() < 1e-12);
///
/// // Orthonormal null-space basis, 3×2, with A N = 0.
/// let n = cod.null_space().clone_owned();
/// assert_eq!(n.shape(), (3, 2));
/// assert!((&a * &n).norm() < 1e-12);
/// # Ok::<(), pfc_dynamics::linalg::LinalgError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Cod {
    max_rows: usize,
    max_cols: usize,
    /// `m` of the current decomposition (0 when there is none).
    rows: usize,
    /// `n` of the current decomposition (0 when there is none).
    cols: usize,
    valid: bool,
    /// `n×m`, column stride `n`: `G = 2^(−e)·Aᵀ` (usually `e = 0`), then its QR with column pivoting for the first
    /// `steps` columns (`R` on and above the diagonal, the reflector tails below), the partially
    /// reduced trailing block after them.
    qr: Vec<f64>,
    /// `min(m, n)` Householder coefficients of the QR.
    tau: Vec<f64>,
    /// `m`: `perm[k]` is the row of `A` (column of `G`) in position `k`.
    perm: Vec<usize>,
    /// `m` squared partial column norms of the trailing block, and their values at the last
    /// recomputation.
    vn1: Vec<f64>,
    vn2: Vec<f64>,
    /// `|R_kk|` of the steps done, in the units of `A`.
    diag: Vec<f64>,
    /// QR steps done (columns of `R` computed).
    steps: usize,
    /// `2^e`: `A = 2^e·Gᵀ` (exactly).
    scale: f64,
    /// `|R₀₀|`, the largest row norm of `A` (units of `A`).
    r00: f64,
    /// `m×r`, column stride `m`: `[R₁₁ R₁₂]ᵀ`, then its RZ reduction (`Tᵀ` in the top
    /// triangle, the reflector tails in rows `r..m`).
    rz: Vec<f64>,
    /// `r` coefficients of the RZ reflectors.
    rz_tau: Vec<f64>,
    rz_ready: bool,
    /// `max_rows` entries: a right-hand side, contiguous.
    rhs: Vec<f64>,
    /// `max_cols` entries: a solution, contiguous.
    sol: Vec<f64>,
    /// `n×(n−r)` null-space basis `Q₂`.
    null: Vec<f64>,
    null_ready: bool,
    /// `n×r` row-space basis `Q₁`.
    row: Vec<f64>,
    row_ready: bool,
    tolerance: Tolerance,
    rank: usize,
}

impl Cod {
    /// A workspace for matrices of up to `max_rows × max_cols`, with the default [`Tolerance`].
    ///
    /// This is the only allocation: about `mn + n² + (m + n)·k` doubles with `m = max_rows`,
    /// `n = max_cols`, `k = min(m, n)` (≈ 27 KB for 29×29, a third of a `JacobiSvd`'s).
    pub fn new(max_rows: usize, max_cols: usize) -> Self {
        let k = max_rows.min(max_cols);
        Self {
            max_rows,
            max_cols,
            rows: 0,
            cols: 0,
            valid: false,
            qr: vec![0.0; max_rows * max_cols],
            tau: vec![0.0; k],
            perm: vec![0; max_rows],
            vn1: vec![0.0; max_rows],
            vn2: vec![0.0; max_rows],
            diag: vec![0.0; k],
            steps: 0,
            scale: 1.0,
            r00: 0.0,
            rz: vec![0.0; max_rows * k],
            rz_tau: vec![0.0; k],
            rz_ready: false,
            rhs: vec![0.0; max_rows],
            sol: vec![0.0; max_cols],
            null: vec![0.0; max_cols * max_cols],
            null_ready: false,
            row: vec![0.0; max_cols * k],
            row_ready: false,
            tolerance: Tolerance::DEFAULT,
            rank: 0,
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

    /// Changes the rank tolerance and updates the rank of the current decomposition, without
    /// recomputing it (a smaller cut resumes the QR where it stopped).
    pub fn set_tolerance(&mut self, tolerance: Tolerance) {
        self.tolerance = tolerance;
        if self.valid {
            self.advance();
            self.update_rank();
        }
    }

    /// Computes the decomposition of `a` (`m×n`, any storage), replacing the previous one.
    ///
    /// # Errors
    /// [`LinalgError::CapacityExceeded`] if `m > max_rows` or `n > max_cols`,
    /// [`LinalgError::NonFinite`] if `a` has a NaN or infinite entry. After an error the
    /// workspace holds no decomposition.
    pub fn compute<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        a: &Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "Cod::compute";
        self.valid = false;
        self.rows = 0;
        self.cols = 0;
        self.rank = 0;
        self.steps = 0;
        self.r00 = 0.0;
        self.invalidate();
        let (m, n) = a.shape();
        check_capacity(WHAT, m, n, self.max_rows, self.max_cols)?;

        // G = Aᵀ, column-major with stride n: column i of G is row i of A.
        let g = &mut self.qr[..n * m];
        for (i, gi) in g.chunks_exact_mut(n.max(1)).enumerate().take(m) {
            for (j, x) in gi.iter_mut().enumerate() {
                *x = a[(i, j)];
            }
        }
        let (amax, finite) = max_abs(g);
        if !finite {
            return Err(LinalgError::NonFinite { what: WHAT });
        }
        // Squared norms cannot overflow, nor underflow for anything above the rounding level,
        // while max |gᵢⱼ| ∈ [2^−400, 2^400]; outside, exact scaling by 2^(−e) brings it to
        // [1, 2). (Every operation below is equivariant under exact power-of-two scaling, so
        // scaled or not, the results are the same multiples.)
        let e = if amax > 0.0 && !(pow2(-400)..=pow2(400)).contains(&amax) {
            (amax.log2().floor() as i32).clamp(-1000, 1000)
        } else {
            0
        };
        if e != 0 {
            scal(pow2(-e), g);
        }
        self.scale = pow2(e);

        let mut r00 = 0.0_f64;
        for (i, p) in self.perm[..m].iter_mut().enumerate() {
            *p = i;
            let c = &g[i * n..i * n + n];
            let sq = dot(c, c);
            self.vn1[i] = sq;
            self.vn2[i] = sq;
            r00 = r00.max(sq);
        }
        let r00 = r00.sqrt();
        self.r00 = r00 * self.scale;
        self.rows = m;
        self.cols = n;
        self.valid = true;
        self.advance();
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

    /// Numerical rank: the leading run of `|R_kk| > max(rtol·|R₀₀|, atol)` (see the type
    /// documentation).
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The cut `max(rtol·|R₀₀|, atol)` of the current decomposition (`atol` for an empty or
    /// zero matrix).
    pub fn threshold(&self) -> f64 {
        self.tolerance.threshold(self.r00)
    }

    /// `|R_kk|` for the QR steps done (at least `rank` of them, descending in exact arithmetic),
    /// in the units of `A`: the rank-revealing diagonal, which plays the role of the singular
    /// values in the rank decision.
    pub fn r_diagonal(&self) -> DVectorView<'_, f64> {
        DVectorView::from_slice(&self.diag[..self.steps], self.steps)
    }

    /// The row order chosen by the pivoting: `permutation()[k]` is the row of `A` in position
    /// `k` (the first `rank` ones are linearly independent rows).
    pub fn permutation(&self) -> &[usize] {
        &self.perm[..self.rows]
    }

    /// Orthonormal basis `Q₂` (`n×(n−r)`) of the numerical null space of `A`, the orthogonal
    /// complement of [`row_space`](Self::row_space): `[Q₁ Q₂]` is an `n×n` orthogonal matrix and
    /// `‖A Q₂‖ = ‖R₂₂‖ ≤ √(m−r)·threshold` (the dropped block).
    ///
    /// Built on the first call after [`compute`](Self::compute) (about `4n(n−r)r` flops) and
    /// then cached, hence `&mut self`. Empty (`0×0`) without a decomposition. This is the
    /// natural basis `Q[:, r..]` of the decomposition, not the SVD's `V[:, r..]`: both are
    /// orthonormal bases of the same subspace (when the ranks agree), related by an orthogonal
    /// `(n−r)×(n−r)` factor.
    pub fn null_space(&mut self) -> DMatrixView<'_, f64> {
        let (n, r) = (self.cols, self.rank);
        if self.valid && !self.null_ready {
            let k = n - r;
            let null = &mut self.null[..n * k];
            null.fill(0.0);
            for c in 0..k {
                null[c * n + r + c] = 1.0;
            }
            let g = &self.qr[..n * self.rows];
            for j in (0..r).rev() {
                let v_tail = &g[j * n + j + 1..j * n + n];
                apply_to_columns(v_tail, self.tau[j], null, n, j, 0..k);
            }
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
        const WHAT: &str = "Cod::null_space_into (out)";
        self.check_valid(WHAT)?;
        let (n, r) = (self.cols, self.rank);
        check_dims(WHAT, out.shape(), (n, n - r))?;
        copy_into(&self.null_space(), out);
        Ok(())
    }

    /// Orthonormal basis `Q₁` (`n×r`) of the row space `range(Aᵀ)`, built on the first call
    /// after [`compute`](Self::compute) (about `2nr² − 2r³/3` flops) and then cached, hence
    /// `&mut self`. Empty without a decomposition.
    pub fn row_space(&mut self) -> DMatrixView<'_, f64> {
        let (n, r) = (self.cols, self.rank);
        if self.valid && !self.row_ready {
            let row = &mut self.row[..n * r];
            row.fill(0.0);
            for c in 0..r {
                row[c * n + c] = 1.0;
            }
            let g = &self.qr[..n * self.rows];
            for j in (0..r).rev() {
                let v_tail = &g[j * n + j + 1..j * n + n];
                // Columns c < j are e_c, which H_j leaves alone.
                apply_to_columns(v_tail, self.tau[j], row, n, j, j..r);
            }
            self.row_ready = true;
        }
        DMatrixView::from_slice(&self.row[..n * r], n, r)
    }

    /// Minimum-norm least-squares solution `x = A⁺ b` of the truncated system (see the type
    /// documentation for how it relates to the truncated-SVD one): among the minimisers of
    /// `‖A_r x − b‖`, the one of least `‖x‖`, with `A_r = P [R₁₁ R₁₂]ᵀ Q₁ᵀ`.
    ///
    /// `b` is `m×k` and `x` is `n×k` (any `k`, e.g. a vector): each column is solved on its own,
    /// through contiguous scratch buffers (hence `&mut self`).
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
        self.check_valid("Cod::solve_min_norm")?;
        let (m, n, k) = (self.rows, self.cols, b.ncols());
        check_dims("Cod::solve_min_norm (b)", b.shape(), (m, k))?;
        check_dims("Cod::solve_min_norm (x)", x.shape(), (n, k))?;
        self.prepare_solve();
        for (bc, mut xc) in b.column_iter().zip(x.column_iter_mut()) {
            // rhs = Pᵀ b.
            for (r, &p) in self.rhs[..m].iter_mut().zip(&self.perm[..m]) {
                *r = bc[p];
            }
            self.solve_rhs();
            for (xi, si) in xc.iter_mut().zip(&self.sol[..n]) {
                *xi = *si;
            }
        }
        Ok(())
    }

    /// The pseudo-inverse `A⁺` (`n×m`) of the truncated system into `out`, column by column
    /// (`x = A⁺ eᵢ`); prefer [`solve_min_norm`](Self::solve_min_norm) to applying it.
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a decomposition, [`LinalgError::DimensionMismatch`]
    /// if `out` is not `n×m`.
    pub fn pinv_into<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
        &mut self,
        out: &mut Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "Cod::pinv_into (out)";
        self.check_valid(WHAT)?;
        let (m, n) = (self.rows, self.cols);
        check_dims(WHAT, out.shape(), (n, m))?;
        self.prepare_solve();
        for (i, mut oc) in out.column_iter_mut().enumerate() {
            // Pᵀ eᵢ = e_k with perm[k] = i.
            for (r, &p) in self.rhs[..m].iter_mut().zip(&self.perm[..m]) {
                *r = if p == i { 1.0 } else { 0.0 };
            }
            self.solve_rhs();
            for (o, s) in oc.iter_mut().zip(&self.sol[..n]) {
                *o = *s;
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

    fn invalidate(&mut self) {
        self.rz_ready = false;
        self.null_ready = false;
        self.row_ready = false;
    }

    fn update_rank(&mut self) {
        let cut = self.threshold();
        self.rank = self.diag[..self.steps]
            .iter()
            .take_while(|&&d| d > cut)
            .count();
        self.invalidate();
    }

    /// Continues the QR with column pivoting while the next pivot is above the cut and above
    /// the rounding level.
    ///
    /// The trailing column norms are kept squared and downdated by `‖y‖² ← ‖y‖² − y₀²`
    /// (no division or square root per column and step); a norm is recomputed when the
    /// downdated value has fallen to `√ε` of its last recomputed one, which is LAPACK
    /// `dgeqp3`'s test `(1 − (y₀/‖y‖)²)·(‖y‖/‖y‖_last)² ≤ √ε` written in squares.
    fn advance(&mut self) {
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

    /// The RZ step, if `r < m` and not done yet.
    fn prepare_solve(&mut self) {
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
    fn solve_rhs(&mut self) {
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

/// Applies `H = I − τ·v·vᵀ`, `v = [1; v_tail]` acting on rows `k..k + 1 + v_tail.len()`, to the
/// columns `cols` of the column-major buffer `buf` (column stride `stride`), four columns at a
/// time so that each entry of `v` is loaded once per four columns.
fn apply_to_columns(
    v_tail: &[f64],
    tau: f64,
    buf: &mut [f64],
    stride: usize,
    k: usize,
    cols: std::ops::Range<usize>,
) {
    if tau == 0.0 || cols.is_empty() {
        return;
    }
    let end = k + 1 + v_tail.len();
    let block = &mut buf[cols.start * stride..cols.end * stride];
    let mut quads = block.chunks_exact_mut(4 * stride);
    for quad in &mut quads {
        let (c01, c23) = quad.split_at_mut(2 * stride);
        let (c0, c1) = c01.split_at_mut(stride);
        let (c2, c3) = c23.split_at_mut(stride);
        let (h0, t0) = c0[k..end].split_first_mut().expect("k < end");
        let (h1, t1) = c1[k..end].split_first_mut().expect("k < end");
        let (h2, t2) = c2[k..end].split_first_mut().expect("k < end");
        let (h3, t3) = c3[k..end].split_first_mut().expect("k < end");
        reflect4(v_tail, tau, [h0, h1, h2, h3], [t0, t1, t2, t3]);
    }
    for col in quads.into_remainder().chunks_exact_mut(stride) {
        let (h, t) = col[k..end].split_first_mut().expect("k < end");
        reflect1(v_tail, tau, h, t);
    }
}

/// `[h; t] ← (I − τ·v·vᵀ) [h; t]` for one column, `v = [1; v_tail]`, `t.len() = v_tail.len()`.
#[inline]
fn reflect1(v_tail: &[f64], tau: f64, h: &mut f64, t: &mut [f64]) {
    let s = tau * (*h + dot(v_tail, t));
    *h -= s;
    axpy(-s, v_tail, t);
}

/// [`reflect1`] on four columns at once.
#[inline]
fn reflect4(v_tail: &[f64], tau: f64, h: [&mut f64; 4], t: [&mut [f64]; 4]) {
    let len = v_tail.len();
    let [h0, h1, h2, h3] = h;
    let [t0, t1, t2, t3] = t;
    let (t0, t1, t2, t3) = (
        &mut t0[..len],
        &mut t1[..len],
        &mut t2[..len],
        &mut t3[..len],
    );
    // Four lanes per column (quads of entries), sixteen independent chains in all: two SSE2
    // or one AVX register per column.
    let mut acc = [[0.0_f64; 4]; 4];
    let quads = len / 4 * 4;
    for (((v, a0), (a1, a2)), a3) in v_tail[..quads]
        .chunks_exact(4)
        .zip(t0[..quads].chunks_exact(4))
        .zip(t1[..quads].chunks_exact(4).zip(t2[..quads].chunks_exact(4)))
        .zip(t3[..quads].chunks_exact(4))
    {
        for l in 0..4 {
            acc[0][l] += v[l] * a0[l];
            acc[1][l] += v[l] * a1[l];
            acc[2][l] += v[l] * a2[l];
            acc[3][l] += v[l] * a3[l];
        }
    }
    let mut s = [0.0_f64; 4];
    for (sc, ac) in s.iter_mut().zip(&acc) {
        *sc = (ac[0] + ac[2]) + (ac[1] + ac[3]);
    }
    for i in quads..len {
        let v = v_tail[i];
        s[0] += v * t0[i];
        s[1] += v * t1[i];
        s[2] += v * t2[i];
        s[3] += v * t3[i];
    }
    let s = [
        tau * (*h0 + s[0]),
        tau * (*h1 + s[1]),
        tau * (*h2 + s[2]),
        tau * (*h3 + s[3]),
    ];
    *h0 -= s[0];
    *h1 -= s[1];
    *h2 -= s[2];
    *h3 -= s[3];
    for i in 0..len {
        let v = v_tail[i];
        t0[i] -= s[0] * v;
        t1[i] -= s[1] * v;
        t2[i] -= s[2] * v;
        t3[i] -= s[3] * v;
    }
}

/// [`make_householder`] for `x = [alpha; tail]` stored apart: on return `alpha` holds `β` and
/// `tail` the reflector's tail; returns `τ`.
fn householder_split(alpha: &mut f64, tail: &mut [f64]) -> f64 {
    let a = *alpha;
    let tail_sq = dot(tail, tail);
    if tail_sq == 0.0 {
        return 0.0;
    }
    let norm = (a * a + tail_sq).sqrt();
    let beta = if a >= 0.0 { -norm } else { norm };
    scal(1.0 / (a - beta), tail);
    *alpha = beta;
    (beta - a) / beta
}

fn copy_into<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
    src: &DMatrixView<'_, f64>,
    out: &mut Matrix<f64, R, C, S>,
) {
    for (mut o, s) in out.column_iter_mut().zip(src.column_iter()) {
        for (oi, si) in o.iter_mut().zip(s.iter()) {
            *oi = *si;
        }
    }
}

/// `max |xᵢ|`, and whether every entry is finite (four independent lanes, so that the loop
/// vectorises).
fn max_abs(x: &[f64]) -> (f64, bool) {
    let mut mx = [0.0_f64; 4];
    // `x·0` is 0 for a finite `x` and NaN otherwise, and NaN propagates through the sums.
    let mut nan = [0.0_f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            let a = c[l].abs();
            mx[l] = if a > mx[l] { a } else { mx[l] };
            nan[l] += c[l] * 0.0;
        }
    }
    for &v in chunks.remainder() {
        let a = v.abs();
        mx[0] = if a > mx[0] { a } else { mx[0] };
        nan[0] += v * 0.0;
    }
    let m = mx[0].max(mx[1]).max(mx[2].max(mx[3]));
    let finite = (nan[0] + nan[1] + nan[2] + nan[3]) == 0.0;
    (m, finite)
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

/// `2^e` for `|e| ≤ 1000`, exactly.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn pseudo_random(m: usize, n: usize, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        DMatrix::from_fn(m, n, |_, _| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
    }

    #[test]
    fn split_householder_matches_the_contiguous_one() {
        let x = [0.3, -1.2, 0.7, 2.5, -0.1];
        let mut contiguous = x;
        let tau = make_householder(&mut contiguous);
        let mut alpha = x[0];
        let mut tail = [x[1], x[2], x[3], x[4]];
        assert_eq!(householder_split(&mut alpha, &mut tail), tau);
        assert_eq!(alpha, contiguous[0]);
        assert_eq!(tail, contiguous[1..]);
        // A zero tail: H = I, alpha untouched.
        let mut alpha = -2.0;
        assert_eq!(householder_split(&mut alpha, &mut [0.0; 3]), 0.0);
        assert_eq!(alpha, -2.0);
    }

    #[test]
    fn four_column_reflection_matches_one_at_a_time() {
        for len in [0, 1, 2, 3, 4, 5, 8, 13, 28] {
            let v: Vec<f64> = (0..len).map(|i| (i as f64 * 0.37).sin()).collect();
            let tau = 1.3;
            let cols = pseudo_random(len + 1, 6, len as u64);
            let mut one = cols.clone();
            for mut c in one.column_iter_mut() {
                let (h, t) = c.as_mut_slice().split_first_mut().unwrap();
                reflect1(&v, tau, h, t);
            }
            let mut four = cols.clone();
            apply_to_columns(&v, tau, four.as_mut_slice(), len + 1, 0, 0..6);
            assert!((&one - &four).amax() <= 1e-14, "len {len}");
        }
    }

    #[test]
    fn max_abs_sees_every_entry_and_non_finite_ones() {
        for len in 0..11 {
            for at in 0..len {
                let mut x = vec![0.5; len];
                x[at] = -3.0;
                assert_eq!(max_abs(&x), (3.0, true));
                x[at] = f64::NAN;
                assert!(!max_abs(&x).1);
                x[at] = f64::NEG_INFINITY;
                assert!(!max_abs(&x).1);
            }
        }
        assert_eq!(max_abs(&[]), (0.0, true));
    }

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
