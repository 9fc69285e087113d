use super::*;
use crate::config::ConfigChange;

/// A configuration request, the payload of a query on `<prefix>/config`.
///
/// The changes are applied in order, at `t` (default: the time of the last state), as one
/// transaction:
/// if any is refused, none is kept. `id` must increase from one request of a `client` to
/// the next (a repeated or older id is refused as out of order, so a retried request is
/// never applied twice).
///
/// ```json
/// {"version":2,"client":"pfc-cli-4711","id":1,
///  "changes":[{"op":"set_force","contact":"r_hand","row":0,"target":20.0,"duration":1.0}]}
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigRequest {
    /// [`PROTOCOL_VERSION`].
    pub version: u32,
    /// The client's name, unique per client session (1 to 128 characters).
    pub client: String,
    /// Request number, increasing per client.
    pub id: u64,
    /// One or more changes, applied in order as a transaction.
    pub changes: Vec<ConfigChange>,
    /// The sim time to apply them at, s (default: the last state's `t`; not before it). A
    /// lock-step sim passes the time of its next state, as an in-process run would.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The run token of the [`RunReply`](super::RunReply) that started the current run, sent
    /// by the run's sim only: its requests are then limited by a rate bucket of their own
    /// (that no other client's flood can drain) and their ids are the run's own books. Any
    /// other request leaves it out (a request with another token is an ordinary client's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub token: Option<u64>,
}
message!(ConfigRequest, "ConfigRequest");

/// A status query's payload on `<prefix>/status` (version 2): the version the client reads,
/// which the [`StatusReply`](super::StatusReply) is written in. A query without a payload is
/// a version 1 query, answered in version 1.
///
/// ```json
/// {"version":2}
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatusRequest {
    /// The client's protocol version (2 or later).
    pub version: u32,
}
message!(StatusRequest, "StatusRequest");
