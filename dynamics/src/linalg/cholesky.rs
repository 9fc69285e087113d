//! In-place Cholesky factorisation on a preallocated buffer.

use nalgebra::{DMatrixView, Dim, Matrix, RawStorage, RawStorageMut};

use super::error::{check_capacity, check_dims, LinalgError};
use super::kernels::{axpy, scal};

/// Cholesky factorisation `A = L Lᵀ` of a symmetric positive-definite `n×n` matrix, `L` lower
/// triangular with a positive diagonal, on a buffer allocated once by [`Cholesky::new`].
///
/// # Method
/// Left-looking, column by column (`≈ n³/3` flops), on contiguous column segments:
///
/// ```text
/// for j in 0..n:  c = A[j.., j] − Σ_{k<j} L[j, k]·L[j.., k]
///                 L[j, j] = √c₀ (refused unless c₀ > 0),  L[j+1.., j] = c[1..] / L[j, j]
/// ```
///
/// Only the lower triangle of `A` (diagonal included) is read; symmetry is not checked.
/// A solve is a forward substitution `L y = b` then a backward one `Lᵀ x = y` (`2n²` flops per
/// right-hand side).
///
/// # Allocation
/// None after [`Cholesky::new`]; any `n ≤ max_n` can be factored, in any order.
#[derive(Debug, Clone)]
pub struct Cholesky {
    max_n: usize,
    n: usize,
    valid: bool,
    /// `n×n`, column stride `n`: `L` in the lower triangle, zeros above.
    l: Vec<f64>,
}

impl Cholesky {
    /// A workspace for matrices of up to `max_n × max_n` (`max_n²` doubles).
    pub fn new(max_n: usize) -> Self {
        Self {
            max_n,
            n: 0,
            valid: false,
            l: vec![0.0; max_n * max_n],
        }
    }

    /// Size capacity `max_n`.
    pub fn max_dim(&self) -> usize {
        self.max_n
    }

    /// `n` of the current factorisation (0 if none).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Whether the workspace holds a factorisation (the last [`factor`](Self::factor)
    /// succeeded).
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// Factors `a` (`n×n`, any storage; only its lower triangle is read), replacing the previous
    /// factorisation.
    ///
    /// # Errors
    /// [`LinalgError::DimensionMismatch`] if `a` is not square, [`LinalgError::CapacityExceeded`]
    /// if `n > max_n`, [`LinalgError::NotPositiveDefinite`] with the first pivot that is not
    /// strictly positive and finite (this also catches NaN and infinite entries). After an error
    /// the workspace holds no factorisation.
    pub fn factor<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        a: &Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "Cholesky::factor";
        self.valid = false;
        self.n = 0;
        let (rows, cols) = a.shape();
        check_dims(WHAT, (rows, cols), (rows, rows))?;
        check_capacity(WHAT, rows, cols, self.max_n, self.max_n)?;
        let n = rows;
        let l = &mut self.l[..n * n];
        for (j, col) in a.column_iter().enumerate() {
            let dst = &mut l[j * n..j * n + n];
            dst[..j].fill(0.0);
            for (d, &x) in dst[j..].iter_mut().zip(col.iter().skip(j)) {
                *d = x;
            }
        }
        for j in 0..n {
            let (done, rest) = l.split_at_mut(j * n);
            let c = &mut rest[j..n];
            for k in 0..j {
                let lk = &done[k * n + j..k * n + n];
                if lk[0] != 0.0 {
                    axpy(-lk[0], lk, c);
                }
            }
            let d = c[0];
            if !(d > 0.0 && d.is_finite()) {
                return Err(LinalgError::NotPositiveDefinite { pivot: j });
            }
            let s = d.sqrt();
            c[0] = s;
            scal(1.0 / s, &mut c[1..]);
        }
        self.n = n;
        self.valid = true;
        Ok(())
    }

    /// The factor `L` (`n×n`, zeros above the diagonal).
    pub fn l(&self) -> DMatrixView<'_, f64> {
        DMatrixView::from_slice(&self.l[..self.n * self.n], self.n, self.n)
    }

    /// Solves `A x = b` in place: `b` (`n×k`, any storage, e.g. a vector) is overwritten by
    /// `x = L⁻ᵀ L⁻¹ b`, column by column.
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a factorisation, [`LinalgError::DimensionMismatch`]
    /// if `b` does not have `n` rows.
    pub fn solve_in_place<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
        &self,
        b: &mut Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "Cholesky::solve_in_place (b)";
        if !self.valid {
            return Err(LinalgError::NotFactored { what: WHAT });
        }
        let n = self.n;
        check_dims(WHAT, b.shape(), (n, b.ncols()))?;
        let l = &self.l[..n * n];
        for mut bc in b.column_iter_mut() {
            // L y = b.
            for j in 0..n {
                let lj = &l[j * n + j..j * n + n];
                let yj = bc[j] / lj[0];
                bc[j] = yj;
                for (bi, lij) in bc.rows_range_mut(j + 1..).iter_mut().zip(&lj[1..]) {
                    *bi -= yj * lij;
                }
            }
            // Lᵀ x = y.
            for j in (0..n).rev() {
                let lj = &l[j * n + j..j * n + n];
                let s: f64 = bc
                    .rows_range(j + 1..)
                    .iter()
                    .zip(&lj[1..])
                    .map(|(xi, lij)| xi * lij)
                    .sum();
                bc[j] = (bc[j] - s) / lj[0];
            }
        }
        Ok(())
    }
}
