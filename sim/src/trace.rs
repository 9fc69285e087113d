//! The sim's view of a run as wire messages: its [`Scene`] and the [`Trace`] of a step, built
//! from the simulator. The Zenoh node publishes them; tests and other publishers reuse them.

use pfc_proto::messages::{ContactTrace, PlaneView, Scene, Trace, PROTOCOL_VERSION};

use crate::scenario::Scenario;
use crate::Simulator;

/// The scene of `scenario` run on `sim`.
pub fn scene(scenario: &Scenario, sim: &Simulator, lock_step: bool) -> Scene {
    Scene {
        version: PROTOCOL_VERSION,
        scenario: scenario.name.clone(),
        robot: scenario.robot.clone(),
        nq: sim.model().nq,
        nv: sim.model().nv,
        control_hz: scenario.control_hz,
        duration: scenario.duration,
        lock_step,
        planes: sim
            .planes()
            .iter()
            .map(|p| PlaneView {
                name: p.name.clone(),
                point: p.point.into(),
                normal: p.normal.into(),
            })
            .collect(),
    }
}

/// A trace with room for `sim`'s state and one entry per contact sensor, to fill with
/// [`fill_trace`] at each step.
pub fn new_trace(sim: &Simulator) -> Trace {
    Trace {
        version: PROTOCOL_VERSION,
        seq: 0,
        t: 0.0,
        q: Vec::with_capacity(sim.model().nq),
        tau: Vec::with_capacity(sim.model().nv - 6),
        fallback: false,
        contacts: sim
            .groups()
            .iter()
            .map(|g| ContactTrace {
                name: g.name.clone(),
                point: [0.0; 3],
                force: [0.0; 3],
                moment: [0.0; 3],
                touching: false,
            })
            .collect(),
        latency_us: None,
    }
}

/// Fills `tr` (from [`new_trace`]) with `sim`'s configuration, the torque `tau` applied next
/// and each sensor's point, wrench and contact; `seq`, `t`, `fallback` and `latency_us` are
/// the caller's. Reuses `tr`'s buffers.
pub fn fill_trace(tr: &mut Trace, sim: &Simulator, tau: &[f64]) {
    tr.q.clear();
    tr.q.extend_from_slice(sim.q().as_slice());
    tr.tau.clear();
    tr.tau.extend_from_slice(tau);
    let npl = sim.planes().len();
    for (g, c) in tr.contacts.iter_mut().enumerate() {
        let w = sim.wrench(g);
        c.point = sim.point_position(&sim.groups()[g].reference).into();
        c.force = [w[0], w[1], w[2]];
        c.moment = [w[3], w[4], w[5]];
        c.touching = sim
            .points()
            .iter()
            .enumerate()
            .filter(|(_, p)| p.group == g)
            .any(|(i, _)| (0..npl).any(|j| sim.pairs()[i * npl + j].touching));
    }
}
