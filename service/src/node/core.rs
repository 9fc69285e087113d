//! The node's logic without Zenoh: payload in, message out. The Zenoh wiring in
//! [`super`] calls these from its callbacks under one lock.

use std::collections::HashMap;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use nalgebra::DVector;
use pfc_dynamics::Model;
use pfc_proto::config::{ConfigChange, StackConfig};
use pfc_proto::messages::*;

use crate::contact::{Phase, RowMode};
use crate::task::TaskSpec;
use crate::{ControlError, Controller};

/// Largest configuration payload read, bytes (a whole stack is a few kB).
pub const MAX_CONFIG_BYTES: usize = 1 << 20;
/// Largest number of clients whose last request id is remembered.
const MAX_CLIENTS: usize = 4096;
/// Control steps kept for the timing statistics.
const TIMING_WINDOW: usize = 4096;

/// Limits and rates of a node.
#[derive(Clone, Debug, PartialEq)]
pub struct CoreSettings {
    /// A state older than this makes the status stale.
    pub stale_after: Duration,
    /// Publish diagnostics every this many successful steps (0: never).
    pub diagnostics_every: u64,
    /// Configuration requests accepted per second, sustained.
    pub config_rate: f64,
    /// Configuration requests accepted in a burst.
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
#[derive(Debug)]
pub enum StateOutcome {
    /// Nothing: the payload was not a state this node can answer (malformed, another
    /// version, a stale or repeated `seq`). Counted in the status.
    Ignored,
    /// A torque answering the state (τ*, or a hold), and diagnostics when due.
    Answer {
        /// The torque message.
        torque: Torque,
        /// Diagnostics of this step, when due.
        diagnostics: Option<Box<Diagnostics>>,
    },
}

/// A token bucket: `rate` per second, `burst` at once.
#[derive(Clone, Debug)]
struct RateLimiter {
    rate: f64,
    burst: f64,
    tokens: f64,
    last: Instant,
}

impl RateLimiter {
    fn new(rate: f64, burst: f64, now: Instant) -> Self {
        Self {
            rate,
            burst,
            tokens: burst,
            last: now,
        }
    }

