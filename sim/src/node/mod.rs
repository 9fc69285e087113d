//! The simulator's Zenoh node: a [`ControlLink`](crate::runner::ControlLink) that closes the
//! loop with a `pfc-service` over Zenoh, so [`run_with`](crate::runner::run_with) runs a
//! scenario against a remote controller exactly as it runs one in process.
//!
//! What it does on the keys of [`pfc_proto::keys`]:
//! - waits for the service's liveliness token `<prefix>/alive/service`, then starts a run on
//!   `<prefix>/run` ([`RunRequest`](pfc_proto::messages::RunRequest)): the scenario's stack,
//!   its initial state, diagnostics at every step; it repeats the request until the service
//!   sees its subscribers;
//! - each control step publishes a [`State`](pfc_proto::messages::State) on `<prefix>/state`
//!   and takes the [`Torque`](pfc_proto::messages::Torque) answering its `seq` on
//!   `<prefix>/torque`, and the step's [`Diagnostics`](pfc_proto::messages::Diagnostics)
//!   for the run's metrics;
//! - applies the scenario's events as [`ConfigRequest`](pfc_proto::messages::ConfigRequest)s
//!   at their sim time (`t`), and reports each on `<prefix>/events`;
//! - publishes a [`Trace`](pfc_proto::messages::Trace) of each step on `<prefix>/trace` and
//!   the [`Scene`](pfc_proto::messages::Scene) on `<prefix>/scene` (put once, and served);
//! - holds the liveliness token `<prefix>/alive/sim`.
//!
//! Two modes ([`Pacing`]):
//! - **lock-step**: each step waits for the torque answering its state. The run is the
//!   in-process run, bit for bit, whatever the load (JSON carries every f64 exactly).
//! - **real-time**: steps start on the wall clock, one control period apart. A torque that
//!   does not answer the state by the step's deadline is replaced by the latest valid one if
//!   it answers a state at most [`RealTime::max_age`] periods old (20: a gap of 20 ms at
//!   1 kHz, long enough to mean the service is gone). Beyond that, or on a hold, the sim
//!   blends the latest torque out into its **safe fallback, joint damping**
//!   `τ = −D_j·q̇_j` ([`RealTime::damping`], capped per joint by
//!   [`fallback_damping`](crate::fallback::fallback_damping)) over
//!   [`RealTime::blend_steps`], and when torques come again blends them back in over as
//!   many, so that no late torque makes the torque jump; every case is counted
//!   ([`LinkSummary`](crate::runner::LinkSummary)). When the service's
//!   liveliness token reappears (the service restarted), the sim starts a new run from its
//!   current state and replays the scenario changes applied so far.
//!
//! The link uses Zenoh's blocking API: run it on a plain thread, not inside a tokio task.
//!
//! Its parts, one file each: `session` (what it declares, the channels its callbacks fill),
//! `run` (the run protocol: start, resume, the scenario's changes), `pacing` (lock-step and
//! real time) with the `fallback` and its blend, and `books` (counters and latencies).

mod books;
mod fallback;
mod link;
mod pacing;
mod run;
mod session;

use std::time::Duration;

/// Lock-step or real time (outside the `node` feature: the runner's summary names it).
pub use crate::pacing::{Pacing, RealTime};
pub use books::RunProgress;
pub use link::ZenohLink;
/// The Zenoh configuration layers (one set of rules for every participant: [`pfc_net`]).
pub use pfc_net::{DefaultEndpoint, Mode, ZenohArgs, ZenohCli};
use pfc_proto::keys::Keys;
pub use run::RATE_LIMIT_RETRY;

/// Everything the link needs.
#[derive(Clone, Debug)]
pub struct LinkConfig {
    /// The service's keys.
    pub keys: Keys,
    /// Zenoh configuration layers.
    pub zenoh: ZenohArgs,
    /// Lock-step or real-time.
    pub pacing: Pacing,
    /// The sim's name in its run and configuration requests.
    pub name: String,
    /// How long to wait for the service to appear and accept the run.
    pub connect_timeout: Duration,
    /// Lock-step: how long to wait for a torque (then the step fails and is counted).
    pub step_timeout: Duration,
    /// How long to wait for a configuration reply.
    pub request_timeout: Duration,
    /// Publish a trace every this many steps (0: never).
    pub trace_every: usize,
}

impl LinkConfig {
    /// Lock-step under `keys` with the given Zenoh layers and default timeouts. A lost
    /// connection is retried every 50 ms at first (at most every 500 ms) rather than zenoh's
    /// 1 s (4 s), so a real-time run resumes soon after a restarted service; `--cfg`
    /// overrides in `zenoh` still win, being applied after these.
    pub fn new(keys: Keys, mut zenoh: ZenohArgs) -> Self {
        let retry = "connect/retry:{period_init_ms:50,period_max_ms:500,period_increase_factor:2}";
        zenoh.cfg.insert(0, retry.to_string());
        Self {
            keys,
            zenoh,
            pacing: Pacing::LockStep,
            name: format!("pfc-sim-{}", std::process::id()),
            connect_timeout: Duration::from_secs(10),
            step_timeout: Duration::from_secs(5),
            request_timeout: Duration::from_secs(3),
            trace_every: 1,
        }
    }
}

/// Why the link could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConnectError {
    /// A Zenoh configuration layer was refused.
    #[error(transparent)]
    Config(#[from] pfc_net::ZenohConfigError),
    /// Zenoh failed.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// No service answered in time.
    #[error("no service on {prefix} within {secs:.1} s ({what})")]
    NoService {
        /// The prefix.
        prefix: String,
        /// The timeout.
        secs: f64,
        /// What was missing.
        what: &'static str,
    },
    /// The service refused the run.
    #[error("the service refused the run: {0}")]
    Refused(String),
}
