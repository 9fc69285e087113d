use super::*;
use crate::ContactWrench;

/// The robot's state at sim time `t`, on `<prefix>/state`.
///
/// ```json
/// {"version":2,"seq":42,"t":0.042,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,"… nq values"],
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
    /// The run token of the [`RunReply`](super::RunReply) that started the current run.
    /// Once a run was started by a [`RunRequest`], a state without the run's token comes from
    /// another session (a second, misconfigured sim): it is not stepped, it is counted
    /// (`rejected.state_foreign`), and it is answered with a hold saying so (at most ten a
    /// second), so it cannot take the loop over; a new `RunRequest` is the way to take over.
    /// Before any run request, states need no token. In a run started by a version 1
    /// request, a version 1 state may leave it out until the run's sim has sent it once (a
    /// sim written before the token); a version 2 run needs it in every state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub token: Option<u64>,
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
/// {"version":2,"sim":"pfc-sim-4711","robot":"coman23","nq":30,"nv":29,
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