    fn allow(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// A ring of the last step durations.
#[derive(Clone, Debug)]
struct TimingWindow {
    us: Vec<f64>,
    next: usize,
}

impl TimingWindow {
    fn new() -> Self {
        Self {
            us: Vec::with_capacity(TIMING_WINDOW),
            next: 0,
        }
    }

    fn push(&mut self, us: f64) {
        if self.us.len() < TIMING_WINDOW {
            self.us.push(us);
        } else {
            self.us[self.next] = us;
        }
        self.next = (self.next + 1) % TIMING_WINDOW;
    }

    fn summary(&self) -> Timing {
        if self.us.is_empty() {
            return Timing::default();
        }
        let mut s = self.us.clone();
        s.sort_by(f64::total_cmp);
        let at = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
        Timing {
            samples: s.len() as u64,
            p50_us: at(0.5),
            p99_us: at(0.99),
            max_us: s[s.len() - 1],
        }
    }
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
    limiter: RateLimiter,
    started: Instant,
    steps_ok: u64,
    /// Diagnostics every this many steps in the current run.
    diagnostics_every: u64,
    /// The wall clock when the state being stepped arrived, µs since the epoch.
    received_us: u64,
}

/// The wall clock, µs since the UNIX epoch (0 if the clock is before it).
pub fn wall_clock_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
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
            limiter: RateLimiter::new(settings.config_rate, settings.config_burst, now),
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

    // ----------------------------------------------------------------------------------------
    // State → torque.

    /// Handles one state payload: decodes and checks it, runs the control step, and returns
    /// the torque to publish (τ*, or a hold when the state is invalid or the step failed).
    pub fn on_state(&mut self, payload: &[u8], now: Instant) -> StateOutcome {
        self.counters.states += 1;
        self.received_us = wall_clock_us();
        let state = match decode::<State>(payload) {
            Ok(s) => s,
            Err(e) => {
                match e {
                    DecodeError::Version { .. } => self.rejected.state_version += 1,
                    _ => self.rejected.state_malformed += 1,
                }
                self.last_error = Some(format!("state ignored: {e}"));
                return StateOutcome::Ignored;
            }
        };
        if let Some(last) = self.last_seq {
            if state.seq <= last {
                self.rejected.state_stale_seq += 1;
                self.last_error = Some(format!(
                    "state ignored: seq {} is not above the last accepted seq {last} (stale or repeated)",
                    state.seq
                ));
                return StateOutcome::Ignored;
            }
        }
        self.last_seq = Some(state.seq);
        self.last_state_at = Some(now);

        if let Err(why) = self.check_state(&state) {
            self.rejected.state_invalid += 1;
            return self.hold(&state, format!("invalid state: {why}"));
        }
        self.last_t = state.t;
        self.q.copy_from_slice(&state.q);
        self.v.copy_from_slice(&state.v);

        if self.controller.is_none() {
            match Controller::new(
                self.model.clone(),
                &self.initial_stack,
                &self.q,
                &self.v,
                state.t,
            ) {
                Ok(c) => self.controller = Some(c),
                Err(e) => {
                    self.rejected.step_failed += 1;
                    return self.hold(
                        &state,
                        format!("the initial stack was refused at this state: {e}"),
                    );
                }
            }
        }
        let controller = self.controller.as_mut().expect("created above");
        let start = Instant::now();
        let result = controller.step(state.t, &self.q, &self.v, &state.wrenches);
        let us = start.elapsed().as_secs_f64() * 1e6;
        let out = match result {
            Ok(out) if out.tau.iter().all(|x| x.is_finite()) => out,
            Ok(_) => {
                self.rejected.step_failed += 1;
                return self.hold(&state, "control step failed: non-finite torque".into());
            }
            Err(e) => {
                self.rejected.step_failed += 1;
                return self.hold(&state, format!("control step failed: {e}"));
            }
        };
        self.timing.push(us);
        self.last_tau.clear();
        self.last_tau.extend(out.tau.iter());
        let clipped = out.clipped as u32;
        self.holding = false;
        self.counters.torques += 1;
        self.steps_ok += 1;
        let every = self.diagnostics_every;
        let diagnostics = (every > 0 && (self.steps_ok - 1).is_multiple_of(every))
            .then(|| Box::new(self.diagnostics(&state, us)));
        StateOutcome::Answer {
            torque: Torque {
                version: PROTOCOL_VERSION,
                seq: state.seq,
                t: state.t,
                tau: self.last_tau.clone(),
                status: TorqueStatus::Ok,
                reason: None,
                clipped,
                received_us: Some(self.received_us),
                stamp_us: Some(wall_clock_us()),
                certificate: self
                    .controller
                    .as_ref()
                    .map(|c| crate::certificate::view(&c.output().certificate, c.contacts())),
            },
            diagnostics,
        }
    }

    fn check_state(&self, s: &State) -> Result<(), String> {
        let m = &self.model;
        if !s.t.is_finite() {
            return Err("t is not finite".into());
        }
        if s.q.len() != m.nq {
            return Err(format!("q: expected {} values, got {}", m.nq, s.q.len()));
        }
        if s.v.len() != m.nv {
            return Err(format!("v: expected {} values, got {}", m.nv, s.v.len()));
        }
        if let Some(i) = s.q.iter().position(|x| !x.is_finite()) {
            return Err(format!("q[{i}] is not finite"));
        }
        if let Some(i) = s.v.iter().position(|x| !x.is_finite()) {
            return Err(format!("v[{i}] is not finite"));
        }
        if m.has_free_flyer() {
            let norm = s.q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(format!(
                    "the base quaternion q[3..7] has norm {norm}, not 1"
                ));
            }
        }
        for w in &s.wrenches {
            if !w.force.iter().chain(&w.moment).all(|x| x.is_finite()) {
                return Err(format!("the wrench of '{}' is not finite", w.name));
            }
        }
        if s.t < self.last_t && self.controller.is_some() {
            return Err(format!(
                "t = {} is before the last state's t = {}",
                s.t, self.last_t
            ));
        }
        Ok(())
    }

