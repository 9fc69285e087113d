//! Lock-step over Zenoh is the in-process run, bit for bit: the same states reach the
//! controller and the same torques reach the simulator at every control step.

use nalgebra::DVector;
use pfc_client::net::DemoService;
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::{
    run_with, ControlLink, InProcess, LinkError, LinkSummary, Series, StepReport,
};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;

/// Every f64 the controller saw and gave at one step, as bits.
#[derive(Debug, PartialEq)]
struct StepBits {
    t: u64,
    q: Vec<u64>,
    v: Vec<u64>,
    wrenches: Vec<u64>,
    tau: Result<Vec<u64>, ()>,
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|x| x.to_bits()).collect()
}

/// A change's time (bits) and whether it was accepted.
type Applied = (u64, Result<(), ()>);

/// A link that records what passes through it.
struct Recording<'a> {
    inner: &'a mut dyn ControlLink,
    steps: Vec<StepBits>,
    applied: Vec<Applied>,
}

impl ControlLink for Recording<'_> {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        let r = self.inner.apply(change, t);
        self.applied
            .push((t.to_bits(), r.as_ref().map(|_| ()).map_err(|_| ())));
        r
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        let r = self.inner.step(t, q, v, wrenches);
        self.steps.push(StepBits {
            t: t.to_bits(),
            q: bits(q.as_slice()),
            v: bits(v.as_slice()),
            wrenches: wrenches
                .iter()
                .flat_map(|w| w.force.iter().chain(&w.moment))
                .map(|x| x.to_bits())
                .collect(),
            tau: r.as_ref().map(|rep| bits(&rep.tau)).map_err(|_| ()),
        });
        r
    }

    fn observe(&mut self, sim: &Simulator, k: usize, n: usize, t: f64, tau: &[f64]) {
        self.inner.observe(sim, k, n, t, tau);
    }

    fn summary(&self) -> Option<LinkSummary> {
        self.inner.summary()
    }
}

fn recorded(scenario: &Scenario, zenoh: bool) -> (Vec<StepBits>, Vec<Applied>) {
    let (sim, q0, v0) = scenario.build().unwrap();
    let mut service = None;
    let mut link: Box<dyn ControlLink> = if zenoh {
        let s = DemoService::start(scenario, &sim).unwrap();
        let link = ZenohLink::connect(s.link_config(), scenario, &sim, &q0, &v0).unwrap();
        service = Some(s);
        Box::new(link)
    } else {
        Box::new(InProcess::new(scenario, sim.model(), &q0, &v0).unwrap())
    };
    let mut rec = Recording {
        inner: link.as_mut(),
        steps: Vec::new(),
        applied: Vec::new(),
    };
    let summary = run_with(scenario, sim, &mut rec, Series(None)).unwrap();
    assert!(summary.passed, "{:?}", summary.failures);
    if let Some(l) = &summary.link {
        assert_eq!(l.mode, "lock_step");
        assert_eq!(l.missing_reports, 0, "every step had its diagnostics");
        assert_eq!(l.torques as usize, summary.steps);
    }
    let out = (rec.steps, rec.applied);
    drop(link);
    if let Some(s) = service {
        s.stop();
    }
    out
}

fn assert_identical(name: &str) {
    let scenario = Scenario::load(name).unwrap();
    let (local, local_events) = recorded(&scenario, false);
    let (remote, remote_events) = recorded(&scenario, true);
    assert_eq!(local.len(), remote.len());
    assert!(!local_events.is_empty(), "{name} has events");
    assert_eq!(local_events, remote_events);
    for (k, (a, b)) in local.iter().zip(&remote).enumerate() {
        assert_eq!(a, b, "{name}: step {k} differs");
    }
    // The torques are not all zero (the comparison compared something).
    let moving = local
        .iter()
        .filter(|s| s.tau.as_ref().is_ok_and(|t| t.iter().any(|&x| x != 0)))
        .count();
    assert_eq!(moving, local.len());
}

#[test]
fn wall_over_zenoh_is_the_in_process_run_bit_for_bit() {
    assert_identical("wall");
}

#[test]
fn switch_over_zenoh_is_the_in_process_run_bit_for_bit() {
    assert_identical("switch");
}
