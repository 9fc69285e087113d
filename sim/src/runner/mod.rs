//! The closed loop: the simulator and a controller (in this process, or over a
//! [`ControlLink`]), and the run's [`Summary`].
//!
//! - [`link`]: the seam to the controller ([`ControlLink`], [`LinkError`], [`InProcess`]);
//! - [`metrics`](Metrics): what the run is measured on;
//! - [`summary`]: the summary and its verdict;
//! - [`metric_table`]: every figure a run is judged on, declared once ([`METRICS`]);
//! - [`rows`](ForceRowSummary): each force-controlled row's figures, whole and held;
//! - [`series`](Series): the per-step time series.

mod fall;
mod lean;
mod link;
pub mod metric_table;
mod metrics;
mod rows;
mod series;
mod summary;

use std::time::Instant;

use pfc_proto::ContactWrench;

pub use fall::{Fall, FallConfig, FallKind};
pub use lean::Lean;
pub use link::{Awaited, ControlLink, InProcess, LinkError, LinkFault, RowReport, StepReport};
pub use metric_table::{Metric, ThresholdSet, METRICS};
use metrics::Metrics;
pub use rows::ForceRowSummary;
pub use series::Series;
use series::SeriesWriter;
pub use summary::{exit_code, percentiles, LinkSummary, StepTimes, Summary};

use crate::error::SimError;
use crate::plant::Sensing;
use crate::scenario::Scenario;
use crate::simulator::Simulator;

/// Runs `scenario` closed-loop with the controller in this process and returns its summary;
/// the per-step series goes to `series`.
pub fn run(scenario: &Scenario, series: Series<'_>) -> Result<Summary, SimError> {
    let (sim, q0, v0) = scenario.build()?;
    let mut link = InProcess::new(scenario, &scenario.controller_model()?, &q0, &v0)?;
    run_with(scenario, sim, &mut link, series)
}

/// Runs `scenario` closed-loop on `sim` (from [`Scenario::build`]) with any controller link,
/// in lock-step: each control step waits for the link's torques.
///
/// Each control period: the sensors are read, the changes due are applied, the controller
/// steps, its torque (or the previous one, if it gave none) is held over the period while
/// the simulator advances; the metrics look after the control step and after the period.
///
/// The scenario's [`plant`](crate::plant) stands between the two ([`Sensing`]): the
/// controller is given the measured state (noise, bias, delay; a change is applied at the
/// time of the state the controller is given next), the simulator applies `scale·τ +
/// offset`. The metrics read the simulator (the true state and forces) and the commanded τ.
pub fn run_with(
    scenario: &Scenario,
    mut sim: Simulator,
    link: &mut dyn ControlLink,
    series: Series<'_>,
) -> Result<Summary, SimError> {
    let mut events: Vec<_> = scenario.events.iter().collect();
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut events = events.into_iter().peekable();
    let period = 1.0 / scenario.control_hz;
    let n_steps = (scenario.duration * scenario.control_hz).round() as usize;
    let sub = scenario.steps_per_control();
    let mut wrenches = empty_wrenches(&sim);
    let mut tau = vec![0.0; sim.model().nv - 6];
    let mut metrics = Metrics::new(scenario, &sim, n_steps);
    let mut series = SeriesWriter::new(series);
    let mut sensing = Sensing::new(&scenario.plant, sim.q(), sim.v(), &wrenches, tau.len());
    let mut fall = fall::FallDetector::new(&scenario.metrics.fall, sim.q().as_slice());
    let wall = Instant::now();
    for k in 0..n_steps {
        let t = k as f64 * period;
        read_wrenches(&sim, &mut wrenches);
        let given = sensing.measure(t, sim.q(), sim.v(), &wrenches);
        while let Some(e) = events.next_if(|e| e.t <= t + 1e-9) {
            if let Err(why) = link.apply(&e.change, given.t) {
                metrics.refused(e.t, &why);
            }
        }

        let started = Instant::now();
        let result = link.step(given.t, given.q, given.v, given.wrenches);
        let step_us = started.elapsed().as_secs_f64() * 1e6;
        if let Ok(report) = &result {
            tau.copy_from_slice(&report.tau);
            series.keep(report);
        }
        metrics.after_control(&sim, t, result.as_deref(), &tau, step_us);

        sim.set_torque(sensing.applied(&tau))?;
        link.observe(&sim, k, n_steps, t, &tau);
        let started = Instant::now();
        match sim.advance(sub) {
            Ok(()) => {}
            // A diverged state is a fall: the run ends with its summary.
            Err(e @ SimError::Numerical { .. }) => {
                metrics.fell(fall::FallDetector::numerical(t, &e));
                break;
            }
            Err(e) => return Err(e),
        }
        metrics.after_step(&sim, started.elapsed().as_secs_f64() * 1e6);
        series.write(t, &sim, metrics.sensors(), &tau, step_us)?;
        if let Some(f) = fall.check(t, sim.q().as_slice(), metrics.supported()) {
            metrics.fell(f);
            break;
        }
        if metrics.lean_reached() {
            // The lean has found its limit: what follows is the robot tipping over.
            break;
        }
    }
    Ok(metrics.finish(scenario, wall.elapsed().as_secs_f64(), link.summary()))
}

/// One wrench per sensor group of `sim`, named like it, zero (to be filled by
/// [`read_wrenches`]).
pub fn empty_wrenches(sim: &Simulator) -> Vec<ContactWrench> {
    sim.groups()
        .iter()
        .map(|g| ContactWrench {
            name: g.name.clone(),
            force: [0.0; 3],
            moment: [0.0; 3],
        })
        .collect()
}

/// The wrenches the sensors measure now, into `wrenches` (from [`empty_wrenches`]); allocates
/// nothing.
pub fn read_wrenches(sim: &Simulator, wrenches: &mut [ContactWrench]) {
    for (g, w) in wrenches.iter_mut().enumerate() {
        let x = sim.wrench(g);
        w.force = [x[0], x[1], x[2]];
        w.moment = [x[3], x[4], x[5]];
    }
}
