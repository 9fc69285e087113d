//! The node's logic without Zenoh: payload in, message out. The Zenoh wiring in
//! [`super`] calls these from its callbacks under one lock.
//!
//! - this file: the [`Core`] type, its settings and books;
//! - `state`: a state payload in, a torque (τ* or a hold) and diagnostics out;
//! - `run`: a sim's run request (a new controller, the books reset);
//! - `config`: configuration requests (rate limits, client ids, one transaction);
//! - `limits`: the rate limits of configuration requests (per client, shared, the run's sim);
//! - `status`: the status reply;
//! - `books`: the token bucket and the timing statistics.
//!
//! The node checks what is its own (the `seq`, the time, the sizes of its buffers); the
//! controller checks the rest of a state, and its [`ControlError`](crate::ControlError) is
//! reported as it is.

mod books;
mod config;
mod limits;
mod run;
mod state;
mod status;

use std::collections::HashMap;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_dynamics::Model;
use pfc_proto::config::StackConfig;
use pfc_proto::messages::*;

use self::books::TimingWindow;
pub use self::config::op_name;
use self::limits::ConfigLimits;
pub use crate::controller::validate::check_stack;
use crate::Controller;

/// A state that is not stepped because of its version or its session is answered with a
/// hold saying why, at most once in this interval, so that a peer learns what to change
/// within a second of its first state and a flood of such states is not echoed.
pub const REFUSAL_EVERY: Duration = Duration::from_millis(100);

/// Largest configuration payload read, bytes (a whole stack is a few kB).
pub const MAX_CONFIG_BYTES: usize = 1 << 20;

/// Limits and rates of a node.
#[derive(Clone, Debug, PartialEq)]
pub struct CoreSettings {
    /// A state older than this makes the status stale.
    pub stale_after: Duration,
    /// Publish diagnostics every this many successful steps (0: never).
    pub diagnostics_every: u64,
    /// Configuration requests accepted per second, sustained, per client (the run's sim has
    /// its own reserve of as many; all other clients together get 4 times as many: see
    /// `core/limits.rs`).
    pub config_rate: f64,
    /// Configuration requests accepted in a burst, per client (likewise).
    pub config_burst: f64,
}

impl Default for CoreSettings {
    fn default() -> Self {
        Self {
            stale_after: Duration::from_millis(100),
            diagnostics_every: 10,
            config_rate: 1000.0,
            config_burst: 200.0,
        }
    }
}

/// What to publish in answer to a state payload.
// Returned by value once per state and matched at once: boxing the torque would only add an
// allocation per step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum StateOutcome {
    /// Nothing: the payload was not a state this node can answer (malformed, a stale or
    /// repeated `seq`, or a refusal already sent less than [`REFUSAL_EVERY`] ago). Counted in
    /// the status.
    Ignored,
    /// A torque answering the state (τ*, or a hold), and diagnostics when due.
    Answer {
        /// The torque message.
        torque: Torque,
        /// Diagnostics of this step, when due.
        diagnostics: Option<Box<Diagnostics>>,
    },
}

/// The node's state: the controller (once the first valid state arrived) and its books.
pub struct Core {
    model: Model,
    robot: String,
    prefix: String,
    initial_stack: StackConfig,
    /// The initial stack's limits: no run request may loosen them.
    ceiling: pfc_proto::config::ControllerSettings,
    settings: CoreSettings,
    controller: Option<Controller>,
    q: DVector<f64>,
    v: DVector<f64>,
    last_seq: Option<u64>,
    last_t: f64,
    last_state_at: Option<Instant>,
    last_tau: Vec<f64>,
    holding: bool,
    generation: u64,
    counters: Counters,
    rejected: Rejections,
    timing: TimingWindow,
    last_error: Option<String>,
    clients: HashMap<String, (u64, Instant)>,
    limits: ConfigLimits,
    /// The current run's token, once a run request started one: states without it are
    /// foreign, and configuration requests with it are the run's sim's.
    run_token: Option<u64>,
    /// The protocol version of the current run's request (answers and diagnostics are written
    /// in it), or of the last accepted state when no run request came.
    run_version: u32,
    /// Whether the run's sim has sent the run's token in a state: until then a version 1
    /// run takes version 1 states without it (a sim written before the token).
    run_token_seen: bool,
    /// When a state that is not stepped (another version, another session) was last
    /// answered with a refusal: at most one every [`REFUSAL_EVERY`].
    last_refusal: Option<Instant>,
    /// The last request id of the run's sim in the current run.
    run_last_id: Option<u64>,
    started: Instant,
    steps_ok: u64,
    /// Diagnostics every this many steps in the current run.
    diagnostics_every: u64,
    /// The wall clock when the state being stepped arrived, µs since the epoch.
    received_us: u64,
}

impl Core {
    /// A node for `model` that will start the controller with `stack` at the first valid state.
    pub fn new(
        model: Model,
        robot: String,
        prefix: String,
        stack: StackConfig,
        settings: CoreSettings,
        now: Instant,
    ) -> Self {
        let n = model.nv.saturating_sub(6);
        Self {
            q: DVector::zeros(model.nq),
            v: DVector::zeros(model.nv),
            last_tau: vec![0.0; n],
            model,
            robot,
            prefix,
            ceiling: stack.settings.clone(),
            initial_stack: stack,
            limits: ConfigLimits::new(settings.config_rate, settings.config_burst, now),
            run_token: None,
            run_version: PROTOCOL_VERSION,
            run_token_seen: false,
            last_refusal: None,
            run_last_id: None,
            diagnostics_every: settings.diagnostics_every,
            received_us: 0,
            settings,
            controller: None,
            last_seq: None,
            last_t: 0.0,
            last_state_at: None,
            holding: false,
            generation: 0,
            counters: Counters::default(),
            rejected: Rejections::default(),
            timing: TimingWindow::new(),
            last_error: None,
            clients: HashMap::new(),
            started: now,
            steps_ok: 0,
        }
    }

    /// The controller, once it exists.
    pub fn controller(&self) -> Option<&Controller> {
        self.controller.as_ref()
    }

    /// Counts a diagnostics message published (`true`) or dropped (`false`).
    pub fn count_diagnostics(&mut self, published: bool) {
        if published {
            self.counters.diagnostics += 1;
        } else {
            self.counters.diagnostics_dropped += 1;
        }
    }

    /// Whether no state came for longer than the stale threshold (after a first one).
    pub fn is_stale(&self, now: Instant) -> bool {
        self.last_state_at
            .is_some_and(|at| now.saturating_duration_since(at) > self.settings.stale_after)
    }
}
