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
//! let s = State { version: PROTOCOL_VERSION, seq: 7, t: 0.007, q: vec![0.0; 3], v: vec![], wrenches: vec![], stamp_us: None };
//! let bytes = encode(&s);
//! assert_eq!(std::str::from_utf8(&bytes).unwrap(),
//!            r#"{"version":1,"seq":7,"t":0.007,"q":[0.0,0.0,0.0],"v":[],"wrenches":[]}"#);
//! assert_eq!(decode::<State>(&bytes).unwrap(), s);
//! ```

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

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

/// Sent by the simulator (or the robot) to the service.
pub mod sim_to_service {
    use super::*;
    use crate::ContactWrench;

    /// The robot's state at sim time `t`, on `<prefix>/state`.
    ///
    /// ```json
    /// {"version":1,"seq":42,"t":0.042,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,"… nq values"],
    ///  "v":["… nv values"],
    ///  "wrenches":[{"name":"l_foot","force":[0.0,0.0,152.1],"moment":[0.0,0.0,0.0]}]}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct State {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// Sequence number, strictly increasing within a run. A state whose `seq` is not above
        /// the last one the service accepted is stale (or repeated) and is ignored.
        pub seq: u64,
        /// Sim time, s.
        pub t: f64,
        /// Configuration (nq): base position, base quaternion `x y z w`, joints.
        pub q: Vec<f64>,
        /// Velocity (nv): base linear and angular velocity (base frame), joint rates.
        pub v: Vec<f64>,
        /// Measured contact wrenches by contact name (any subset; an unknown name is ignored,
        /// so a sim may report a contact the controller has not added yet).
        pub wrenches: Vec<ContactWrench>,
        /// The sender's wall clock when it published this, µs since the UNIX epoch (for the
        /// one-way latency; meaningful across machines only with synchronised clocks).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub stamp_us: Option<u64>,
    }
    message!(State, "State");

    /// The start of a run, the payload of a query on `<prefix>/run`, answered with a
    /// [`RunReply`](super::RunReply).
    ///
    /// The service drops its controller and its sequence books, checks that the sim's robot
    /// is its own (name, `nq`, `nv`), takes `stack` as the stack to start with (default: the
    /// node's own) and builds the controller at the initial state `(t, q, v)` when given (so
    /// configuration changes are accepted before the first state, as in-process), else at the
    /// next state, whatever its `seq`. A sim sends one when it starts, so a restarted sim
    /// resynchronises the service.
    ///
    /// ```json
    /// {"version":1,"sim":"pfc-sim-4711","robot":"coman23","nq":30,"nv":29,
    ///  "stack":{"contacts":["…"],"tasks":["…"]},"diagnostics_every":1}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RunRequest {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The sim's name (1 to 128 characters).
        pub sim: String,
        /// The robot model's name.
        pub robot: String,
        /// Its configuration size.
        pub nq: usize,
        /// Its velocity size.
        pub nv: usize,
        /// The stack to start with (default: the service's initial stack).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub stack: Option<crate::config::StackConfig>,
        /// Publish diagnostics every this many steps during the run (default: the service's
        /// setting; 1 gives a lock-step sim a report of every step).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub diagnostics_every: Option<u64>,
        /// The initial sim time, s (default 0).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub t: Option<f64>,
        /// The initial configuration (nq): build the controller now, at `(t, q, v)`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub q: Option<Vec<f64>>,
        /// The initial velocity (nv), with `q`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub v: Option<Vec<f64>>,
    }
    message!(RunRequest, "RunRequest");
}

/// Sent by the service to the simulator.
pub mod service_to_sim {
    use super::*;

