//! Lock-step over Zenoh is the in-process run, bit for bit: the same states reach the
//! controller and the same torques reach the simulator at every control step.

use pfc_client::net::DemoService;
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::{run_with, ControlLink, InProcess, LinkError, Series, StepReport};
use pfc_sim::scenario::Scenario;
use pfc_tests::link::{StepCall, Tap, Watch};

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

/// What passes through a link.
#[derive(Default)]
struct Recording {
    steps: Vec<StepBits>,
    applied: Vec<Applied>,
}

impl Watch<dyn ControlLink> for Recording {
    fn applied(&mut self, t: f64, r: &Result<(), LinkError>) {
        self.applied
            .push((t.to_bits(), r.as_ref().map(|_| ()).map_err(|_| ())));
    }

    fn stepped(
        &mut self,
        _: &dyn ControlLink,
        s: StepCall<'_>,
        r: Result<&StepReport, &LinkError>,
    ) {
        self.steps.push(StepBits {
            t: s.t.to_bits(),
            q: bits(s.q.as_slice()),
            v: bits(s.v.as_slice()),
            wrenches: s
                .wrenches
                .iter()
                .flat_map(|w| w.force.iter().chain(&w.moment))
                .map(|x| x.to_bits())
                .collect(),
            tau: r.map(|rep| bits(&rep.tau)).map_err(|_| ()),
        });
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
    let mut tap = Tap::new(link.as_mut(), Recording::default());
    let summary = run_with(scenario, sim, &mut tap, Series(None)).unwrap();
    let rec = tap.watch;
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
