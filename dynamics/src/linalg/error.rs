//! Errors of the linear-algebra kernels.

/// Why a decomposition or solve was refused.
///
/// The kernels never panic on bad dimensions: every public entry point checks its inputs and
/// returns one of these instead. Constructing an error allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// The input is larger than the workspace was built for.
    #[error("{what}: a {rows}×{cols} input exceeds the workspace capacity {max_rows}×{max_cols}")]
    CapacityExceeded {
        /// The operation that refused the input.
        what: &'static str,
        /// Rows of the input.
        rows: usize,
        /// Columns of the input.
        cols: usize,
        /// Row capacity of the workspace.
        max_rows: usize,
        /// Column capacity of the workspace.
        max_cols: usize,
    },
    /// An argument does not have the size the operation needs.
    #[error("{what}: expected a {expected_rows}×{expected_cols} matrix, got {rows}×{cols}")]
    DimensionMismatch {
        /// The operation and argument that were refused.
        what: &'static str,
        /// Rows the operation needs.
        expected_rows: usize,
        /// Columns the operation needs.
        expected_cols: usize,
        /// Rows of the argument.
        rows: usize,
        /// Columns of the argument.
        cols: usize,
    },
    /// A Cholesky factorisation ([`crate::tree_cholesky::factor`]) met a pivot that is not
    /// strictly positive (or is NaN).
    #[error("matrix is not positive definite: pivot {pivot} is not strictly positive")]
    NotPositiveDefinite {
        /// Index of the column whose pivot failed.
        pivot: usize,
    },
    /// The input has a NaN or infinite entry.
    #[error("{what}: the input has a NaN or infinite entry")]
    NonFinite {
        /// The operation that refused the input.
        what: &'static str,
    },
    /// A solve was asked of a workspace that holds no valid decomposition.
    #[error("{what}: no valid decomposition (never computed, or the last one failed)")]
    NotFactored {
        /// The operation that was refused.
        what: &'static str,
    },
}

/// `Ok(())` if `rows × cols` fits in `max_rows × max_cols`.
pub(crate) fn check_capacity(
    what: &'static str,
    rows: usize,
    cols: usize,
    max_rows: usize,
    max_cols: usize,
) -> Result<(), LinalgError> {
    if rows <= max_rows && cols <= max_cols {
        Ok(())
    } else {
        Err(LinalgError::CapacityExceeded {
            what,
            rows,
            cols,
            max_rows,
            max_cols,
        })
    }
}

/// `Ok(())` if the argument is `expected_rows × expected_cols`.
pub(crate) fn check_dims(
    what: &'static str,
    (rows, cols): (usize, usize),
    (expected_rows, expected_cols): (usize, usize),
) -> Result<(), LinalgError> {
    if rows == expected_rows && cols == expected_cols {
        Ok(())
    } else {
        Err(LinalgError::DimensionMismatch {
            what,
            expected_rows,
            expected_cols,
            rows,
            cols,
        })
    }
}
