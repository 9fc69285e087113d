//! [`ZenohLink`]: the control link over Zenoh (see the [module docs](super)).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::messages::*;
use pfc_proto::ContactWrench;
use pfc_service::node::core::wall_clock_us;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use super::{LinkConfig, LinkError, Pacing};
use crate::runner::{self, percentiles, ControlLink, LinkSummary, RowReport, StepReport};
use crate::scenario::Scenario;
use crate::Simulator;

/// Messages queued between a subscriber's callback and the sim's thread.
const QUEUE: usize = 1024;

/// How far a run is, shared with whoever shows it (steps done of the total).
#[derive(Clone, Debug, Default)]
pub struct Progress(Arc<(AtomicU64, AtomicU64)>);

impl Progress {
    /// Control steps done.
    pub fn done(&self) -> u64 {
        self.0 .0.load(Ordering::Relaxed)
    }

    /// Control steps in the run (0 until the first step).
    pub fn total(&self) -> u64 {
        self.0 .1.load(Ordering::Relaxed)
    }

    fn set(&self, done: usize, total: usize) {
        self.0 .0.store(done as u64, Ordering::Relaxed);
        self.0 .1.store(total as u64, Ordering::Relaxed);
    }
}

/// A torque as it arrived: the message, when, and the wall clock then (µs).
struct Arrived {
    torque: Torque,
    at: Instant,
    wall_us: u64,
}

#[derive(Default)]
struct Books {
    summary: LinkSummary,
    round_trip: Vec<f64>,
    up: Vec<f64>,
    down: Vec<f64>,
    first_step: Option<Instant>,
    last_step: Option<Instant>,
}

/// A [`ControlLink`] to a `pfc-service` over Zenoh.
pub struct ZenohLink {
    cfg: LinkConfig,
    session: zenoh::Session,
    state_pub: Publisher<'static>,
    trace_pub: Publisher<'static>,
    events_pub: Publisher<'static>,
    torques: Receiver<Arrived>,
    diagnostics: Receiver<Diagnostics>,
    _token: zenoh::liveliness::LivelinessToken,
    state: State,
    buf: Vec<u8>,
    seq: u64,
    next_id: u64,
    period: f64,
    com_task: Option<String>,
    report: StepReport,
    latest: Option<Torque>,
    last_round_trip: Option<f64>,
    last_fallback: bool,
    trace: Trace,
    progress: Progress,
    books: Books,
    robot: String,
    stack: pfc_proto::config::StackConfig,
    /// The scenario changes accepted so far (replayed on a resumed run).
    applied: Vec<ConfigChange>,
    /// Bumped by each new service liveliness token.
    service_epoch: Arc<AtomicU64>,
    /// The epoch our current run was started in.
    run_epoch: u64,
    /// Real-time: the step of the blend from the fallback to the service's torque.
    blend: Option<usize>,
    /// The fallback's damping of each joint, N·m·s/rad, and its torque bound, N·m (see
    /// [`fallback_damping`]).
    damping: Vec<(f64, f64)>,
}

/// The fallback's damping of each joint, `D_j = min(D, 1 / (4T·(M⁻¹)_jj))` at `q₀`, and
/// its torque bound (the joint's effort limit, infinite without one).
///
/// A damping torque computed at a control step and held for the period `T` is explicit: a
/// joint whose effective inertia is `1/(M⁻¹)_jj` (the inertia it sees with the rest of the
/// robot free, much smaller than `M_jj` for wrists and ankles) is stable only for
/// `D·T·(M⁻¹)_jj < 2`; a uniform `D` that damps the legs makes the light joints diverge.
pub fn fallback_damping(
    model: &pfc_dynamics::Model,
    q0: &DVector<f64>,
    damping: f64,
    period: f64,
) -> Vec<(f64, f64)> {
    let mut data = pfc_dynamics::Data::new(model);
    let m = pfc_dynamics::crba(model, &mut data, q0).clone();
    let m_inv = m
        .cholesky()
        .map(|c| c.inverse())
        .expect("the mass matrix is positive definite");
    let n = model.nv - 6;
    model.joints[model.joints.len() - n..]
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let inv = m_inv[(6 + k, 6 + k)];
            (damping.min(1.0 / (4.0 * period * inv)), j.limits.effort)
        })
        .collect()
}