    /// A hold answering `state`: the last good torque (zeros before the first), flagged.
    fn hold(&mut self, state: &State, reason: String) -> StateOutcome {
        self.counters.holds += 1;
        self.holding = true;
        self.last_error = Some(format!("state seq {}: {reason}", state.seq));
        StateOutcome::Answer {
            torque: Torque {
                version: PROTOCOL_VERSION,
                seq: state.seq,
                t: if state.t.is_finite() {
                    state.t
                } else {
                    self.last_t
                },
                tau: self.last_tau.clone(),
                status: TorqueStatus::Hold,
                reason: Some(reason),
                clipped: 0,
                received_us: Some(self.received_us),
                stamp_us: Some(wall_clock_us()),
                certificate: None,
            },
            diagnostics: None,
        }
    }

    fn diagnostics(&self, state: &State, us: f64) -> Diagnostics {
        let c = self.controller.as_ref().expect("a step ran");
        let out = c.output();
        let rows = out
            .rows
            .iter()
            .map(|r| RowDiagnostics {
                contact: c.contacts()[r.contact].name.clone(),
                row: r.row,
                supporting: r.supporting,
                direction: r.direction,
                target: (!r.supporting).then_some(r.force),
                predicted: r.supporting.then_some(r.force),
                measured: r.measured,
                held: r.held,
            })
            .collect();
        let com = c.data().com;
        let com_target = c.tasks().iter().find_map(|t| match &t.spec {
            TaskSpec::Com { reference, .. } => Some(reference.sample(state.t).map(|s| s.x)),
            _ => None,
        });
        let tasks = c
            .tasks()
            .iter()
            .zip(out.task_errors.iter().zip(&out.task_ranks))
            .map(|(t, (e, r))| TaskDiagnostics {
                name: t.name.clone(),
                error: *e,
                rank: *r,
            })
            .collect();
        Diagnostics {
            version: PROTOCOL_VERSION,
            seq: state.seq,
            t: state.t,
            q: state.q.clone(),
            tau: self.last_tau.clone(),
            rows,
            com: [com.x, com.y, com.z],
            com_target,
            tasks,
            compute_us: us,
            clipped: out.clipped as u32,
            clipped_joints: out.clipped_joints.iter().map(|&k| k as u32).collect(),
            certificate: Some(crate::certificate::view(&out.certificate, c.contacts())),
        }
    }

    // ----------------------------------------------------------------------------------------
    // Runs.