    /// Whether a torque is the controller's output or a safe hold.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum TorqueStatus {
        /// τ* of eq. (2) for this state.
        Ok,
        /// The state could not be controlled (invalid, or the step failed): `tau` is the last
        /// good torque, or zeros before the first one, and `reason` says why. A sim should
        /// apply its own safe fallback (e.g. joint damping) when it sees holds.
        Hold,
    }

    /// The joint torques answering one [`State`](super::State), on `<prefix>/torque`.
    ///
    /// ```json
    /// {"version":1,"seq":42,"t":0.042,"tau":[0.12,-3.4,"… n values"],"status":"ok","clipped":0}
    /// {"version":1,"seq":43,"t":0.043,"tau":["…"],"status":"hold","reason":"q: expected 30, got 29","clipped":0}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Torque {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The `seq` of the state this answers.
        pub seq: u64,
        /// The `t` of that state, s.
        pub t: f64,
        /// Joint torques (n = nv − 6), N·m, in the model's joint order. Always finite.
        pub tau: Vec<f64>,
        /// Controller output, or a safe hold.
        pub status: TorqueStatus,
        /// Why this is a hold.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub reason: Option<String>,
        /// Joints whose torque was clipped to its limit.
        pub clipped: u32,
        /// The service's wall clock when the state arrived, µs since the UNIX epoch.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub received_us: Option<u64>,
        /// The service's wall clock when it published this, µs since the UNIX epoch.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub stamp_us: Option<u64>,
        /// How exactly this torque realises eq. (2) and how far the supporting contacts are
        /// from their limits (absent on a hold).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub certificate: Option<Certificate>,
    }
    message!(Torque, "Torque");

    /// How the supporting forces (the free part of eq. (2)) were chosen.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum QpOutcomeView {
        /// Least-norm torque (`settings.internal_forces.constrained` is false).
        #[default]
        Off,
        /// Nothing to choose (no limit row, or exactly 6 supporting rows).
        Free,
        /// The QP's optimum: every limit holds.
        Optimal,
        /// No choice meets every limit: the least-violating one (see `violation`).
        Infeasible,
        /// The QP failed: least-norm torque.
        Failed,
    }

    /// One supporting contact's distance from its limits.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ContactMargin {
        /// Contact name.
        pub contact: String,
        /// Its normal force, N (the rigid-contact prediction with this torque).
        pub normal_force: f64,
        /// `μ f_n − ‖f_t‖`, N: negative outside the friction cone.
        pub friction_margin: f64,
        /// Distance of the centre of pressure from the nearest sole edge, m (negative outside);
        /// absent without a sole or when the normal force is not positive.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub cop_margin: Option<f64>,
    }

    /// The certificate of one torque.
    ///
    /// ```json
    /// {"force_error":0.0,"dynamics_residual":3.1e-13,"constraint_residual":2.2e-14,"base_rank":6,
    ///  "qp":"optimal","qp_iterations":2,"qp_active":1,
    ///  "contacts":[{"contact":"l_foot","normal_force":152.0,"friction_margin":121.6,"cop_margin":0.031}]}
    /// ```
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Certificate {
        /// The predicted `‖f_f − f_f*‖` under rigid contacts with the torque sent, N: evaluated
        /// by the rigid-contact solve when a residual is above round-off (a clipped torque);
        /// 0 otherwise, where the law is exact by construction. Absent when the solve could not
        /// be done (`J_c` without full row rank).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub force_error: Option<f64>,
        /// `‖M q̈₁ + h − J_sᵀ f_s − J_fᵀ f_f* − Sᵀτ‖` for the torque sent (N, N·m).
        pub dynamics_residual: f64,
        /// `‖J_c q̈₁ + J̇_c q̇ + K_d J_c q̇‖`: the constraint level's residual, m/s² (rad/s²).
        pub constraint_residual: f64,
        /// The rank of the supporting rows' base block `J_s[:, 0..6]` (6: the law is solvable).
        pub base_rank: u32,
        /// How the supporting forces were chosen.
        pub qp: QpOutcomeView,
        /// Active-set changes of the QP.
        #[serde(default)]
        pub qp_iterations: u32,
        /// Limits active at the QP's solution.
        #[serde(default)]
        pub qp_active: u32,
        /// The largest violation of a limit row by the chosen forces, N (0: all hold).
        #[serde(default)]
        pub violation: f64,
        /// Every contact with a supporting row, in row order.
        #[serde(default)]
        pub contacts: Vec<ContactMargin>,
    }

    /// The answer to a [`RunRequest`](super::RunRequest).
    ///
    /// ```json
    /// {"version":1,"accepted":true,"run":3,"subscribed":true}
    /// {"version":1,"accepted":false,"error":"robot 'talos' (nq 39) is not this service's 'coman23' (nq 30)","run":2,"subscribed":true}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RunReply {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// Whether the run starts.
        pub accepted: bool,
        /// Why not.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub error: Option<String>,
        /// Runs started so far on this service (this one included when accepted).
        pub run: u64,
        /// Whether the service already sees a subscriber on its torque key (and on its
        /// diagnostics key when the run asks for them at every step). A sim that has just
        /// declared its subscribers repeats the request until it does, so that the answer
        /// to its first state is not published before its subscriber is known.
        pub subscribed: bool,
    }
    message!(RunReply, "RunReply");
}

