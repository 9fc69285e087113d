//! Bit-for-bit comparison of a networked lock-step run with the in-process one, or of two
//! runs with each other (feature `sim`): a [`Watch`] that records every f64 passing through a
//! link, and the comparisons.

use std::collections::BTreeMap;

use pfc_sim::node::{LinkConfig, Pacing};
use pfc_sim::runner::{run_with, ControlLink, InProcess, LinkError, Series, StepReport, Summary};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;

use crate::link::{run_over_link, StepCall, Tap, Watch};

/// Every f64 the controller saw and gave at one step, as bits.
#[derive(Debug, PartialEq)]
pub struct StepBits {
    t: u64,
    q: Vec<u64>,
    v: Vec<u64>,
    wrenches: Vec<u64>,
    tau: Result<Vec<u64>, ()>,
}

impl StepBits {
    /// Whether the step's torque is not all zero.
    pub fn moves(&self) -> bool {
        self.tau.as_ref().is_ok_and(|t| t.iter().any(|&x| x != 0))
    }
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|x| x.to_bits()).collect()
}

/// A change's time (bits) and whether it was accepted.
pub type Applied = (u64, Result<(), ()>);

/// What a run did: every step, every scenario change, and its summary.
pub struct Recorded {
    /// Every step's state and torque.
    pub steps: Vec<StepBits>,
    /// Every change applied.
    pub applied: Vec<Applied>,
    /// The run's summary.
    pub summary: Summary,
}

/// The [`Watch`] that records the bits.
#[derive(Default)]
struct Bits {
    steps: Vec<StepBits>,
    applied: Vec<Applied>,
}

impl<L: ?Sized> Watch<L> for Bits {
    fn applied(&mut self, t: f64, r: &Result<(), LinkError>) {
        self.applied
            .push((t.to_bits(), r.as_ref().map(|_| ()).map_err(|_| ())));
    }

    fn stepped(&mut self, _: &L, s: StepCall<'_>, r: Result<&StepReport, &LinkError>) {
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

/// Runs `scenario` on `sim` through `link`, recording it.
///
/// # Panics
/// If the run fails.
pub fn record(scenario: &Scenario, sim: Simulator, link: &mut dyn ControlLink) -> Recorded {
    let mut tap = Tap::new(link, Bits::default());
    let summary = run_with(scenario, sim, &mut tap, Series(None)).unwrap();
    Recorded {
        steps: tap.watch.steps,
        applied: tap.watch.applied,
        summary,
    }
}

/// Runs `scenario` over a Zenoh link configured by `cfg` (its pacing as given) on a thread,
/// calling `during` on this one meanwhile (as [`run_over_link`]), recording it.
///
/// # Panics
/// If the link cannot connect or the run fails.
pub fn record_over_link(scenario: &Scenario, cfg: LinkConfig, during: impl FnOnce()) -> Recorded {
    let (summary, bits) = run_over_link(scenario, cfg, Bits::default(), during);
    Recorded {
        steps: bits.steps,
        applied: bits.applied,
        summary,
    }
}

/// The undisturbed in-process run of `scenario`.
///
/// # Panics
/// If it does not pass.
pub fn in_process(scenario: &Scenario) -> Recorded {
    let (sim, q0, v0) = scenario.build().unwrap();
    let mut link =
        InProcess::new(scenario, &scenario.controller_model().unwrap(), &q0, &v0).unwrap();
    let r = record(scenario, sim, &mut link);
    assert!(r.summary.passed, "{:?}", r.summary.failures);
    r
}

/// Asserts that the lock-step run `remote` is the in-process run `local`, bit for bit
/// ([`assert_same_bits`]), that each change was accepted, and that the comparison compared
/// something (events, and torques not all zero).
pub fn assert_identical(name: &str, local: &Recorded, remote: &Recorded) {
    let s = &remote.summary;
    assert!(
        s.passed,
        "{name}: {:?} (refused events: {:?})",
        s.failures, s.refused_events
    );
    assert!(s.refused_events.is_empty(), "{:?}", s.refused_events);
    let l = s.link.as_ref().expect("a networked run has a link summary");
    assert_eq!(l.mode, Pacing::LockStep);
    assert_eq!(l.missing_reports, 0, "every step had its diagnostics");
    assert_eq!(l.torques as usize, s.steps);
    assert!(!local.applied.is_empty(), "{name} has events");
    assert!(local.applied.iter().all(|(_, r)| r.is_ok()));
    assert_same_bits(name, local, remote);
}

/// Asserts that the runs `a` and `b` are the same, bit for bit: every step's state (time,
/// configuration, velocity, wrenches) and torque, every change (its time and its acceptance),
/// every figure, count and failure of the summary; and that every step of `a` had a torque not all
/// zero (so that the comparison compared something).
pub fn assert_same_bits(name: &str, a: &Recorded, b: &Recorded) {
    assert_eq!(
        a.steps.len(),
        b.steps.len(),
        "{name}: the step counts differ"
    );
    assert!(!a.steps.is_empty(), "{name}: no steps");
    assert_eq!(a.applied, b.applied, "{name}: the events differ");
    for (k, (x, y)) in a.steps.iter().zip(&b.steps).enumerate() {
        assert_eq!(x, y, "{name}: step {k} differs");
    }
    assert!(a.steps.iter().all(StepBits::moves), "{name}: a zero torque");
    let (a, b) = (model_figures(&a.summary), model_figures(&b.summary));
    for (key, x) in &a {
        assert_eq!(Some(x), b.get(key), "{name}: the summaries' {key} differ");
    }
    assert_eq!(a.len(), b.len(), "{name}: the summaries have other fields");
}

/// A summary's fields but its timings and the link's books (`controller_step_us`,
/// `sim_period_us`, `realtime_factor`, `link`), each as JSON text: serde_json writes an f64
/// in its shortest round-trip form (and −0 apart from 0), so equal texts are equal bits.
fn model_figures(s: &Summary) -> BTreeMap<String, String> {
    let serde_json::Value::Object(fields) = serde_json::to_value(s).expect("a summary") else {
        unreachable!("a summary is an object")
    };
    fields
        .into_iter()
        .filter(|(k, _)| {
            !matches!(
                k.as_str(),
                "controller_step_us" | "sim_period_us" | "realtime_factor" | "link"
            )
        })
        .map(|(k, v)| (k, v.to_string()))
        .collect()
}
