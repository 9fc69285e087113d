//! One module per `pfc` subcommand; each takes typed arguments and returns typed output.

pub mod com;
pub mod contact;
pub mod control;
pub mod demo;
pub mod dynamics;
pub mod force;
pub mod gains;
#[cfg(feature = "rerun")]
pub mod record;
pub mod router;
pub mod scenario;
pub mod stand;
pub mod status;
pub mod sweep;
pub mod watch;
