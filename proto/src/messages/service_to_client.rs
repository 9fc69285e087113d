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
/// {"version":2,"client":"pfc-cli-4711","id":1,"accepted":true,"t":1.234,"generation":3}
/// {"version":2,"client":"pfc-cli-4711","id":2,"accepted":false,"kind":"refused","failed_change":0,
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
    /// States without the current run's token, from a session other than the run's sim
    /// (ignored, no torque).
    #[serde(default)]
    pub state_foreign: u64,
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
/// {"version":2,"robot":"coman23","prefix":"pfc/coman23","health":"ok","stale":false,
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
    /// The protocol versions the service speaks (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol: Option<ProtocolVersions>,
}

impl Message for StatusReply {
    const KIND: &'static str = "StatusReply";
    fn version(&self) -> u32 {
        self.version
    }
    fn set_version(&mut self, version: u32) {
        self.version = version;
        if version < 2 {
            self.protocol = None;
        }
    }
    fn newer_field(&self) -> Option<&'static str> {
        (self.version < 2 && self.protocol.is_some()).then_some("protocol")
    }
}

/// The protocol versions a side speaks: it reads each of them and answers a peer in the
/// version the peer wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolVersions {
    /// The oldest version read ([`OLDEST_VERSION`]).
    pub oldest: u32,
    /// The newest, the one written by default ([`PROTOCOL_VERSION`]).
    pub newest: u32,
}

impl ProtocolVersions {
    /// This build's versions.
    pub const THIS: Self = Self {
        oldest: OLDEST_VERSION,
        newest: PROTOCOL_VERSION,
    };
}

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
    /// Force-controlled: the reference `f_ref` the row must exert (N or N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Force-controlled with force feedback: the correction added to the reference, so that
    /// eq. (2) was given `f_f* = target + correction`; absent when zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correction: Option<f64>,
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
/// {"version":2,"seq":1000,"t":1.0,"q":["… nq"],"tau":["… n"],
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
    /// Force-controlled rows with feedback gains whose measured force was missing or not
    /// finite in this step: they ran feed-forward (their integral held); absent when none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub feedback_missing: u32,
    /// The certificate of the torque published (see [`Certificate`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
}
message!(Diagnostics, "Diagnostics");

fn is_zero(x: &u32) -> bool {
    *x == 0
}
