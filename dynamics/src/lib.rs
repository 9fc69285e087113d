//! Floating-base rigid-body dynamics with a Pinocchio-style `Model` / `Data` split.
#![warn(missing_docs)]

pub mod linalg;
