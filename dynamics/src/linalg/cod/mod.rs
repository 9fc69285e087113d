//! Complete orthogonal decomposition by Householder QR with column pivoting of `Aᵀ`, on
//! preallocated buffers: the type, its set-up and its products. The QR itself is in `qr.rs`,
//! the minimum-norm solve (and its RZ step) in `solve.rs`.

mod qr;
mod solve;

use nalgebra::{DMatrixView, DVectorView, Dim, Matrix, RawStorage, RawStorageMut};

use super::error::{check_capacity, check_dims, LinalgError};
use super::kernels::{dot, max_abs, pow2, scal};
use super::reflect::apply_to_columns;
use super::tolerance::Tolerance;

/// Complete orthogonal decomposition `A = P Zᵀ [L 0; 0 0] [Q₁ Q₂]ᵀ` of an `m×n` matrix, for the
/// minimum-norm least-squares solve `x = A⁺ b` and the row- and null-space bases, on buffers
/// allocated once by [`Cod::new`]: the controller's pseudo-inverses and null spaces, where
/// singular values themselves are not needed (a rank-revealing QR instead of an SVD).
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
/// rule). As for a truncated SVD, a trailing block at the rounding level of the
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
/// when the exact truncated-SVD solution (a regularisation) matters, use an SVD (nalgebra's
/// `SVD`, which allocates; the tests compare this type against it).
///
/// # Cost
/// For `r` QR steps on `G` (`n×m`): about `4nmr − 2(n+m)r² + 4r³/3` flops (`2nm² − 2m³/3` for
/// full row rank), against `≈ 4nm² + 8m³` for a Golub–Kahan SVD with `V`; `4n(n−r)(r − r²/2n)`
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
    /// `n = max_cols`, `k = min(m, n)` (≈ 27 KB for 29×29).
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

#[cfg(test)]
pub(super) fn pseudo_random(m: usize, n: usize, seed: u64) -> nalgebra::DMatrix<f64> {
    let mut state = seed;
    nalgebra::DMatrix::from_fn(m, n, |_, _| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}
