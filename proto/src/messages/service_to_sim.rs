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
/// {"version":2,"seq":42,"t":0.042,"tau":[0.12,-3.4,"… n values"],"status":"ok","clipped":0}
/// {"version":2,"seq":43,"t":0.043,"tau":["…"],"status":"hold","reason":"q: expected 30, got 29","clipped":0}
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
    /// How exactly this torque realises eq. (2) and how far the supporting contacts are from
    /// their limits (absent on a hold).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// The run token of the state this answers, when it had one (version 2): a sim takes
    /// only the torques that name its own run's token, so a refusal sent to another
    /// session on the same keys is never mistaken for its answer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub token: Option<u64>,
}

impl Message for Torque {
    const KIND: &'static str = "Torque";
    fn version(&self) -> u32 {
        self.version
    }
    fn set_version(&mut self, version: u32) {
        self.version = version;
        if version < 2 {
            self.token = None;
        }
    }
    fn newer_field(&self) -> Option<&'static str> {
        (self.version < 2 && self.token.is_some()).then_some("token")
    }
}

/// The answer to a [`RunRequest`](super::RunRequest).
///
/// ```json
/// {"version":2,"accepted":true,"run":3,"subscribed":true}
/// {"version":2,"accepted":false,"error":"robot 'talos' (nq 39) is not this service's 'coman23' (nq 30)","run":2,"subscribed":true}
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
    /// The run's token (a random number, new at each accepted run): the sim puts it in each
    /// [`State`](super::State) and in its configuration requests. It tells the run's sim from
    /// another session on the same keys; it is no authentication (the router's access
    /// control is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub token: Option<u64>,
}
message!(RunReply, "RunReply");