fn zerr(what: &'static str) -> impl Fn(zenoh::Error) -> LinkError {
    move |e| LinkError::Zenoh(format!("{what}: {e}"))
}

impl ZenohLink {
    /// Opens the session, waits for the service and starts a run of `scenario` from the
    /// sim's initial state `(q0, v0)` at t = 0.
    pub fn connect(
        cfg: LinkConfig,
        scenario: &Scenario,
        sim: &Simulator,
        q0: &DVector<f64>,
        v0: &DVector<f64>,
    ) -> Result<Self, LinkError> {
        let session = zenoh::open(cfg.zenoh.build()?)
            .wait()
            .map_err(zerr("opening the session"))?;
        let keys = cfg.keys.clone();

        let (torque_tx, torques) = sync_channel::<Arrived>(QUEUE);
        session
            .declare_subscriber(keys.torque())
            .callback(move |sample| {
                let (at, wall_us) = (Instant::now(), wall_clock_us());
                // A malformed torque is no answer: the step times out or falls back.
                if let Ok(torque) = decode::<Torque>(&sample.payload().to_bytes()) {
                    let _ = torque_tx.try_send(Arrived {
                        torque,
                        at,
                        wall_us,
                    });
                }
            })
            .background()
            .wait()
            .map_err(zerr("subscribing to the torque"))?;
        let (diag_tx, diagnostics) = sync_channel::<Diagnostics>(QUEUE);
        session
            .declare_subscriber(keys.diagnostics())
            .callback(move |sample| {
                if let Ok(d) = decode::<Diagnostics>(&sample.payload().to_bytes()) {
                    let _ = diag_tx.try_send(d);
                }
            })
            .background()
            .wait()
            .map_err(zerr("subscribing to the diagnostics"))?;
        let state_pub = session
            .declare_publisher(keys.state())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .wait()
            .map_err(zerr("declaring the state publisher"))?;
        let trace_pub = session
            .declare_publisher(keys.trace())
            // Lock-step waits anyway: lose no trace. Real time never waits for a watcher.
            .congestion_control(match cfg.pacing {
                Pacing::LockStep => CongestionControl::Block,
                Pacing::RealTime(_) => CongestionControl::Drop,
            })
            .priority(Priority::DataLow)
            .wait()
            .map_err(zerr("declaring the trace publisher"))?;
        let events_pub = session
            .declare_publisher(keys.events())
            .wait()
            .map_err(zerr("declaring the events publisher"))?;

        let scene = encode(&crate::trace::scene(
            scenario,
            sim,
            cfg.pacing == Pacing::LockStep,
        ));
        {
            let (key, scene) = (keys.scene(), scene.clone());
            session
                .declare_queryable(keys.scene())
                .callback(move |query| {
                    let _ = query.reply(key.as_str(), scene.clone()).wait();
                })
                .background()
                .wait()
                .map_err(zerr("declaring the scene queryable"))?;
        }
        // A service token that appears after we started is a service (re)started.
        let service_epoch = Arc::new(AtomicU64::new(0));
        {
            let epoch = service_epoch.clone();
            session
                .liveliness()
                .declare_subscriber(keys.alive_service())
                .callback(move |sample| {
                    if sample.kind() == zenoh::sample::SampleKind::Put {
                        epoch.fetch_add(1, Ordering::Relaxed);
                    }
                })
                .background()
                .wait()
                .map_err(zerr("subscribing to the service's liveliness"))?;
        }
        let token = session
            .liveliness()
            .declare_token(keys.alive_sim())
            .wait()
            .map_err(zerr("declaring the liveliness token"))?;

        let com_task = scenario.com_task().map(str::to_owned);
        let n = sim.model().nv - 6;
        let cfg_pacing = cfg.pacing;
        let mut link = Self {
            state: State {
                version: PROTOCOL_VERSION,
                seq: 0,
                t: 0.0,
                q: Vec::with_capacity(sim.model().nq),
                v: Vec::with_capacity(sim.model().nv),
                wrenches: Vec::new(),
                stamp_us: None,
            },
            trace: crate::trace::new_trace(sim),
            report: StepReport {
                tau: vec![0.0; n],
                ..StepReport::default()
            },
            books: Books {
                summary: LinkSummary {
                    mode: match cfg.pacing {
                        Pacing::LockStep => "lock_step",
                        Pacing::RealTime(_) => "real_time",
                    }
                    .into(),
                    ..LinkSummary::default()
                },
                ..Books::default()
            },
            period: 1.0 / scenario.control_hz,
            cfg,
            session,
            state_pub,
            trace_pub,
            events_pub,
            torques,
            diagnostics,
            _token: token,
            buf: Vec::with_capacity(4096),
            seq: 0,
            next_id: 1,
            com_task,
            latest: None,
            last_round_trip: None,
            last_fallback: false,
            progress: Progress::default(),
            robot: sim.model().name.clone(),
            stack: scenario.stack.clone(),
            applied: Vec::new(),
            service_epoch,
            run_epoch: 0,
            blend: None,
            damping: match cfg_pacing {
                Pacing::RealTime(rt) => {
                    fallback_damping(sim.model(), q0, rt.damping, 1.0 / scenario.control_hz)
                }
                Pacing::LockStep => Vec::new(),
            },
        };
        link.wait_for_service()?;
        link.start_run(q0, v0)?;
        link.run_epoch = link.service_epoch.load(Ordering::Relaxed);
        let _ = link.session.put(link.cfg.keys.scene(), scene).wait();
        Ok(link)
    }

