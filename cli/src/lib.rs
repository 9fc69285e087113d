//! The `pfc` command line's commands, on the typed client [`pfc_client`]: the demo (the service
//! in this process and the simulator against it), the running service's commands, batch
//! dynamics and control, and the Rerun bridge ([`record`]).
#![warn(missing_docs)]

pub mod args;
pub mod commands;
mod demo_service;
pub mod input;
#[cfg(feature = "rerun")]
pub mod record;

pub use demo_service::DemoService;