/// Sent by clients to the service.
pub mod client_to_service {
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
}

/// Sent by the service to clients: replies and the diagnostics stream.
pub mod service_to_client {
    use super::*;
    use crate::config::{ContactKind, ControllerSettings};

    /// Why a configuration request was refused.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum RejectKind {
        /// The payload is not a `ConfigRequest` (bad JSON, a missing or unknown field, a NaN).
        Malformed,
        /// An unsupported protocol version.
        Version,
        /// The `id` is not above the client's previous one.
        OutOfOrder,
        /// More requests than the service accepts per second.
        RateLimited,
        /// No state has arrived yet, so there is no controller to change.
        NoState,
        /// The controller refused a change (unknown name, wrong size, a limit, a stack that
        /// cannot hold the base, ...).
        Refused,
    }

    /// The reply to a [`ConfigRequest`](super::ConfigRequest).
    ///
    /// ```json
    /// {"version":1,"client":"pfc-cli-4711","id":1,"accepted":true,"t":1.234,"generation":3}
    /// {"version":1,"client":"pfc-cli-4711","id":2,"accepted":false,"kind":"refused","failed_change":0,
    ///  "error":"change 0 (set_force) refused: unknown contact 'r_hnd'; the previous configuration is kept","generation":3}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ConfigReply {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The request's client, when it could be read.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub client: Option<String>,
        /// The request's id, when it could be read.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub id: Option<u64>,
        /// Whether every change was applied.
        pub accepted: bool,
        /// Why it was refused.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub kind: Option<RejectKind>,
        /// The index of the refused change in `changes`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub failed_change: Option<usize>,
        /// What was wrong, and that the previous configuration is kept.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub error: Option<String>,
        /// The sim time the changes were applied at, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub t: Option<f64>,
        /// Configuration generation after this request: the number of accepted requests.
        pub generation: u64,
    }
    message!(ConfigReply, "ConfigReply");

    /// The service's health.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum Health {
        /// No valid state yet: no controller.
        WaitingForState,
        /// Controlling: the last state was answered with τ*.
        Ok,
        /// The last state was answered with a hold (see `last_error`).
        Holding,
        /// No state for longer than `stale_after_ms`.
        Stale,
    }

    /// The mode of one contact row, as status reports it.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum RowModeView {
        /// In `J_s`.
        Supporting,
        /// In `J_f`, with a target.
        Force,
        /// Becoming supporting: the torque blends from holding `target` on the row to the
        /// supporting one.
        Handover,
    }

    /// What a contact is doing, as status reports it.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum PhaseView {
        /// In contact, rows as configured.
        Active,
        /// Being broken (force ramping to zero).
        Breaking,
        /// Being made (force ramping from the measured value).
        Making,
    }

    /// One row of a contact.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RowView {
        /// Row index within the contact.
        pub row: usize,
        /// Supporting or force-controlled.
        pub mode: RowModeView,
        /// Force-controlled: the target now, `f_f*(t)` (N or N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub target: Option<f64>,
        /// Force-controlled: the end of the current ramp.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub goal: Option<f64>,
    }

    /// One contact of the current configuration.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ContactView {
        /// Name.
        pub name: String,
        /// The model frame it is attached to.
        pub frame: String,
        /// Point or surface.
        pub kind: ContactKind,
        /// Transition phase.
        pub phase: PhaseView,
        /// Its rows.
        pub rows: Vec<RowView>,
    }

    /// One task of the current configuration.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct TaskView {
        /// Name.
        pub name: String,
        /// `com`, `frame` or `posture`.
        #[serde(rename = "type")]
        pub kind: String,
        /// `Kp` now (1/s²).
        pub kp: f64,
        /// `Kd` now (1/s).
        pub kd: f64,
        /// The end of the current target ramp: the COM or frame position (m); absent for
        /// postures.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub target: Option<[f64; 3]>,
    }

    /// The controller's configuration as it is now (a [`StackConfig`](crate::config::StackConfig)
    /// seen from the running controller).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ConfigView {
        /// Contacts in row order.
        pub contacts: Vec<ContactView>,
        /// Contacts waiting to touch before they are added.
        pub pending_contacts: Vec<String>,
        /// Tasks, highest priority first.
        pub tasks: Vec<TaskView>,
        /// Settings and limits.
        pub settings: ControllerSettings,
    }

    /// Counters of what the service received and did.
    #[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Counters {
        /// State payloads received (valid or not).
        pub states: u64,
        /// Torques published with status `ok`.
        pub torques: u64,
        /// Torques published with status `hold`.
        pub holds: u64,
        /// Configuration requests received.
        pub config_requests: u64,
        /// Configuration requests accepted.
        pub config_accepted: u64,
        /// Status requests answered.
        pub status_requests: u64,
        /// Diagnostics published.
        pub diagnostics: u64,
        /// Diagnostics dropped because the publisher was behind.
        pub diagnostics_dropped: u64,
        /// Runs started by a [`RunRequest`](super::RunRequest).
        #[serde(default)]
        pub runs: u64,
    }

    /// Rejected messages, by kind.
    #[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Rejections {
        /// States that are not valid JSON or not a `State` (ignored, no torque).
        pub state_malformed: u64,
        /// States of another protocol version (ignored, no torque).
        pub state_version: u64,
        /// States whose `seq` was not above the last accepted one (ignored, no torque).
        pub state_stale_seq: u64,
        /// States with wrong vector sizes, non-finite numbers or a non-unit quaternion
        /// (answered with a hold).
        pub state_invalid: u64,
        /// Control steps that failed (answered with a hold).
        pub step_failed: u64,
        /// Configuration requests that are not valid JSON or not a `ConfigRequest`.
        pub config_malformed: u64,
        /// Configuration requests of another protocol version.
        pub config_version: u64,
        /// Configuration requests with an id not above the client's previous one.
        pub config_out_of_order: u64,
        /// Configuration requests over the rate limit.
        pub config_rate_limited: u64,
        /// Configuration requests before the first state.
        pub config_no_state: u64,
        /// Configuration requests the controller refused.
        pub config_refused: u64,
        /// Run requests refused (malformed, another robot, a bad stack).
        #[serde(default)]
        pub run_refused: u64,
    }

    /// Timing of the control step (`Controller::step` alone), over the last `samples` steps.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Timing {
        /// Number of steps in the window.
        pub samples: u64,
        /// Median, µs.
        pub p50_us: f64,
        /// 99th percentile, µs.
        pub p99_us: f64,
        /// Largest, µs.
        pub max_us: f64,
    }

    /// The last state the service accepted.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct LastState {
        /// Its sequence number.
        pub seq: u64,
        /// Its sim time, s.
        pub t: f64,
        /// Wall-clock time since it arrived, ms.
        pub age_ms: f64,
    }

    /// The reply to a query on `<prefix>/status` (the query's payload is ignored).
    ///
    /// ```json
    /// {"version":1,"robot":"coman23","prefix":"pfc/coman23","health":"ok","stale":false,
    ///  "stale_after_ms":100,"last_state":{"seq":1000,"t":1.0,"age_ms":0.4},
    ///  "config":{"contacts":[{"name":"l_foot","frame":"l_sole","kind":"surface","phase":"active",
    ///    "rows":[{"row":0,"mode":"supporting"},"…"]}],"pending_contacts":[],
    ///    "tasks":[{"name":"com","type":"com","kp":100.0,"kd":20.0,"target":[0.0,0.0,0.52]}],
    ///    "settings":{"mode":"partial_force","…":"…"}},
    ///  "generation":2,"counters":{"states":1000,"torques":999,"holds":1,"…":0},
    ///  "rejected":{"state_malformed":0,"state_invalid":1,"…":0},
    ///  "timing":{"samples":1000,"p50_us":21.5,"p99_us":30.2,"max_us":61.0},"uptime_s":12.5}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct StatusReply {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The robot model's name.
        pub robot: String,
        /// The key prefix served.
        pub prefix: String,
        /// Health.
        pub health: Health,
        /// No state for longer than `stale_after_ms` (after at least one).
        pub stale: bool,
        /// The stale threshold, ms.
        pub stale_after_ms: u64,
        /// The last accepted state.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub last_state: Option<LastState>,
        /// The configuration now (absent before the first state).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub config: Option<ConfigView>,
        /// Number of accepted configuration requests.
        pub generation: u64,
        /// What the service did.
        pub counters: Counters,
        /// What it rejected, by kind.
        pub rejected: Rejections,
        /// Control-step timing.
        pub timing: Timing,
        /// The last rejection or failure, in words.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub last_error: Option<String>,
        /// Seconds since the service started.
        pub uptime_s: f64,
    }
    message!(StatusReply, "StatusReply");

    /// One contact row of a control step.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RowDiagnostics {
        /// Contact name.
        pub contact: String,
        /// Row within the contact.
        pub row: usize,
        /// Supporting (`J_s`) or force-controlled (`J_f`).
        pub supporting: bool,
        /// Row direction, world axes.
        pub direction: [f64; 3],
        /// Force-controlled: the target `f_f*` (N or N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub target: Option<f64>,
        /// Supporting: the force the rigid-contact model predicts `f_s`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub predicted: Option<f64>,
        /// The measured force along the row, when the state carried the contact's wrench.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub measured: Option<f64>,
        /// A force-controlled row holding its target after its ramp (left out when false).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub held: bool,
    }

    /// One task of a control step.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct TaskDiagnostics {
        /// Task name.
        pub name: String,
        /// Norm of its position error.
        pub error: f64,
        /// DoFs it could use (rank of `J_i N_p(i)`).
        pub rank: usize,
    }

    /// What one control step did, on `<prefix>/diagnostics` (every `k`-th successful step).
    ///
    /// It carries what a trace needs too (the robot's `q` for a 3D view, the contact forces
    /// measured and targeted, the COM and its reference, τ), so the Rerun bridge subscribes to
    /// this key and no separate trace stream is published.
    ///
    /// ```json
    /// {"version":1,"seq":1000,"t":1.0,"q":["… nq"],"tau":["… n"],
    ///  "rows":[{"contact":"r_hand","row":0,"supporting":false,"direction":[0.0,1.0,0.0],"target":20.0,"measured":19.98},
    ///          {"contact":"l_foot","row":2,"supporting":true,"direction":[0.0,0.0,1.0],"predicted":151.0,"measured":150.2}],
    ///  "com":[0.01,0.0,0.52],"com_target":[0.01,0.0,0.52],
    ///  "tasks":[{"name":"com","error":0.0001,"rank":2}],"compute_us":21.4,"clipped":0}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Diagnostics {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The `seq` of the state this step answered.
        pub seq: u64,
        /// Its sim time, s.
        pub t: f64,
        /// The state's configuration (nq).
        pub q: Vec<f64>,
        /// The torque published (n), N·m.
        pub tau: Vec<f64>,
        /// Every contact row, in `J_c` order.
        pub rows: Vec<RowDiagnostics>,
        /// The centre of mass, m (world).
        pub com: [f64; 3],
        /// The reference of the first COM task at `t` (its ramp's value now), m.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub com_target: Option<[f64; 3]>,
        /// Every task, highest priority first.
        pub tasks: Vec<TaskDiagnostics>,
        /// Time of `Controller::step`, µs.
        pub compute_us: f64,
        /// Joints whose torque was clipped.
        pub clipped: u32,
        /// The joints whose torque was clipped (indices in joint order); absent when none.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        pub clipped_joints: Vec<u32>,
        /// The certificate of the torque published (see [`Certificate`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub certificate: Option<super::Certificate>,
    }
    message!(Diagnostics, "Diagnostics");
}

