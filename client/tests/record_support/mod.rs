//! Helpers of the recording tests: a real closed-loop run of a scenario whose controller is
//! the service node's own logic (`pfc_service::node::Core`: state payload in, torque and
//! diagnostics out), publishing what the sim node publishes (scene, trace, diagnostics,
//! events) on a real Zenoh session; and an `.rrd` reader built on the rerun crate's decoder.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::keys::Keys;
use pfc_proto::messages::*;
use pfc_proto::ContactWrench;
use pfc_service::node::{Core, CoreSettings, StateOutcome};
use pfc_sim::runner::{run_with, ControlLink, LinkError, RowReport, Series, StepReport, Summary};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;
use zenoh::Wait;

/// What a run published.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Published {
    pub traces: u64,
    pub diagnostics: u64,
    pub events: u64,
}

/// The scene of `scenario`, as the sim node publishes it.
pub fn scene(scenario: &Scenario, sim: &Simulator) -> Scene {
    pfc_sim::trace::scene(scenario, sim, true)
}

/// A control link whose controller is the service node's logic, publishing diagnostics
/// (every `diagnostics_every` steps), a trace of every step, and an event per scenario
/// change, as the sim and service nodes do.
pub struct PublishingLink {
    core: Core,
    session: zenoh::Session,
    keys: Keys,
    seq: u64,
    next_id: u64,
    report: StepReport,
    trace: Trace,
    last_latency: Option<f64>,
    pub published: Published,
}

impl PublishingLink {
    pub fn new(scenario: &Scenario, sim: &Simulator, session: zenoh::Session, keys: Keys) -> Self {
        let settings = CoreSettings {
            diagnostics_every: 10,
            ..CoreSettings::default()
        };
        let core = Core::new(
            scenario.controller_model().expect("the controller's model"),
            scenario.robot.clone(),
            keys.prefix().to_string(),
            scenario.stack.clone(),
            settings,
            Instant::now(),
        );
        let n = sim.model().nv - 6;
        Self {
            core,
            session,
            keys,
            seq: 0,
            next_id: 1,
            report: StepReport {
                tau: vec![0.0; n],
                ..StepReport::default()
            },
            trace: pfc_sim::trace::new_trace(sim),
            last_latency: None,
            published: Published::default(),
        }
    }

    fn put(&self, key: String, bytes: Vec<u8>) {
        // Blocking congestion control: a loaded machine must not drop what the test counts.
        self.session
            .put(key, bytes)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .expect("put");
    }
}

impl ControlLink for PublishingLink {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        let request = ConfigRequest {
            version: PROTOCOL_VERSION,
            client: "record-test".into(),
            id: self.next_id,
            changes: vec![change.clone()],
            t: Some(t),
            token: None,
        };
        self.next_id += 1;
        let reply = self.core.on_config(&encode(&request), Instant::now());
        let text = match &reply.error {
            None => format!("{:?}: accepted", change)
                .chars()
                .take(200)
                .collect(),
            Some(e) => format!("change refused: {e}"),
        };
        let event = Event {
            version: PROTOCOL_VERSION,
            t,
            source: "sim".into(),
            text,
        };
        self.put(self.keys.events(), encode(&event));
        self.published.events += 1;
        if reply.accepted {
            Ok(())
        } else {
            Err(LinkError::Refused {
                reason: reply.error.unwrap_or_default(),
            })
        }
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        self.seq += 1;
        let state = State {
            version: PROTOCOL_VERSION,
            seq: self.seq,
            t,
            q: q.iter().copied().collect(),
            v: v.iter().copied().collect(),
            wrenches: wrenches.to_vec(),
            stamp_us: None,
            token: None,
        };
        let started = Instant::now();
        match self.core.on_state(&encode(&state), Instant::now()) {
            StateOutcome::Answer {
                torque,
                diagnostics,
            } => {
                self.last_latency = Some(started.elapsed().as_secs_f64() * 1e6);
                self.report.tau.copy_from_slice(&torque.tau);
                self.report.clipped = torque.clipped;
                if let Some(d) = diagnostics {
                    self.report.rows = d
                        .rows
                        .iter()
                        .map(|r| RowReport {
                            contact: r.contact.clone(),
                            row: r.row,
                            supporting: r.supporting,
                            direction: r.direction,
                            force: r.target.or(r.predicted).unwrap_or(0.0),
                            measured: r.measured,
                            held: r.held,
                        })
                        .collect();
                    self.report.com = d.com;
                    self.put(self.keys.diagnostics(), encode(&*d));
                    self.published.diagnostics += 1;
                }
                Ok(&self.report)
            }
            StateOutcome::Ignored => Err(LinkError::Refused {
                reason: "the service ignored the state".into(),
            }),
        }
    }

    fn observe(&mut self, sim: &Simulator, _k: usize, _n: usize, t: f64, tau: &[f64]) {
        let tr = &mut self.trace;
        tr.seq = self.seq;
        tr.t = t;
        tr.latency_us = self.last_latency;
        pfc_sim::trace::fill_trace(tr, sim, tau);
        let bytes = encode(&*tr);
        self.put(self.keys.trace(), bytes);
        self.published.traces += 1;
    }
}

