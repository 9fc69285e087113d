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
/// {"version":2,"seq":1000,"t":1.0,"q":["… nq"],"tau":["… n"],"fallback":false,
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
    /// Whether the service did not serve this step (a gap over the sim's `max_age`, or a
    /// hold): `tau` is then the latest torque blending out into the sim's safe fallback (joint
    /// damping), or the fallback alone.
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
/// {"version":2,"scenario":"wall","robot":"coman23","nq":30,"nv":29,"control_hz":1000.0,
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
/// {"version":2,"t":1.0,"source":"sim","text":"set_force r_hand row 1 → 20 N over 1 s: accepted"}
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