/// Published by the simulator for anyone watching (the Rerun bridge, `pfc watch`).
pub mod sim_to_clients {
    use super::*;

    /// One contact sensor's measured wrench at a control step.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ContactTrace {
        /// Sensor (contact group) name.
        pub name: String,
        /// Its reference point, m (world).
        pub point: [f64; 3],
        /// Total force on the robot, N (world).
        pub force: [f64; 3],
        /// Moment about `point`, N·m (world).
        pub moment: [f64; 3],
        /// Whether any of its points touches.
        pub touching: bool,
    }

    /// What the sim applied at one control step, on `<prefix>/trace`.
    ///
    /// ```json
    /// {"version":1,"seq":1000,"t":1.0,"q":["… nq"],"tau":["… n"],"fallback":false,
    ///  "contacts":[{"name":"r_hand","point":[0.3,-0.2,0.8],"force":[0.0,-20.0,0.0],"moment":[0.0,0.0,0.0],"touching":true}],
    ///  "latency_us":112.0}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Trace {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The state's `seq`.
        pub seq: u64,
        /// Sim time, s.
        pub t: f64,
        /// Configuration (nq).
        pub q: Vec<f64>,
        /// The torque applied over the next control period (n), N·m.
        pub tau: Vec<f64>,
        /// Whether `tau` is the sim's safe fallback (joint damping) rather than the service's.
        pub fallback: bool,
        /// Every contact sensor.
        pub contacts: Vec<ContactTrace>,
        /// State published → its torque received, µs (none when no torque came in time).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub latency_us: Option<f64>,
    }
    message!(Trace, "Trace");

    /// A plane of the scene (the ground, a wall).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct PlaneView {
        /// Name.
        pub name: String,
        /// A point on it, m.
        pub point: [f64; 3],
        /// Its unit normal, pointing out of the obstacle.
        pub normal: [f64; 3],
    }

    /// The scene of a run, on `<prefix>/scene` (published at the start of a run, and served as
    /// a queryable while it lasts).
    ///
    /// ```json
    /// {"version":1,"scenario":"wall","robot":"coman23","nq":30,"nv":29,"control_hz":1000.0,
    ///  "duration":6.0,"lock_step":true,"planes":[{"name":"ground","point":[0.0,0.0,0.0],"normal":[0.0,0.0,1.0]}]}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Scene {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// The scenario's name.
        pub scenario: String,
        /// Where the robot model comes from: `coman23` (built in) or a URDF path.
        pub robot: String,
        /// Its configuration size.
        pub nq: usize,
        /// Its velocity size.
        pub nv: usize,
        /// Control rate, Hz.
        pub control_hz: f64,
        /// Run length, s.
        pub duration: f64,
        /// Lock-step (else real-time).
        pub lock_step: bool,
        /// The contact planes.
        pub planes: Vec<PlaneView>,
    }
    message!(Scene, "Scene");

    /// Something that happened in a run (a scenario event applied or refused), on
    /// `<prefix>/events`.
    ///
    /// ```json
    /// {"version":1,"t":1.0,"source":"sim","text":"set_force r_hand row 1 → 20 N over 1 s: accepted"}
    /// ```
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Event {
        /// [`PROTOCOL_VERSION`].
        pub version: u32,
        /// Sim time, s.
        pub t: f64,
        /// Who reports it (`sim`, `service`, a client's name).
        pub source: String,
        /// What happened.
        pub text: String,
    }
    message!(Event, "Event");
}
