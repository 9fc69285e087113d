//! Every message on the wire, grouped by who sends it to whom, and its one encode/decode pair.
//!
//! The wire format is JSON (serde_json), so any Zenoh client (Python's `eclipse-zenoh`, C, a
//! shell with `z_put`) can talk to the service. Each message carries `version`
//! ([`PROTOCOL_VERSION`]); the state-path messages carry the sim's sequence number `seq` and
//! sim time `t` (s), and a [`Torque`] names the `seq` of the [`State`] it answers.
//!
//! | module | message | key |
//! |---|---|---|
//! | [`sim_to_service`] | [`State`] | `<prefix>/state` |
//! | [`service_to_sim`] | [`Torque`] | `<prefix>/torque` |
//! | [`client_to_service`] | [`ConfigRequest`] | `<prefix>/config` (query payload) |
//! | [`service_to_client`] | [`ConfigReply`], [`StatusReply`], [`Diagnostics`] | `<prefix>/config`, `<prefix>/status` (replies), `<prefix>/diagnostics` |
//! | [`sim_to_service`] | [`RunRequest`] | `<prefix>/run` (query payload) |
//! | [`service_to_sim`] | [`RunReply`] | `<prefix>/run` (reply) |
//! | [`sim_to_clients`] | [`Trace`], [`Scene`], [`Event`] | `<prefix>/trace`, `<prefix>/scene`, `<prefix>/events` |
//!
//! Decoding rules ([`decode`]; the policy is [`versions`]'s):
//! - **Versions**: this side reads every version from [`OLDEST_VERSION`] to
//!   [`PROTOCOL_VERSION`] and answers a peer in the version it wrote. A message of a
//!   version outside that range is rejected with [`DecodeError::Version`], which names the
//!   versions this side speaks, even when the rest of it would not parse (the version is read
//!   first on failure).
//! - **Unknown fields are rejected within a version** ([`DecodeError::Malformed`] names the
//!   field): a misspelt field (`"targt"`) silently ignored would leave a force target
//!   unchanged without anyone knowing, which on a robot is worse than an error. A new field
//!   comes with a new version, and a field newer than the message's own version is refused
//!   too ([`Message::newer_field`]).
//! - **Numbers**: JSON has no NaN or infinity; a `NaN` token (Python's `json.dumps` writes one)
//!   or an out-of-range literal such as `1e999` is malformed JSON. Receivers still check that
//!   every number is finite.
//! - Encoding is canonical: fields in declaration order, absent optional fields left out, floats
//!   in their shortest round-trip form, so a decoded message re-encodes to the same bytes, in
//!   its own version ([`Message::set_version`] writes a message in an older version).
//!
//! ```
//! use pfc_proto::messages::{decode, encode, State, PROTOCOL_VERSION};
//! let s = State { version: PROTOCOL_VERSION, seq: 7, t: 0.007, q: vec![0.0; 3], v: vec![], wrenches: vec![], stamp_us: None, token: None };
//! let bytes = encode(&s);
//! assert_eq!(std::str::from_utf8(&bytes).unwrap(),
//!            r#"{"version":2,"seq":7,"t":0.007,"q":[0.0,0.0,0.0],"v":[],"wrenches":[]}"#);
//! assert_eq!(decode::<State>(&bytes).unwrap(), s);
//! ```

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

pub use certificate::*;
pub use client_to_service::*;
pub use service_to_client::*;
pub use service_to_sim::*;
pub use sim_to_clients::*;
pub use sim_to_service::*;
pub use versions::{speaks, OLDEST_VERSION, PROTOCOL_VERSION};

/// A wire message: a serde type with a version and a name for error messages.
pub trait Message: Serialize + DeserializeOwned {
    /// The message's name, as errors report it.
    const KIND: &'static str;
    /// Its `version` field.
    fn version(&self) -> u32;
    /// Writes this message in `version` (from [`OLDEST_VERSION`] to [`PROTOCOL_VERSION`]):
    /// sets its `version` field and drops the fields that version has not.
    fn set_version(&mut self, version: u32);
    /// The first field this message carries that its own `version` has not (a version 1
    /// message with a field of version 2), if any.
    fn newer_field(&self) -> Option<&'static str> {
        None
    }
}

/// Why a payload is not a valid message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// Not valid JSON, or not this message's shape (a missing, unknown or mistyped field).
    #[error("malformed {kind}: {reason}")]
    Malformed {
        /// The message expected.
        kind: &'static str,
        /// What serde_json reported (the field and position).
        reason: String,
    },
    /// A protocol version this side does not speak.
    #[error(
        "unsupported protocol version {got} in {kind}: this side speaks {}",
        speaks()
    )]
    Version {
        /// The message expected.
        kind: &'static str,
        /// The version in the message.
        got: u32,
    },
}

/// The JSON of a message (canonical: see the module docs).
pub fn encode<M: Message>(msg: &M) -> Vec<u8> {
    let mut out = Vec::new();
    encode_into(msg, &mut out);
    out
}

/// Writes the JSON of a message into `out` (cleared first), reusing its capacity.
pub fn encode_into<M: Message>(msg: &M, out: &mut Vec<u8>) {
    out.clear();
    // Serializing these types cannot fail: every map key is a string and no Serialize impl
    // returns an error.
    serde_json::to_writer(&mut *out, msg).expect("wire messages always serialize");
}

/// Decodes a message, checking its version (see the module docs for the rules).
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, DecodeError> {
    match serde_json::from_slice::<M>(bytes) {
        Ok(m) if versions::is_spoken(m.version()) => match m.newer_field() {
            None => Ok(m),
            Some(field) => Err(DecodeError::Malformed {
                kind: M::KIND,
                reason: format!(
                    "field `{field}` is not in protocol version {}: send version {PROTOCOL_VERSION}, or leave it out",
                    m.version()
                ),
            }),
        },
        Ok(m) => Err(DecodeError::Version {
            kind: M::KIND,
            got: m.version(),
        }),
        Err(e) => {
            // A message of another version may not parse as this one: say so rather than
            // report a field it does not have.
            #[derive(Deserialize)]
            struct Header {
                version: u32,
            }
            match serde_json::from_slice::<Header>(bytes) {
                Ok(h) if !versions::is_spoken(h.version) => Err(DecodeError::Version {
                    kind: M::KIND,
                    got: h.version,
                }),
                _ => Err(DecodeError::Malformed {
                    kind: M::KIND,
                    reason: e.to_string(),
                }),
            }
        }
    }
}

/// A message whose fields are the same in every version spoken.
macro_rules! message {
    ($t:ty, $kind:literal) => {
        impl Message for $t {
            const KIND: &'static str = $kind;
            fn version(&self) -> u32 {
                self.version
            }
            fn set_version(&mut self, version: u32) {
                self.version = version;
            }
        }
    };
}

/// The versions, what each changed, and the compatibility policy.
pub mod versions;

/// The certificate of a torque (in `Torque` and `Diagnostics`).
pub mod certificate;

/// Sent by the simulator (or the robot) to the service.
pub mod sim_to_service;

/// Sent by the service to the simulator.
pub mod service_to_sim;

/// Sent by clients to the service.
pub mod client_to_service;

/// Sent by the service to clients: replies and the diagnostics stream.
pub mod service_to_client;

/// Published by the simulator for anyone watching (the Rerun bridge, `pfc watch`).
pub mod sim_to_clients;
