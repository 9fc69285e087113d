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
//! Decoding rules ([`decode`]):
//! - **Version**: a message whose `version` is not [`PROTOCOL_VERSION`] is rejected with
//!   [`DecodeError::Version`], which names both versions, even when the rest of it would not
//!   parse (the version is read first on failure).
//! - **Unknown fields are rejected** ([`DecodeError::Malformed`] names the field): a misspelt
//!   field (`"targt"`) silently ignored would leave a force target unchanged without anyone
//!   knowing, which on a robot is worse than an error. A new field comes with a new version.
//! - **Numbers**: JSON has no NaN or infinity; a `NaN` token (Python's `json.dumps` writes one)
//!   or an out-of-range literal such as `1e999` is malformed JSON. Receivers still check that
//!   every number is finite.
//! - Encoding is canonical: fields in declaration order, absent optional fields left out, floats
//!   in their shortest round-trip form, so a decoded message re-encodes to the same bytes.
//!
//! ```
//! use pfc_proto::messages::{decode, encode, State, PROTOCOL_VERSION};
//! let s = State { version: PROTOCOL_VERSION, seq: 7, t: 0.007, q: vec![0.0; 3], v: vec![], wrenches: vec![], stamp_us: None, token: None };
//! let bytes = encode(&s);
//! assert_eq!(std::str::from_utf8(&bytes).unwrap(),
//!            r#"{"version":1,"seq":7,"t":0.007,"q":[0.0,0.0,0.0],"v":[],"wrenches":[]}"#);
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

/// The protocol version this build speaks. Bumped on any change of a message's fields.
pub const PROTOCOL_VERSION: u32 = 1;

/// A wire message: a serde type with a version and a name for error messages.
pub trait Message: Serialize + DeserializeOwned {
    /// The message's name, as errors report it.
    const KIND: &'static str;
    /// Its `version` field.
    fn version(&self) -> u32;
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
    #[error("unsupported protocol version {got} in {kind}: this side speaks version {expected}")]
    Version {
        /// The message expected.
        kind: &'static str,
        /// The version in the message.
        got: u32,
        /// [`PROTOCOL_VERSION`].
        expected: u32,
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
        Ok(m) if m.version() == PROTOCOL_VERSION => Ok(m),
        Ok(m) => Err(DecodeError::Version {
            kind: M::KIND,
            got: m.version(),
            expected: PROTOCOL_VERSION,
        }),
        Err(e) => {
            // A message of another version may not parse as this one: say so rather than
            // report a field it does not have.
            #[derive(Deserialize)]
            struct Header {
                version: u32,
            }
            match serde_json::from_slice::<Header>(bytes) {
                Ok(h) if h.version != PROTOCOL_VERSION => Err(DecodeError::Version {
                    kind: M::KIND,
                    got: h.version,
                    expected: PROTOCOL_VERSION,
                }),
                _ => Err(DecodeError::Malformed {
                    kind: M::KIND,
                    reason: e.to_string(),
                }),
            }
        }
    }
}

macro_rules! message {
    ($t:ty, $kind:literal) => {
        impl Message for $t {
            const KIND: &'static str = $kind;
            fn version(&self) -> u32 {
                self.version
            }
        }
    };
}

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
