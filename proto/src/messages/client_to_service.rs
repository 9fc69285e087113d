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
/// {"version":1,"client":"pfc-cli-4711","id":1,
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
}
message!(ConfigRequest, "ConfigRequest");
