//! The Rerun bridge: pfc's traces turned into a Rerun recording, saved to an `.rrd` file or
//! streamed live to a viewer (`pfc record`, and `pfc demo --rrd/--viewer`).
//!
//! Rerun stays out of the control loop: the sim and the service publish JSON on Zenoh, and
//! the bridge subscribes to `<prefix>/scene`, `<prefix>/trace`, `<prefix>/diagnostics` and
//! `<prefix>/events` and logs what it gets. It lives in the client crate only (behind its
//! default `rerun` feature); the service and the sim do not depend on Rerun.
//!
//! # What a recording holds
//!
//! Timelines: `sim_time` (the messages' `t`, s) and `step` (their `seq`).
//!
//! | entity | archetype | from |
//! |---|---|---|
//! | `world` | view coordinates (z up) | — |
//! | `world/planes/<name>` | box (a slab whose top face is the plane), static | scene |
//! | `world/robot/<link>` | link pose (transform), every 1/`pose_hz` s of sim time | trace (diagnostics if no trace) |
//! | `world/robot/<link>/visual_<k>` | the URDF's shape (or the link's equivalent inertia box), static | the robot's URDF |
//! | `world/contacts/<sensor>` | contact point (green when touching) | trace |
//! | `world/contacts/<sensor>/measured` | measured force arrow (`force_scale` m/N) | trace |
//! | `world/contacts/<contact>/target` | target force arrow of the force-controlled rows | diagnostics |
//! | `world/com`, `world/com/target`, `world/com/ground` | COM, its target, its ground projection | diagnostics |
//! | `plots/force/<contact>/row<k>/target`, `…/measured` | scalars, N (force-controlled rows) | diagnostics |
//! | `plots/com/x`, `y`, `x_target`, `y_target` | scalars, m | diagnostics |
//! | `plots/task_error/<task>` | scalars (norm of the task's error) | diagnostics |
//! | `plots/torque` | scalars, one series per joint (named), N·m | trace (the applied torque; a run without traces has no torque plot) |
//! | `plots/timing/compute_us`, `plots/timing/latency_us` | scalars, µs | diagnostics, trace |
//! | `plots/clipped` | scalars | diagnostics |
//! | `events/run` | text log: the scene, scenario events, fallback changes | scene, events, trace |
//! | `events/contacts` | text log: contacts made/broken, row mode changes, sensors touching | diagnostics, trace |
//! | `events/warnings` | text log: malformed or undrawable messages | — |
//!
//! The recording carries a blueprint ([`blueprint::blueprint`]): the 3D view (and the event
//! log) beside the force and COM plots, with torques, task errors and timing in tabs.
//!
//! # Bad input
//!
//! A payload that does not decode (malformed, truncated, another protocol version), or a
//! message that cannot be drawn (a `q` of the wrong length, a time out of range), is counted
//! in [`RecordSummary`], reported on stderr and in `events/warnings`, and skipped; the
//! recording goes on.
//!
//! # Use from code (e.g. `pfc demo`)
//!
//! [`Bridge::start`] subscribes on an open Zenoh session (any session of the process: the
//! sim's own works), asks the sim for its scene, and records on a thread of its own until
//! [`Bridge::finish`], which processes every message received up to then, flushes the sink
//! and returns the [`RecordSummary`]:
//!
//! ```no_run
//! # async fn f(session: zenoh::Session) -> Result<(), pfc_cli::record::RecordError> {
//! use pfc_cli::record::{Bridge, RecordOptions, Sink};
//! let keys = pfc_proto::keys::Keys::for_robot("coman23").unwrap();
//! // Start it before the run so that nothing is missed (the scene is then taken from its
//! // put at the start of the run), or during it (the scene is queried).
//! let bridge = Bridge::start(&session, &keys, Sink::Rrd("wall.rrd".into()), RecordOptions::default()).await?;
//! // ... run the scenario ...
//! let summary = bridge.finish().await?;
//! eprintln!("recorded {} messages ({} malformed)", summary.messages(), summary.malformed);
//! # Ok(()) }
//! ```
//!
//! A synchronous caller takes a [`Recording`]: a bridge on a session and a runtime of its own,
//! connected to the service and listening for the sim (which must connect to
//! [`Recording::endpoint`], as Zenoh peers do not forward for one another):
//!
//! ```no_run
//! # fn f(service_endpoint: &str, mut link: pfc_sim::node::LinkConfig) -> Result<(), Box<dyn std::error::Error>> {
//! use pfc_cli::record::{RecordOptions, Recording, Sink};
//! let keys = pfc_proto::keys::Keys::for_robot("coman23")?;
//! let recording = Recording::start(&[service_endpoint], &keys, Sink::Rrd("wall.rrd".into()), RecordOptions::default())?;
//! link.zenoh.connect.push(recording.endpoint().to_string());
//! // ... ZenohLink::connect(link, ...), run_with(...), link.close() ...
//! let summary = recording.finish()?;
//! # Ok(()) }
//! ```
//!
//! [`Sink::Connect`] streams to a running viewer (`rerun`, default URL
//! [`DEFAULT_CONNECT_URL`]); [`Sink::Spawn`] starts one (the `rerun` binary on `PATH`, from
//! `pip install rerun-sdk==0.36.3`). Without Zenoh, a [`Recorder`] takes payloads or
//! decoded messages directly.

