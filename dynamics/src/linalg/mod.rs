//! Dense linear-algebra kernels that allocate nothing after set-up.
//!
//! The 1 kHz control step must not touch the heap, and nalgebra's `SVD` and `QR` on
//! `DMatrix` allocate their results. The workspaces here are built once with maximum dimensions
//! and then decompose any matrix that fits, of any storage (`DMatrix`, views, static matrices),
//! into their own buffers; results are read as views of the right size.
//!
//! - [`Cod`]: complete orthogonal decomposition (Householder QR with column pivoting of `Aᵀ`,
//!   then an RZ step when needed): the minimum-norm least-squares solve `x = A⁺ b`
//!   ([`Cod::solve_min_norm`]) and the pseudo-inverse ([`Cod::pinv_into`]), orthonormal bases of
//!   `range(Aᵀ)` and `null(A)`, the numerical rank by a [`Tolerance`]. The controller's
//!   hierarchy and torque law use it.
//!
//! The tree-sparse `LᵀL` factorisation of joint-space matrices, which the simulator uses, is an
//! algorithm on the kinematic tree: [`crate::tree_cholesky`].
//!
//! Every public entry point checks its dimensions and returns a [`LinalgError`] instead of
//! panicking.

mod cod;
mod error;
mod kernels;
mod reflect;
mod tolerance;

pub use cod::Cod;
pub use error::LinalgError;
pub use tolerance::Tolerance;
