//! In-place Cholesky factorisation on a preallocated buffer.

use nalgebra::{DMatrixView, Dim, Matrix, RawStorage, RawStorageMut};

use super::error::{check_capacity, check_dims, LinalgError};
use super::kernels::{axpy, dot, scal};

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
    /// `n` entries: the right-hand side being solved, contiguous.
    scratch: Vec<f64>,
}

impl Cholesky {
    /// A workspace for matrices of up to `max_n × max_n` (`max_n²` doubles).
    pub fn new(max_n: usize) -> Self {
        Self {
            max_n,
            n: 0,
            valid: false,
            l: vec![0.0; max_n * max_n],
            scratch: vec![0.0; max_n],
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
            // c −= Σ_{k<j} L[j, k]·L[j.., k], four columns per pass over c.
            let mut k = 0;
            while k + 4 <= j {
                let l0 = &done[k * n + j..k * n + n];
                let l1 = &done[(k + 1) * n + j..(k + 1) * n + n];
                let l2 = &done[(k + 2) * n + j..(k + 2) * n + n];
                let l3 = &done[(k + 3) * n + j..(k + 3) * n + n];
                let (a0, a1, a2, a3) = (l0[0], l1[0], l2[0], l3[0]);
                let cols = l0.iter().zip(l1).zip(l2.iter().zip(l3));
                for (ci, ((x0, x1), (x2, x3))) in c.iter_mut().zip(cols) {
                    *ci -= (a0 * x0 + a1 * x1) + (a2 * x2 + a3 * x3);
                }
                k += 4;
            }
            for k in k..j {
                let lk = &done[k * n + j..k * n + n];
                axpy(-lk[0], lk, c);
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
    /// `x = L⁻ᵀ L⁻¹ b`, column by column (each copied to a contiguous scratch buffer, hence
    /// `&mut self`).
    ///
    /// # Errors
    /// [`LinalgError::NotFactored`] without a factorisation, [`LinalgError::DimensionMismatch`]
    /// if `b` does not have `n` rows.
    pub fn solve_in_place<R: Dim, C: Dim, S: RawStorageMut<f64, R, C>>(
        &mut self,
        b: &mut Matrix<f64, R, C, S>,
    ) -> Result<(), LinalgError> {
        const WHAT: &str = "Cholesky::solve_in_place (b)";
        if !self.valid {
            return Err(LinalgError::NotFactored { what: WHAT });
        }
        let n = self.n;
        check_dims(WHAT, b.shape(), (n, b.ncols()))?;
        let l = &self.l[..n * n];
        let y = &mut self.scratch[..n];
        for mut bc in b.column_iter_mut() {
            for (yi, bi) in y.iter_mut().zip(bc.iter()) {
                *yi = *bi;
            }
            // L z = b, column-oriented: z_j = y_j / l_jj, then y[j+1..] −= z_j·L[j+1.., j].
            for j in 0..n {
                let lj = &l[j * n + j..j * n + n];
                let (head, tail) = y.split_at_mut(j + 1);
                let zj = head[j] / lj[0];
                head[j] = zj;
                axpy(-zj, &lj[1..], tail);
            }
            // Lᵀ x = z, row-oriented: x_j = (z_j − L[j+1.., j]ᵀ x[j+1..]) / l_jj.
            for j in (0..n).rev() {
                let lj = &l[j * n + j..j * n + n];
                let (head, tail) = y.split_at_mut(j + 1);
                head[j] = (head[j] - dot(&lj[1..], tail)) / lj[0];
            }
            for (bi, yi) in bc.iter_mut().zip(y.iter()) {
                *bi = *yi;
            }
        }
        Ok(())
    }
}
