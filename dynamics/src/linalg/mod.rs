//! Dense linear-algebra kernels that allocate nothing after set-up.
//!
//! The 1 kHz control step must not touch the heap, and nalgebra's `SVD`, `QR` and `Cholesky` on
//! `DMatrix` allocate their results. The workspaces here are built once with maximum dimensions
//! and then decompose any matrix that fits, of any storage (`DMatrix`, views, static matrices),
//! into their own buffers; results are read as views of the right size.
//!
//! - [`JacobiSvd`]: thin SVD `A = U Σ Vᵀ` by one-sided Jacobi rotations, to machine precision;
//!   numerical rank by a [`Tolerance`]; the truncated pseudo-inverse applied to right-hand sides
//!   ([`JacobiSvd::solve_min_norm`], `x = A⁺ b`) or formed ([`JacobiSvd::pinv_into`]);
//!   orthonormal bases of `range(A)`, `range(Aᵀ)` and `null(A)`.
//! - [`Cholesky`]: `A = L Lᵀ` of a symmetric positive-definite matrix and in-place solves.
//!
//! Every public entry point checks its dimensions and returns a [`LinalgError`] instead of
//! panicking.
//!
//! # Example
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use pfc_dynamics::linalg::{JacobiSvd, Tolerance};
//!
//! let mut svd = JacobiSvd::new(6, 29).with_tolerance(Tolerance::DEFAULT);
//! // A rank-1 2×3 matrix: the second row is twice the first.
//! let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
//! svd.compute(&a)?;
//! assert_eq!(svd.rank(), 1);
//!
//! // x = A⁺ b, the least-norm least-squares solution, without forming A⁺.
//! let b = DVector::from_column_slice(&[1.0, 2.0]);
//! let mut x = DVector::zeros(3);
//! svd.solve_min_norm(&b, &mut x)?;
//! assert!((&a * &x - &b).norm() < 1e-12);
//!
//! // Orthonormal basis of the null space: 3×2 here, with A N = 0.
//! let n = svd.null_space().clone_owned();
//! assert_eq!(n.shape(), (3, 2));
//! assert!((&a * &n).norm() < 1e-12);
//! # Ok::<(), pfc_dynamics::linalg::LinalgError>(())
//! ```

mod cholesky;
mod cod;
mod error;
mod kernels;
mod svd;
mod tolerance;

#[cfg(test)]
mod tests;

pub use cholesky::Cholesky;
pub use cod::Cod;
pub use error::LinalgError;
pub use svd::JacobiSvd;
pub use tolerance::Tolerance;
