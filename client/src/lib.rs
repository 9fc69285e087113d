//! Client library of pfc: the commands of the `pfc` CLI.
#![warn(missing_docs)]

pub mod commands;
pub mod input;
pub mod net;
#[cfg(feature = "rerun")]
pub mod record;