    /// Handles a [`RunRequest`] payload: on success the controller is dropped and rebuilt
    /// from the request's stack, at the request's initial state if it has one, else at the
    /// next state (whatever its `seq`). `subscribed(every_step)` tells whether the torque
    /// publisher (and the diagnostics one, when `every_step`) sees a subscriber.
    pub fn on_run(&mut self, payload: &[u8], subscribed: impl Fn(bool) -> bool) -> RunReply {
        let mut reply = RunReply {
            version: PROTOCOL_VERSION,
            accepted: false,
            error: None,
            run: self.counters.runs,
            subscribed: false,
        };
        let refuse = |this: &mut Self, mut reply: RunReply, why: String| {
            this.rejected.run_refused += 1;
            this.last_error = Some(format!("run refused: {why}"));
            reply.error = Some(format!("{why}; the current run goes on"));
            reply
        };
        if payload.len() > MAX_CONFIG_BYTES {
            let why = format!("request of {} bytes is over the limit", payload.len());
            return refuse(self, reply, why);
        }
        let req = match decode::<RunRequest>(payload) {
            Ok(r) => r,
            Err(e) => return refuse(self, reply, e.to_string()),
        };
        let m = &self.model;
        if req.robot != self.robot || req.nq != m.nq || req.nv != m.nv {
            let why = format!(
                "robot '{}' (nq {}, nv {}) is not this service's '{}' (nq {}, nv {})",
                req.robot, req.nq, req.nv, self.robot, m.nq, m.nv
            );
            return refuse(self, reply, why);
        }
        if req.sim.is_empty() || req.sim.len() > 128 {
            return refuse(self, reply, "'sim' must be 1 to 128 characters".into());
        }
        let stack = req.stack.as_ref().unwrap_or(&self.initial_stack);
        if let Err(e) = check_stack(&self.model, stack) {
            return refuse(self, reply, format!("the stack is refused: {e}"));
        }
        let joints = self.model.nv.saturating_sub(6);
        if let Err(e) =
            crate::controller::check_limits_within(&stack.settings, &self.ceiling, joints)
        {
            return refuse(self, reply, format!("the stack is refused: {e}"));
        }
        let t0 = req.t.unwrap_or(0.0);
        let controller = match (&req.q, &req.v) {
            (Some(q), Some(v)) => {
                let initial = State {
                    version: PROTOCOL_VERSION,
                    seq: 0,
                    t: t0,
                    q: q.clone(),
                    v: v.clone(),
                    wrenches: Vec::new(),
                    stamp_us: None,
                };
                let saved = self.controller.take();
                let checked = self.check_state(&initial);
                self.controller = saved;
                if let Err(why) = checked {
                    return refuse(self, reply, format!("initial state: {why}"));
                }
                let (q, v) = (DVector::from_column_slice(q), DVector::from_column_slice(v));
                match Controller::new(self.model.clone(), stack, &q, &v, t0) {
                    Ok(c) => Some(c),
                    Err(e) => {
                        let why = format!("the stack is refused at the initial state: {e}");
                        return refuse(self, reply, why);
                    }
                }
            }
            (None, None) => None,
            _ => return refuse(self, reply, "give both 'q' and 'v', or neither".into()),
        };
        if let Some(stack) = req.stack {
            self.initial_stack = stack;
        }
        self.diagnostics_every = req
            .diagnostics_every
            .unwrap_or(self.settings.diagnostics_every);
        self.controller = controller;
        self.last_seq = None;
        self.last_t = t0;
        self.last_tau.iter_mut().for_each(|x| *x = 0.0);
        self.holding = false;
        self.steps_ok = 0;
        self.generation += 1;
        self.counters.runs += 1;
        reply.accepted = true;
        reply.run = self.counters.runs;
        reply.subscribed = subscribed(self.diagnostics_every == 1);
        reply
    }

    // ----------------------------------------------------------------------------------------
    // Configuration.

