//! [`ZenohLink`]: the control link over Zenoh (see the [module docs](super)), the struct and
//! its [`ControlLink`] face; its parts are the session (`session.rs`), the run protocol
//! (`run.rs`), the pacing (`pacing.rs`) with its fallback (`fallback.rs`), and the books
//! (`books.rs`).

use std::time::Instant;

use nalgebra::DVector;
use pfc_proto::config::{ConfigChange, StackConfig};
use pfc_proto::messages::{encode, State, Torque, Trace, PROTOCOL_VERSION};
use pfc_proto::ContactWrench;

use super::books::{Books, RunProgress};
use super::fallback::Fallback;
use super::session::Session;
use super::{ConnectError, LinkConfig, Pacing};
use crate::fallback::fallback_damping;
use crate::runner::{ControlLink, LinkError, LinkSummary, StepReport};
use crate::scenario::Scenario;
use crate::Simulator;

/// A [`ControlLink`] to a `pfc-service` over Zenoh.
pub struct ZenohLink {
    pub(super) cfg: LinkConfig,
    pub(super) net: Session,
    /// The state message, reused from step to step.
    pub(super) state: State,
    /// The encoding buffer.
    pub(super) buf: Vec<u8>,
    /// The next state's sequence number.
    pub(super) seq: u64,
    /// The next configuration request's id.
    pub(super) next_id: u64,
    /// The control period, s.
    pub(super) period: f64,
    /// The task whose error is the COM error of the metrics.
    pub(super) com_task: Option<String>,
    pub(super) report: StepReport,
    /// The latest valid torque (real time: it stands in for a late one).
    pub(super) latest: Option<Torque>,
    pub(super) last_round_trip: Option<f64>,
    pub(super) last_fallback: bool,
    pub(super) trace: Trace,
    pub(super) progress: RunProgress,
    pub(super) books: Books,
    pub(super) robot: String,
    pub(super) stack: StackConfig,
    /// The scenario changes accepted so far (replayed on a resumed run).
    pub(super) applied: Vec<ConfigChange>,
    /// The service epoch our current run was started in.
    pub(super) run_epoch: u64,
    pub(super) fallback: Fallback,
    /// Real time: the CPUs kept awake while the link lives (held for its drop).
    pub(super) _awake: Option<pfc_realtime::keep_awake::KeepAwake>,
}

/// Real time: the calling thread, which steps the sim, one `SCHED_FIFO` priority above the
/// zenoh threads it started at its own. A torque that zenoh's receive thread hands over on
/// the same CPU then wakes it at once, rather than after that thread has read the next
/// message (the step's diagnostics). A thread not under `SCHED_FIFO` is left as it is.
fn raise_above_zenoh() {
    if let Some(p) = pfc_realtime::priority::fifo() {
        if let Err(e) = pfc_realtime::priority::realtime(p + 1) {
            eprintln!("pfc-sim: {e}");
        }
    }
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
    ) -> Result<Self, ConnectError> {
        let lock_step = cfg.pacing == Pacing::LockStep;
        let scene = encode(&crate::trace::scene(scenario, sim, lock_step));
        let net = Session::open(&cfg, scene.clone())?;
        if !lock_step {
            raise_above_zenoh();
        }
        let mut link = Self::new(cfg, net, scenario, sim, q0);
        link.wait_for_service()?;
        link.start_run(q0, v0)?;
        link.run_epoch = link.net.service_epoch();
        link.net.put_scene(scene);
        Ok(link)
    }

    fn new(
        cfg: LinkConfig,
        net: Session,
        scenario: &Scenario,
        sim: &Simulator,
        q0: &DVector<f64>,
    ) -> Self {
        let model = sim.model();
        let period = 1.0 / scenario.control_hz;
        let (fallback, awake) = match cfg.pacing {
            Pacing::LockStep => (Fallback::new(Vec::new(), 1), None),
            Pacing::RealTime(rt) => {
                let mut data = pfc_dynamics::Data::new(model);
                let d = fallback_damping(model, &mut data, q0, rt.damping, period);
                let awake = rt
                    .keep_awake
                    .then(pfc_realtime::keep_awake::KeepAwake::start);
                (Fallback::new(d, rt.blend_steps), awake)
            }
        };
        let mut books = Books::new(cfg.pacing);
        books.summary.keep_awake = awake.as_ref().map(|a| a.describe());
        Self {
            state: State {
                version: PROTOCOL_VERSION,
                seq: 0,
                t: 0.0,
                q: Vec::with_capacity(model.nq),
                v: Vec::with_capacity(model.nv),
                wrenches: Vec::new(),
                stamp_us: None,
                token: None,
            },
            trace: crate::trace::new_trace(sim),
            report: StepReport {
                tau: vec![0.0; model.nv - 6],
                ..StepReport::default()
            },
            books,
            period,
            cfg,
            net,
            buf: Vec::with_capacity(4096),
            seq: 0,
            next_id: 1,
            com_task: scenario.com_task().map(str::to_owned),
            latest: None,
            last_round_trip: None,
            last_fallback: false,
            progress: RunProgress::default(),
            robot: model.name.clone(),
            stack: scenario.stack.clone(),
            applied: Vec::new(),
            run_epoch: 0,
            fallback,
            _awake: awake,
        }
    }

    /// The run's progress, to show while it runs.
    pub fn progress(&self) -> RunProgress {
        self.progress.clone()
    }

    /// Whether the service did not serve the last step: it applied the safe fallback, or the
    /// latest torque blending out into it.
    pub fn last_step_fell_back(&self) -> bool {
        self.last_fallback
    }

    /// Real time: what keeps the CPUs awake
    /// ([`KeepAwake::describe`](pfc_realtime::keep_awake::KeepAwake::describe)), if anything.
    pub fn keep_awake(&self) -> Option<&str> {
        self.books.summary.keep_awake.as_deref()
    }

    /// Closes the session.
    pub fn close(self) {
        self.net.close();
    }
}

impl ControlLink for ZenohLink {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        self.request(change, t)
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        let first = *self.books.first_step.get_or_insert(Instant::now());
        self.last_fallback = false;
        self.last_round_trip = None;
        match self.cfg.pacing {
            Pacing::LockStep => self.lock_step(t, q, v, wrenches)?,
            Pacing::RealTime(rt) => self.real_time(rt, first, t, q, v, wrenches)?,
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
        self.net.put_trace(&self.trace, &mut self.buf);
    }

    fn summary(&self) -> Option<LinkSummary> {
        Some(self.books.summary())
    }
}
