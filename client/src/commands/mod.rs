//! One module per `pfc` subcommand; each takes typed arguments and returns typed output.

pub mod control;
pub mod dynamics;
