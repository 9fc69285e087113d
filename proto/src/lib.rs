//! Wire messages, task configuration and key expressions of pfc.
//!
//! Everything that crosses a process boundary is a serde type defined here, encoded as JSON.
#![warn(missing_docs)]

pub mod config;
pub mod keys;
pub mod limits;
pub mod messages;
pub mod wrench;

pub use wrench::ContactWrench;
