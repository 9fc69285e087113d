//! The protocol's versions and its compatibility policy (docs/protocol.md, "Versions and
//! compatibility", says the same for peers in other languages).
//!
//! | version | what it changed |
//! |---|---|
//! | 1 | the first published protocol: states, torques, configuration, status, runs, traces |
//! | 2 | a [`Torque`](super::Torque) names the run `token` of the state it answers; a [`StatusReply`](super::StatusReply) says which versions the service speaks (`protocol`); a status query may carry a [`StatusRequest`](super::StatusRequest) |
//!
//! The policy:
//! - **Each side reads every version from [`OLDEST_VERSION`] to [`PROTOCOL_VERSION`]** and
//!   answers a peer in the version the peer wrote: a peer written to version 1 keeps working
//!   unchanged against a version 2 service. What version 1 had no word for is left out of the
//!   answers it gets.
//! - **A version outside that range is refused, never dropped silently**: a query gets a reply
//!   saying which versions this side speaks; a state gets a hold torque (written in
//!   [`PROTOCOL_VERSION`], which a newer peer reads) whose reason says the same.
//! - **Within a version, unknown fields are refused**, naming the field: a misspelt field must
//!   not be ignored (a force target left unchanged without anyone knowing). Strictness costs a
//!   peer nothing, since every change of a message's fields is a new version, whose messages an
//!   older side refuses by version, naming the versions it speaks; and a field newer than its
//!   message's own version is refused too ([`Message::newer_field`](super::Message::newer_field)).
//! - **Every published version's messages are frozen** (`proto/tests/fixtures/v<N>/`): today's
//!   decoder reads each one and re-encodes it byte for byte.

use serde::Deserialize;

/// The newest protocol version, the one this build writes unless it answers an older peer.
/// Bumped on any change of a message's fields.
pub const PROTOCOL_VERSION: u32 = 2;

/// The oldest protocol version this build still reads, and answers in.
pub const OLDEST_VERSION: u32 = 1;

/// Whether this build reads and answers `version`.
pub fn is_spoken(version: u32) -> bool {
    (OLDEST_VERSION..=PROTOCOL_VERSION).contains(&version)
}

/// The versions this side speaks, in words: "versions 1 to 2".
pub fn speaks() -> String {
    if OLDEST_VERSION == PROTOCOL_VERSION {
        format!("version {PROTOCOL_VERSION}")
    } else {
        format!("versions {OLDEST_VERSION} to {PROTOCOL_VERSION}")
    }
}

/// What every message of every version starts with, read from a message that does not
/// parse as this side's: its version and, on the state path, its `seq`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub struct Header {
    /// The message's protocol version.
    pub version: u32,
    /// Its sequence number, when it has one.
    #[serde(default)]
    pub seq: Option<u64>,
}

/// The [`Header`] of a payload, if it is a JSON object with a `version`.
pub fn header(bytes: &[u8]) -> Option<Header> {
    serde_json::from_slice(bytes).ok()
}

/// What a peer of an unsupported `version` must change, for a refusal's reason.
pub fn what_to_change(version: u32) -> String {
    if version > PROTOCOL_VERSION {
        format!(
            "this side speaks {}: write version {PROTOCOL_VERSION} messages, or upgrade this side",
            speaks()
        )
    } else {
        format!(
            "this side speaks {}: upgrade the peer to version {OLDEST_VERSION} or later",
            speaks()
        )
    }
}