    /// Handles one configuration request payload; the reply says what was applied or why
    /// nothing was.
    pub fn on_config(&mut self, payload: &[u8], now: Instant) -> ConfigReply {
        self.counters.config_requests += 1;
        let mut reply = ConfigReply {
            version: PROTOCOL_VERSION,
            client: None,
            id: None,
            accepted: false,
            kind: None,
            failed_change: None,
            error: None,
            t: None,
            generation: self.generation,
        };
        if payload.len() > MAX_CONFIG_BYTES {
            self.rejected.config_malformed += 1;
            return self.refuse(
                reply,
                RejectKind::Malformed,
                format!(
                    "request of {} bytes is over the limit of {MAX_CONFIG_BYTES}",
                    payload.len()
                ),
            );
        }
        let req = match decode::<ConfigRequest>(payload) {
            Ok(r) => r,
            Err(e) => {
                let kind = match e {
                    DecodeError::Version { .. } => {
                        self.rejected.config_version += 1;
                        RejectKind::Version
                    }
                    _ => {
                        self.rejected.config_malformed += 1;
                        RejectKind::Malformed
                    }
                };
                return self.refuse(reply, kind, e.to_string());
            }
        };
        reply.client = Some(req.client.clone());
        reply.id = Some(req.id);
        if req.client.is_empty() || req.client.len() > 128 {
            self.rejected.config_malformed += 1;
            return self.refuse(
                reply,
                RejectKind::Malformed,
                "'client' must be 1 to 128 characters".into(),
            );
        }
        if !self.limiter.allow(now) {
            self.rejected.config_rate_limited += 1;
            return self.refuse(
                reply,
                RejectKind::RateLimited,
                format!(
                    "more than {} requests per second (burst {}): retry later with the same id",
                    self.settings.config_rate, self.settings.config_burst
                ),
            );
        }
        if let Some((last, _)) = self.clients.get(&req.client) {
            if req.id <= *last {
                let last = *last;
                self.rejected.config_out_of_order += 1;
                return self.refuse(
                    reply,
                    RejectKind::OutOfOrder,
                    format!(
                        "request id {} of client '{}' is not above its previous id {last} (out of order or repeated)",
                        req.id, req.client
                    ),
                );
            }
        }
        if self.controller.is_none() {
            self.rejected.config_no_state += 1;
            return self.refuse(
                reply,
                RejectKind::NoState,
                "no state received yet: the controller starts with the first state".into(),
            );
        }
        self.remember_client(&req.client, req.id, now);
        if req.changes.is_empty() {
            self.rejected.config_refused += 1;
            return self.refuse(
                reply,
                RejectKind::Refused,
                "the request has no changes".into(),
            );
        }
        let t = match req.t {
            Some(t) if !t.is_finite() || t < self.last_t => {
                self.rejected.config_refused += 1;
                return self.refuse(
                    reply,
                    RejectKind::Refused,
                    format!(
                        "t = {t} is before the last state's t = {} (or not finite)",
                        self.last_t
                    ),
                );
            }
            Some(t) => t,
            None => self.last_t,
        };
        reply.t = Some(t);
        let controller = self.controller.as_mut().expect("checked above");
        let backup = (req.changes.len() > 1).then(|| controller.clone());
        for (i, change) in req.changes.iter().enumerate() {
            if let Err(e) = controller.apply(change, t) {
                if let Some(b) = backup {
                    *controller = b;
                }
                self.rejected.config_refused += 1;
                reply.failed_change = Some(i);
                return self.refuse(
                    reply,
                    RejectKind::Refused,
                    format!("change {i} ({}) refused: {e}", op_name(change)),
                );
            }
        }
        self.generation += 1;
        self.counters.config_accepted += 1;
        reply.accepted = true;
        reply.generation = self.generation;
        reply
    }

    fn refuse(&mut self, mut reply: ConfigReply, kind: RejectKind, why: String) -> ConfigReply {
        let error = format!("{why}; the previous configuration is kept");
        self.last_error = Some(format!("config request refused: {error}"));
        reply.accepted = false;
        reply.kind = Some(kind);
        reply.error = Some(error);
        reply.generation = self.generation;
        reply
    }

    fn remember_client(&mut self, client: &str, id: u64, now: Instant) {
        if !self.clients.contains_key(client) && self.clients.len() >= MAX_CLIENTS {
            if let Some(oldest) = self
                .clients
                .iter()
                .min_by_key(|(_, (_, at))| *at)
                .map(|(k, _)| k.clone())
            {
                self.clients.remove(&oldest);
            }
        }
        self.clients.insert(client.to_string(), (id, now));
    }

    // ----------------------------------------------------------------------------------------
    // Status.

