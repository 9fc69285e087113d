//! The per-step time series (JSON lines) a run may write.

use std::io::Write;

use serde::Serialize;

use super::link::StepReport;
use super::metrics::{min_corner_force, Sensors};
use crate::error::SimError;
use crate::simulator::Simulator;

/// Where to write the per-step time series (JSON lines), if anywhere.
pub struct Series<'a>(pub Option<&'a mut dyn Write>);

/// One record of the time series.
#[derive(Serialize)]
struct Record<'a> {
    t: f64,
    /// The plant's configuration after the period (nq).
    q: &'a [f64],
    /// The plant's velocity after the period (nv).
    v: &'a [f64],
    com: [f64; 3],
    com_error: f64,
    tau: &'a [f64],
    rows: Vec<RowRecord<'a>>,
    normal_forces: Vec<(&'a str, f64)>,
    /// Smallest corner force of each sole sensor, N.
    min_corner_forces: Vec<(&'a str, f64)>,
    step_us: f64,
}

#[derive(Serialize)]
struct RowRecord<'a> {
    contact: &'a str,
    row: usize,
    supporting: bool,
    target: f64,
    measured: Option<f64>,
}

/// Writes the series: the last report the controller gave, and the sim after each period.
pub(super) struct SeriesWriter<'a> {
    out: Option<&'a mut dyn Write>,
    last: StepReport,
}

impl<'a> SeriesWriter<'a> {
    pub fn new(series: Series<'a>) -> Self {
        Self {
            out: series.0,
            last: StepReport::default(),
        }
    }

    /// Keeps the step's report for the record (when writing).
    pub fn keep(&mut self, report: &StepReport) {
        if self.out.is_some() {
            self.last.clone_from(report);
        }
    }

    /// Writes the record of the step at `t` (controller time `step_us`) that applied `tau`,
    /// with `sim` after the period.
    pub fn write(
        &mut self,
        t: f64,
        sim: &Simulator,
        sensors: &Sensors,
        tau: &[f64],
        step_us: f64,
    ) -> Result<(), SimError> {
        let Some(w) = self.out.as_deref_mut() else {
            return Ok(());
        };
        let last = &self.last;
        let groups = sim.groups();
        let rec = Record {
            t,
            q: sim.q().as_slice(),
            v: sim.v().as_slice(),
            com: last.com,
            com_error: last.com_error.unwrap_or(0.0),
            tau,
            rows: last
                .rows
                .iter()
                .map(|r| RowRecord {
                    contact: &r.contact,
                    row: r.row,
                    supporting: r.supporting,
                    target: r.force,
                    measured: r.measured,
                })
                .collect(),
            normal_forces: (0..groups.len())
                .map(|g| (groups[g].name.as_str(), sensors.normal_force(sim, g)))
                .collect(),
            min_corner_forces: (0..groups.len())
                .filter(|&g| sensors.sole[g])
                .map(|g| (groups[g].name.as_str(), min_corner_force(sim, g)))
                .collect(),
            step_us,
        };
        let io = |e: String| SimError::Scenario(format!("writing the series: {e}"));
        serde_json::to_writer(&mut *w, &rec).map_err(|e| io(e.to_string()))?;
        w.write_all(b"\n").map_err(|e| io(e.to_string()))
    }
}