pub mod blueprint;
mod bridge;
mod certificate;
pub mod contacts;
mod recorder;
mod recording;
pub mod robot;

use std::path::PathBuf;
use std::time::Duration;

pub use self::bridge::{Bridge, BridgeProgress};
pub use self::recorder::{Kind, Recorder};
pub use self::recording::Recording;

/// The URL a live recording connects to by default (a viewer on this machine).
pub const DEFAULT_CONNECT_URL: &str = rerun::DEFAULT_CONNECT_URL;

/// Entity paths and timeline names of a recording.
pub mod paths {
    /// The 3D scene.
    pub const WORLD: &str = "world";
    /// The COM point.
    pub const WORLD_COM: &str = "world/com";
    /// The COM target point.
    pub const WORLD_COM_TARGET: &str = "world/com/target";
    /// The COM's ground projection.
    pub const WORLD_COM_GROUND: &str = "world/com/ground";
    /// Every plot.
    pub const PLOTS: &str = "plots";
    /// Force rows: `plots/force/<contact>/row<k>/{target,measured}`.
    pub const FORCE: &str = "plots/force";
    /// COM coordinates and targets.
    pub const COM: &str = "plots/com";
    /// Joint torques (one entity, one series per joint).
    pub const TORQUE: &str = "plots/torque";
    /// Task errors.
    pub const TASK_ERROR: &str = "plots/task_error";
    /// Compute time and latency.
    pub const TIMING: &str = "plots/timing";
    /// The supporting contacts' margins: `plots/margins/<contact>/{friction_n, cop_m, normal_n}`.
    pub const MARGINS: &str = "plots/margins";
    /// The QP's choice of the internal forces: `plots/qp/{violation_n, active}`.
    pub const QP: &str = "plots/qp";
    /// Every text log.
    pub const EVENTS: &str = "events";
    /// Scene and scenario events.
    pub const EVENTS_RUN: &str = "events/run";
    /// Contact changes.
    pub const EVENTS_CONTACTS: &str = "events/contacts";
    /// Problems with the input.
    pub const EVENTS_WARNINGS: &str = "events/warnings";
    /// The sim-time timeline (a duration, s).
    pub const SIM_TIME: &str = "sim_time";
    /// The step timeline (the messages' `seq`).
    pub const STEP: &str = "step";
}

/// Where a recording goes.
pub enum Sink {
    /// An `.rrd` file (created or truncated).
    Rrd(PathBuf),
    /// A running viewer, by URL (e.g. [`DEFAULT_CONNECT_URL`]).
    Connect(String),
    /// A viewer started for it (the `rerun` binary on `PATH`).
    Spawn,
    /// A stream opened by the caller (any sink of the rerun SDK, e.g. memory); the blueprint
    /// is sent on it.
    Stream(rerun::RecordingStream),
}

