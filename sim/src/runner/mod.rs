//! The closed loop: the simulator and a controller (in this process, or over a
//! [`ControlLink`]), and the run's [`Summary`].
//!
//! - [`link`]: the seam to the controller ([`ControlLink`], [`LinkError`], [`InProcess`]);
//! - [`metrics`](Metrics): what the run is measured on;
//! - [`summary`]: the summary and its verdict;
//! - [`series`](Series): the per-step time series;
//! - [`table`]: the summary for people.

mod link;
mod metrics;
mod series;
mod summary;
mod table;

use std::time::Instant;

pub use link::{ControlLink, InProcess, LinkError, RowReport, StepReport};
use metrics::Metrics;
pub use series::Series;
use series::SeriesWriter;
pub use summary::{percentiles, LinkSummary, PhaseMetrics, RowMetrics, StepTimes, Summary};
pub use table::table;

use crate::error::SimError;
use crate::plant::Measurement;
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
/// Each control period: the changes due are applied, the sensors are read (through the
/// scenario's plant: noise, bias, delay), the controller steps, its torque (or the previous
/// one, if it gave none) is applied by the plant (its tracking error) and held over the
/// period while the simulator advances; the metrics look after the control step and after
/// the period.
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
    let mut sensors = Measurement::new(&scenario.plant, &sim);
    let mut tau = vec![0.0; sim.model().nv - 6];
    let mut applied = tau.clone();
    let mut metrics = Metrics::new(scenario, &sim, n_steps);
    let mut series = SeriesWriter::new(series);
    let wall = Instant::now();
    for k in 0..n_steps {
        let t = k as f64 * period;
        while let Some(e) = events.next_if(|e| e.t <= t + 1e-9) {
            if let Err(why) = link.apply(&e.change, t) {
                metrics.refused(e.t, &why);
            }
        }
        sensors.sample(&sim);

        let started = Instant::now();
        let result = link.step(t, sensors.q(), sensors.v(), sensors.wrenches());
        let step_us = started.elapsed().as_secs_f64() * 1e6;
        if let Ok(report) = &result {
            tau.copy_from_slice(&report.tau);
            series.keep(report);
        }
        metrics.after_control(&sim, t, result.as_deref(), &tau, step_us);

        scenario.plant.actuate(&tau, &mut applied);
        sim.set_torque(&applied)?;
        link.observe(&sim, k, n_steps, t, &applied);
        let started = Instant::now();
        sim.advance(sub)?;
        metrics.after_step(&sim, started.elapsed().as_secs_f64() * 1e6);
        series.write(t, &sim, metrics.sensors(), &applied, step_us)?;
    }
    Ok(metrics.finish(scenario, wall.elapsed().as_secs_f64(), link.summary()))
}
