//! What every pfc Zenoh participant (the service, the sim, the clients, a router) shares.
//!
//! - [`zenoh_config`]: the layered Zenoh configuration ([`ZenohArgs`], the command line's
//!   [`ZenohCli`]), one set of rules for every program;
//! - [`DEFAULT_ENDPOINT`]: where the service and a router listen, and the sim and the clients
//!   connect, when a command line names no endpoint and no file;
//! - [`wall_clock_us`]: the wall clock the messages' `stamp_us` fields carry;
//! - [`query`]: one query with its first reply, and a [`ConfigRequest`] answered by its
//!   [`ConfigReply`], blocking ([`query::config_request`]) and async
//!   ([`query::config_request_async`]).
//!
//! [`ConfigRequest`]: pfc_proto::messages::ConfigRequest
//! [`ConfigReply`]: pfc_proto::messages::ConfigReply
#![warn(missing_docs)]

pub mod clock;
pub mod query;
pub mod zenoh_config;

pub use clock::wall_clock_us;
pub use query::{config_request, config_request_async, query, query_async, QueryError};
pub use zenoh_config::{DefaultEndpoint, Mode, ZenohArgs, ZenohCli, ZenohConfigError};

/// The endpoint the service (or a router) listens on, and the sim and the clients connect to,
/// when no endpoint and no Zenoh configuration file is given: zenoh's usual port, loopback only.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";