/// Runs the built-in `name` scenario for `duration` s of sim time, publishing on `session`
/// (a scene put first, and served as a queryable while it runs).
pub fn run_published(
    name: &str,
    duration: f64,
    session: zenoh::Session,
    keys: Keys,
) -> (Summary, Published) {
    let mut scenario = Scenario::load(name).expect("a built-in scenario");
    scenario.duration = duration;
    let (sim, _q0, _v0) = scenario.build().expect("the scenario builds");
    let scene = encode(&scene(&scenario, &sim));
    let served = scene.clone();
    let key = keys.scene();
    let queryable = session
        .declare_queryable(keys.scene())
        .callback(move |query| {
            let _ = query.reply(key.as_str(), served.clone()).wait();
        })
        .wait()
        .expect("scene queryable");
    session.put(keys.scene(), scene).wait().expect("scene put");
    let mut link = PublishingLink::new(&scenario, &sim, session, keys);
    let summary = run_with(&scenario, sim, &mut link, Series(None)).expect("the run");
    let _ = queryable.undeclare().wait();
    (summary, link.published)
}

/// Waits (up to 10 s) until `session` sees a subscriber on each key a recording counts
/// (scene, traces, diagnostics, events): a put made before a remote subscription has reached the
/// publishing session goes nowhere (seen once in CI: the first 37 of 5064 messages missing).
pub async fn wait_for_subscribers(session: &zenoh::Session, keys: &Keys) {
    for key in [
        keys.scene(),
        keys.trace(),
        keys.diagnostics(),
        keys.events(),
    ] {
        let publisher = session.declare_publisher(key.clone()).await.unwrap();
        let end = Instant::now() + Duration::from_secs(10);
        while !publisher
            .matching_status()
            .await
            .is_ok_and(|m| m.matching())
        {
            assert!(Instant::now() < end, "no subscriber on {key} after 10 s");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        publisher.undeclare().await.unwrap();
    }
}

/// Waits until `f()` holds, up to `timeout`.
pub async fn wait_for(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    f()
}

// ---------------------------------------------------------------------------------------------
// Reading an .rrd back.

/// One entity of a decoded recording.
#[derive(Debug, Default, Clone)]
pub struct EntityRows {
    /// Rows on the timelines (temporal samples).
    pub temporal: usize,
    /// Static rows.
    pub statics: usize,
    /// The archetype components present (`Scalars:scalars`, `Transform3D:translation`, …).
    pub components: std::collections::BTreeSet<String>,
    /// Every scalar logged, in row order (all instances of each row).
    pub scalars: Vec<(Option<f64>, Vec<f64>)>,
    /// Every text logged.
    pub texts: Vec<String>,
}

/// A decoded `.rrd`: its recording's entities, and whether a blueprint store came with it.
#[derive(Debug, Default)]
pub struct Rrd {
    pub entities: BTreeMap<String, EntityRows>,
    pub blueprint_chunks: usize,
    pub blueprint_entities: std::collections::BTreeSet<String>,
    pub timelines: std::collections::BTreeSet<String>,
    pub recordings: std::collections::BTreeSet<String>,
}

/// Decodes `path` with the rerun crate's own decoder (`re_log_encoding`).
pub fn read_rrd(path: &Path) -> Rrd {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file = std::fs::File::open(path).expect("the .rrd exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an .rrd");
    let scalars_id = rerun::Scalars::descriptor_scalars().component;
    let text_id = rerun::TextLog::descriptor_text().component;
    let mut out = Rrd::default();
    for msg in decoder {
        let msg = msg.expect("a message decodes");
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
        if store.kind() == rerun::StoreKind::Blueprint {
            out.blueprint_chunks += 1;
            out.blueprint_entities
                .insert(chunk.entity_path().to_string());
            continue;
        }
        out.recordings.insert(format!("{:?}", store.recording_id()));
        for name in chunk.timelines().keys() {
            out.timelines.insert(name.to_string());
        }
        // The entity path without its leading '/'.
        let path = chunk.entity_path().to_string();
        let e = out
            .entities
            .entry(path.trim_start_matches('/').to_string())
            .or_default();
        if chunk.is_static() {
            e.statics += chunk.num_rows();
        } else {
            e.temporal += chunk.num_rows();
        }
        for d in chunk.component_descriptors() {
            e.components.insert(d.component.to_string());
        }
        let times: Vec<Option<f64>> = match chunk.timelines().get(&"sim_time".into()) {
            Some(col) => col
                .times_raw()
                .iter()
                .map(|ns| Some(*ns as f64 * 1e-9))
                .collect(),
            None => vec![None; chunk.num_rows()],
        };
        for (k, values) in chunk.iter_slices::<f64>(scalars_id).enumerate() {
            e.scalars
                .push((times.get(k).copied().flatten(), values.to_vec()));
        }
        for texts in chunk.iter_slices::<String>(text_id) {
            e.texts.extend(texts.iter().map(|s| s.to_string()));
        }
    }
    out
}