impl Sink {
    /// Opens the recording stream, with the blueprint of [`blueprint::blueprint`].
    pub fn open(self, application_id: &str) -> Result<rerun::RecordingStream, RecordError> {
        // An invalid id (empty, odd characters) falls back to Rerun's "unknown_app_id".
        let app = rerun::ApplicationId::new_or_unknown(application_id);
        let builder = || {
            rerun::RecordingStreamBuilder::new(app.clone()).with_blueprint(blueprint::blueprint())
        };
        Ok(match self {
            Sink::Rrd(path) => builder().save(&path).map_err(|e| RecordError::Sink {
                sink: format!("file {}", path.display()),
                why: e.to_string(),
            })?,
            Sink::Connect(url) => {
                builder()
                    .connect_grpc_opts(url.clone())
                    .map_err(|e| RecordError::Sink {
                        sink: format!("viewer at {url}"),
                        why: e.to_string(),
                    })?
            }
            Sink::Spawn => builder().spawn().map_err(|e| RecordError::Sink {
                sink: "a spawned viewer".into(),
                why: format!(
                    "{e} (the viewer is the `rerun` binary on PATH: pip install rerun-sdk==0.36.3)"
                ),
            })?,
            Sink::Stream(rec) => {
                blueprint::blueprint()
                    .send(&rec, rerun::blueprint::BlueprintActivation::default())
                    .map_err(|e| RecordError::Sink {
                        sink: "the given stream".into(),
                        why: e.to_string(),
                    })?;
                rec
            }
        })
    }
}

/// How to record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// The robot to draw (`coman23` or a URDF path); `None`: the one the scene names.
    pub robot: Option<String>,
    /// Robot poses per second of sim time (0: every message). Default 100.
    pub pose_hz: f64,
    /// Length of the force arrows, m per N. Default 0.004 (a 20 N hand force: 8 cm).
    pub force_scale: f64,
    /// How long [`Bridge::start`] waits for the sim's scene, when no robot is given, before
    /// recording without one (the robot is drawn once a scene arrives). Default 1 s.
    pub scene_timeout: Duration,
    /// Rerun's application id. Default `pfc`.
    pub application_id: String,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            robot: None,
            pose_hz: 100.0,
            force_scale: 0.004,
            scene_timeout: Duration::from_secs(1),
            application_id: "pfc".into(),
        }
    }
}

/// What a recording took in.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RecordSummary {
    /// Scenes recorded.
    pub scenes: u64,
    /// Traces recorded.
    pub traces: u64,
    /// Diagnostics recorded.
    pub diagnostics: u64,
    /// Events recorded.
    pub events: u64,
    /// Payloads that did not decode (skipped).
    pub malformed: u64,
    /// Messages (or parts: a plane, a pose) that could not be drawn (skipped).
    pub invalid: u64,
    /// Robot poses logged.
    pub poses: u64,
    /// Log calls Rerun refused.
    pub log_errors: u64,
    /// The latest sim time seen, s.
    pub last_t: Option<f64>,
    /// The first problem reported, in words.
    pub first_problem: Option<String>,
}

impl RecordSummary {
    /// Messages decoded and recorded (every kind).
    pub fn messages(&self) -> u64 {
        self.scenes + self.traces + self.diagnostics + self.events
    }
}

/// Why a recording could not start or finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The sink could not be opened.
    #[error("cannot record to {sink}: {why}")]
    Sink {
        /// Which sink.
        sink: String,
        /// Rerun's words.
        why: String,
    },
    /// The robot model (or its visuals) could not be loaded.
    #[error("robot '{robot}': {why}")]
    Robot {
        /// The robot asked for.
        robot: String,
        /// Why it failed.
        why: String,
    },
    /// Zenoh failed.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The recording thread failed.
    #[error("the recording thread: {0}")]
    Thread(String),
}