    /// The status now.
    pub fn status(&mut self, now: Instant) -> StatusReply {
        self.counters.status_requests += 1;
        let stale = self.is_stale(now);
        let health = if self.controller.is_none() && !self.holding {
            Health::WaitingForState
        } else if stale {
            Health::Stale
        } else if self.holding {
            Health::Holding
        } else {
            Health::Ok
        };
        StatusReply {
            version: PROTOCOL_VERSION,
            robot: self.robot.clone(),
            prefix: self.prefix.clone(),
            health,
            stale,
            stale_after_ms: self.settings.stale_after.as_millis() as u64,
            last_state: self
                .last_seq
                .zip(self.last_state_at)
                .map(|(seq, at)| LastState {
                    seq,
                    t: self.last_t,
                    age_ms: now.saturating_duration_since(at).as_secs_f64() * 1e3,
                }),
            config: self
                .controller
                .as_ref()
                .map(|c| config_view(c, self.last_t)),
            generation: self.generation,
            counters: self.counters.clone(),
            rejected: self.rejected.clone(),
            timing: self.timing.summary(),
            last_error: self.last_error.clone(),
            uptime_s: now.saturating_duration_since(self.started).as_secs_f64(),
        }
    }
}

/// The `op` of a change, as its JSON names it.
pub fn op_name(c: &ConfigChange) -> &'static str {
    match c {
        ConfigChange::SetForce { .. } => "set_force",
        ConfigChange::SupportRow { .. } => "support_row",
        ConfigChange::SetCom { .. } => "set_com",
        ConfigChange::SetFrame { .. } => "set_frame",
        ConfigChange::SetPosture { .. } => "set_posture",
        ConfigChange::SetGains { .. } => "set_gains",
        ConfigChange::AddContact { .. } => "add_contact",
        ConfigChange::RemoveContact { .. } => "remove_contact",
        ConfigChange::RemoveTask { .. } => "remove_task",
        ConfigChange::AddTask { .. } => "add_task",
        ConfigChange::SetStack { .. } => "set_stack",
    }
}

/// The controller's configuration at time `t`, as status reports it.
pub fn config_view(c: &Controller, t: f64) -> ConfigView {
    let model = c.model();
    let contacts = c
        .contacts()
        .iter()
        .map(|k| ContactView {
            name: k.name.clone(),
            frame: model.frames[k.point.frame].name.clone(),
            kind: k.kind,
            phase: match k.phase {
                Phase::Active => PhaseView::Active,
                Phase::Breaking { .. } => PhaseView::Breaking,
                Phase::Making { .. } => PhaseView::Making,
            },
            rows: k.rows[..k.nrows()]
                .iter()
                .enumerate()
                .map(|(row, m)| match m {
                    RowMode::Supporting => RowView {
                        row,
                        mode: RowModeView::Supporting,
                        target: None,
                        goal: None,
                    },
                    RowMode::Force(r) => RowView {
                        row,
                        mode: RowModeView::Force,
                        target: Some(r.sample(t).x),
                        goal: Some(r.to),
                    },
                    RowMode::Handover { force, .. } => RowView {
                        row,
                        mode: RowModeView::Handover,
                        target: Some(*force),
                        goal: None,
                    },
                })
                .collect(),
        })
        .collect();
    let tasks = c
        .tasks()
        .iter()
        .map(|k| {
            let (kind, target) = match &k.spec {
                TaskSpec::Com { reference, .. } => ("com", Some(reference.target())),
                TaskSpec::Frame { position, .. } => ("frame", Some(position.target())),
                TaskSpec::Posture { .. } => ("posture", None),
            };
            TaskView {
                name: k.name.clone(),
                kind: kind.into(),
                kp: k.kp.sample(t).x,
                kd: k.kd.sample(t).x,
                target,
            }
        })
        .collect();
    ConfigView {
        contacts,
        pending_contacts: c.pending_contacts().map(String::from).collect(),
        tasks,
        settings: c.settings().clone(),
    }
}

/// Refuses a stack that can never work with this model (unknown frames or tasks, bad
/// settings), by building a controller at the model's neutral configuration. A stack refused
/// only because the base cannot be held at that pose is let through: the real first state
/// decides.
pub fn check_stack(model: &Model, stack: &StackConfig) -> Result<(), ControlError> {
    let mut q = model.neutral();
    if model.has_free_flyer() {
        q[2] = 1.0;
    }
    let v = DVector::zeros(model.nv);
    match Controller::new(model.clone(), stack, &q, &v, 0.0) {
        Ok(_) => Ok(()),
        Err(ControlError::CannotHoldBase { .. }) | Err(ControlError::Numerical(_)) => Ok(()),
        Err(e) => Err(e),
    }
}