    /// The run's progress, to show while it runs.
    pub fn progress(&self) -> Progress {
        self.progress.clone()
    }

    /// Whether the last step applied the safe fallback.
    pub fn last_step_fell_back(&self) -> bool {
        self.last_fallback
    }

    /// Closes the session.
    pub fn close(self) {
        let _ = self.session.close().wait();
    }

    fn wait_for_service(&self) -> Result<(), LinkError> {
        let start = Instant::now();
        let key = self.cfg.keys.alive_service();
        while start.elapsed() < self.cfg.connect_timeout {
            let replies = self
                .session
                .liveliness()
                .get(&key)
                .timeout(Duration::from_millis(250))
                .wait()
                .map_err(zerr("querying liveliness"))?;
            if replies.recv().is_ok_and(|r| r.result().is_ok()) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Err(self.no_service("no liveliness token <prefix>/alive/service"))
    }

    fn no_service(&self, what: &'static str) -> LinkError {
        LinkError::NoService {
            prefix: self.cfg.keys.prefix().to_string(),
            secs: self.cfg.connect_timeout.as_secs_f64(),
            what,
        }
    }

    /// Starts the run, repeating the request until the service sees our subscribers and we
    /// see its state subscriber.
    fn start_run(&mut self, q0: &DVector<f64>, v0: &DVector<f64>) -> Result<(), LinkError> {
        let start = Instant::now();
        while start.elapsed() < self.cfg.connect_timeout {
            if self.try_run(0.0, q0, v0, self.cfg.request_timeout)? {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(self.no_service("the run was not accepted with our subscribers seen"))
    }

    /// One run request from the state `(t, q, v)` with the scenario's stack: `Ok(true)` when
    /// accepted with the subscribers seen both ways, `Ok(false)` when not yet (no reply, or
    /// not subscribed yet), an error when refused.
    fn try_run(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        timeout: Duration,
    ) -> Result<bool, LinkError> {
        let request = encode(&RunRequest {
            version: PROTOCOL_VERSION,
            sim: self.cfg.name.clone(),
            robot: self.robot.clone(),
            nq: q.len(),
            nv: v.len(),
            stack: Some(self.stack.clone()),
            diagnostics_every: Some(1),
            t: Some(t),
            q: Some(q.as_slice().to_vec()),
            v: Some(v.as_slice().to_vec()),
        });
        let replies = self
            .session
            .get(self.cfg.keys.run())
            .payload(request)
            .timeout(timeout)
            .wait()
            .map_err(zerr("querying the run"))?;
        let Ok(reply) = replies.recv() else {
            return Ok(false);
        };
        let sample = reply.result().map_err(|e| {
            LinkError::Refused(String::from_utf8_lossy(&e.payload().to_bytes()).into())
        })?;
        let r = decode::<RunReply>(&sample.payload().to_bytes())
            .map_err(|e| LinkError::Refused(e.to_string()))?;
        if !r.accepted {
            return Err(LinkError::Refused(r.error.unwrap_or_default()));
        }
        let seen = self
            .state_pub
            .matching_status()
            .wait()
            .is_ok_and(|m| m.matching());
        Ok(r.subscribed && seen)
    }

    /// Real-time: a service that (re)appeared gets a new run from this state, and the
    /// scenario changes applied so far, in order, at `t`.
    fn resume(&mut self, t: f64, q: &DVector<f64>, v: &DVector<f64>) {
        let epoch = self.service_epoch.load(Ordering::Relaxed);
        if epoch == self.run_epoch {
            return;
        }
        let timeout = Duration::from_secs_f64(self.period * 20.0);
        match self.try_run(t, q, v, timeout) {
            Ok(true) => {
                self.run_epoch = epoch;
                self.books.summary.resumes += 1;
                for change in std::mem::take(&mut self.applied) {
                    // `apply` records it again when accepted.
                    let _ = self.apply(&change, t);
                }
                self.event(
                    t,
                    "the service is back: new run from the current state".into(),
                );
            }
            Ok(false) => {} // Not ready yet: try again at the next step.
            Err(e) => {
                self.run_epoch = epoch;
                self.event(t, format!("the service is back but refused the run: {e}"));
            }
        }
    }

    fn publish_state(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<Instant, runner::LinkError> {
        let s = &mut self.state;
        s.seq = self.seq;
        s.t = t;
        s.q.clear();
        s.q.extend_from_slice(q.as_slice());
        s.v.clear();
        s.v.extend_from_slice(v.as_slice());
        s.wrenches.resize_with(wrenches.len(), || ContactWrench {
            name: String::new(),
            force: [0.0; 3],
            moment: [0.0; 3],
        });
        for (dst, src) in s.wrenches.iter_mut().zip(wrenches) {
            if dst.name != src.name {
                dst.name.clone_from(&src.name);
            }
            dst.force = src.force;
            dst.moment = src.moment;
        }
        s.stamp_us = Some(wall_clock_us());
        encode_into(&*s, &mut self.buf);
        let sent = Instant::now();
        self.state_pub
            .put(self.buf.as_slice())
            .wait()
            .map_err(|e| {
                runner::LinkError::Disconnected(format!("publishing state seq {}: {e}", self.seq))
            })?;
        self.books.summary.states += 1;
        Ok(sent)
    }

    /// Waits until `deadline` for the torque answering `seq`, keeping the latest valid one.
    fn wait_torque(&mut self, seq: u64, sent: Instant, deadline: Instant) -> Option<Torque> {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let a = match self.torques.recv_timeout(left) {
                Ok(a) => a,
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => return None,
            };
            if a.torque.seq != seq {
                if a.torque.status == TorqueStatus::Ok
                    && self.latest.as_ref().is_none_or(|l| l.seq < a.torque.seq)
                {
                    self.latest = Some(a.torque);
                }
                continue;
            }
            let rtt = a.at.saturating_duration_since(sent).as_secs_f64() * 1e6;
            self.books.round_trip.push(rtt);
            self.last_round_trip = Some(rtt);
            let t = &a.torque;
            if let (Some(sent_us), Some(recv_us)) = (self.state.stamp_us, t.received_us) {
                self.books.up.push(recv_us as f64 - sent_us as f64);
            }
            if let Some(stamp) = t.stamp_us {
                self.books.down.push(a.wall_us as f64 - stamp as f64);
            }
            if a.torque.status == TorqueStatus::Ok {
                self.latest = Some(a.torque.clone());
            }
            return Some(a.torque);
        }
    }

    /// Fills the report's rows, COM and task error from the diagnostics of `seq`: waits
    /// until `deadline` for them, else keeps the previous ones and counts the step.
    fn take_report(&mut self, seq: u64, deadline: Instant) {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.diagnostics.recv_timeout(left) {
                Ok(d) if d.seq == seq => {
                    self.fill_report(&d);
                    return;
                }
                Ok(d) if d.seq > seq => {
                    self.fill_report(&d);
                    self.books.summary.missing_reports += 1;
                    return;
                }
                Ok(_) => continue,
                Err(_) => {
                    self.books.summary.missing_reports += 1;
                    return;
                }
            }
        }
    }

    fn fill_report(&mut self, d: &Diagnostics) {
        let r = &mut self.report;
        r.rows.resize_with(d.rows.len(), RowReport::default);
        for (dst, src) in r.rows.iter_mut().zip(&d.rows) {
            if dst.contact != src.contact {
                dst.contact.clone_from(&src.contact);
            }
            dst.row = src.row;
            dst.supporting = src.supporting;
            dst.force = src.target.or(src.predicted).unwrap_or(0.0);
            dst.measured = src.measured;
            dst.held = src.held;
        }
        r.com = d.com;
        r.com_error = self
            .com_task
            .as_ref()
            .and_then(|n| d.tasks.iter().find(|t| &t.name == n))
            .map(|t| t.error);
    }

    fn fallback(&mut self, v: &DVector<f64>) {
        for ((tau, qd), (d, limit)) in self
            .report
            .tau
            .iter_mut()
            .zip(v.iter().skip(6))
            .zip(&self.damping)
        {
            *tau = (-d * qd).clamp(-limit, *limit);
        }
        self.report.clipped = 0;
        self.last_fallback = true;
        self.blend = Some(0);
        self.books.summary.fallback_steps += 1;
    }

    /// After a fallback, the service's torque (in the report) comes in over
    /// [`RealTime::blend_steps`]: `τ = τ_fallback + (k/N)·(τ_service − τ_fallback)`.
    fn blend_from_fallback(&mut self, v: &DVector<f64>, rt: super::RealTime) {
        let Some(k) = self.blend else { return };
        let k = k + 1;
        if k >= rt.blend_steps {
            self.blend = None;
            return;
        }
        let a = k as f64 / rt.blend_steps as f64;
        for ((tau, qd), (d, limit)) in self
            .report
            .tau
            .iter_mut()
            .zip(v.iter().skip(6))
            .zip(&self.damping)
        {
            let fallback = (-d * qd).clamp(-limit, *limit);
            *tau = fallback + a * (*tau - fallback);
        }
        self.blend = Some(k);
        self.books.summary.blended_steps += 1;
    }

    fn event(&self, t: f64, text: String) {
        let e = Event {
            version: PROTOCOL_VERSION,
            t,
            source: self.cfg.name.clone(),
            text,
        };
        let _ = self.events_pub.put(encode(&e)).wait();
    }
}

impl ControlLink for ZenohLink {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), runner::LinkError> {
        use runner::LinkError as E;
        let id = self.next_id;
        self.next_id += 1;
        let request = ConfigRequest {
            version: PROTOCOL_VERSION,
            client: self.cfg.name.clone(),
            id,
            changes: vec![change.clone()],
            t: Some(t),
        };
        let what = serde_json::to_string(change).unwrap_or_default();
        let result = (|| {
            let replies = self
                .session
                .get(self.cfg.keys.config())
                .payload(encode(&request))
                .timeout(self.cfg.request_timeout)
                .wait()
                .map_err(|e| E::Disconnected(format!("sending the request: {e}")))?;
            let reply = replies.recv().map_err(|_| {
                E::Timeout(format!(
                    "no reply within {:.1} s",
                    self.cfg.request_timeout.as_secs_f64()
                ))
            })?;
            let sample = reply.result().map_err(|e| {
                E::Control(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned())
            })?;
            let r = decode::<ConfigReply>(&sample.payload().to_bytes())
                .map_err(|e| E::Disconnected(format!("undecodable reply: {e}")))?;
            if r.accepted {
                Ok(())
            } else {
                Err(E::Control(r.error.unwrap_or_else(|| "refused".into())))
            }
        })();
        match &result {
            Ok(()) => {
                self.applied.push(change.clone());
                self.event(t, format!("{what}: accepted"));
            }
            Err(e) => self.event(t, format!("{what}: refused: {e}")),
        }
        result
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, runner::LinkError> {
        let seq = self.seq;
        let now = Instant::now();
        let first = *self.books.first_step.get_or_insert(now);
        self.last_fallback = false;
        self.last_round_trip = None;
        match self.cfg.pacing {
            Pacing::LockStep => {
                let sent = self.publish_state(t, q, v, wrenches)?;
                self.seq += 1;
                let deadline = sent + self.cfg.step_timeout;
                let torque = self.wait_torque(seq, sent, deadline).ok_or_else(|| {
                    runner::LinkError::Timeout(format!(
                        "no torque for state seq {seq} within {:.1} s",
                        self.cfg.step_timeout.as_secs_f64()
                    ))
                })?;
                if torque.status == TorqueStatus::Hold {
                    self.books.summary.holds += 1;
                    return Err(runner::LinkError::Hold(
                        torque.reason.unwrap_or_else(|| "hold".into()),
                    ));
                }
                self.books.summary.torques += 1;
                self.report.tau.copy_from_slice(&torque.tau);
                self.report.clipped = torque.clipped as usize;
                self.take_report(seq, Instant::now() + self.cfg.step_timeout);
            }
            Pacing::RealTime(rt) => {
                let start = first + Duration::from_secs_f64(seq as f64 * self.period);
                if let Some(wait) = start.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                self.resume(t, q, v);
                let sent = self.publish_state(t, q, v, wrenches)?;
                self.seq += 1;
                let deadline = start + Duration::from_secs_f64(rt.deadline * self.period);
                match self.wait_torque(seq, sent, deadline) {
                    Some(torque) if torque.status == TorqueStatus::Ok => {
                        self.books.summary.torques += 1;
                        self.report.tau.copy_from_slice(&torque.tau);
                        self.report.clipped = torque.clipped as usize;
                        self.blend_from_fallback(v, rt);
                    }
                    Some(_) => {
                        self.books.summary.holds += 1;
                        self.fallback(v);
                    }
                    None => match &self.latest {
                        Some(l) if l.seq + rt.max_age >= seq => {
                            self.books.summary.stale_torque_steps += 1;
                            self.report.tau.copy_from_slice(&l.tau);
                            self.report.clipped = l.clipped as usize;
                            self.blend_from_fallback(v, rt);
                        }
                        _ => self.fallback(v),
                    },
                }
                // Metrics from the latest diagnostics that came, without waiting.
                let mut latest = None;
                while let Ok(d) = self.diagnostics.try_recv() {
                    latest = Some(d);
                }
                // The step's own diagnostics usually come after its torque: a report of the
                // previous step is on time; none at all is missing.
                match latest {
                    Some(d) => self.fill_report(&d),
                    None => self.books.summary.missing_reports += 1,
                }
            }
        }
        self.books.last_step = Some(Instant::now());
        Ok(&self.report)
    }

    fn observe(&mut self, sim: &Simulator, k: usize, n: usize, t: f64, tau: &[f64]) {
        self.progress.set(k + 1, n);
        let every = self.cfg.trace_every;
        if every == 0 || !k.is_multiple_of(every) {
            return;
        }
        let tr = &mut self.trace;
        tr.seq = self.seq.saturating_sub(1);
        tr.t = t;
        tr.fallback = self.last_fallback;
        tr.latency_us = self.last_round_trip;
        crate::trace::fill_trace(tr, sim, tau);
        encode_into(&*tr, &mut self.buf);
        let _ = self.trace_pub.put(self.buf.as_slice()).wait();
    }

    fn summary(&self) -> Option<LinkSummary> {
        let b = &self.books;
        let mut s = b.summary.clone();
        s.round_trip_us = percentiles(&mut b.round_trip.clone());
        s.up_us = percentiles(&mut b.up.clone());
        s.down_us = percentiles(&mut b.down.clone());
        if let (Some(a), Some(z)) = (b.first_step, b.last_step) {
            let secs = z.saturating_duration_since(a).as_secs_f64();
            if secs > 0.0 && s.states > 1 {
                s.loop_hz = (s.states - 1) as f64 / secs;
            }
        }
        Some(s)
    }
}
