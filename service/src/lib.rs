//! The partial force controller of Del Prete et al., "Partial Force Control of Constrained
//! Floating-Base Robots" (eq. 2), and the Zenoh node that serves it.
#![warn(missing_docs)]
