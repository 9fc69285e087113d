//! The closed loop in one process: the simulator and the controller, and the run's summary.

use std::io::Write;
use std::time::Instant;

use nalgebra::{DVector, Vector3};
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_service::Controller;
use serde::Serialize;

use crate::error::SimError;
use crate::scenario::Scenario;
use crate::simulator::Simulator;

/// Percentiles of the controller's step time, µs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTimes {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

/// The summary of a run (the JSON `--json` writes).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Control rate, Hz.
    pub control_hz: f64,
    /// Integration step, s.
    pub sim_dt_s: f64,
    /// Control steps run.
    pub steps: usize,
    /// RMS error of the force-controlled rows' measured force against `f_f*`, while a target
    /// is held after its ramp, N.
    pub force_rmse_n: f64,
    /// Samples in the force RMSE.
    pub force_samples: usize,
    /// RMS error of the COM task (its axes), mm.
    pub com_rmse_mm: f64,
    /// Largest change of a sensor's measured normal force between two control steps, N.
    pub max_force_jump_n: f64,
    /// Largest change of a joint torque between two control steps, N·m.
    pub max_torque_jump_nm: f64,
    /// Smallest force on a sole corner while its foot supports, N.
    pub min_corner_force_n: f64,
    /// Largest horizontal drift of a supporting foot's sensor frame, mm.
    pub max_foot_slip_mm: f64,
    /// Control steps the controller failed (in process: no finite torque); the previous
    /// torque was held.
    pub non_finite_torques: usize,
    /// Control steps the service answered with a hold (the previous torque was held).
    pub holds: usize,
    /// Control steps whose torque did not come in time (the previous torque was held).
    pub link_timeouts: usize,
    /// Control steps lost to a broken link (the previous torque was held).
    pub link_disconnects: usize,
    /// Controller step time, µs.
    pub controller_step_us: StepTimes,
    /// Simulator time per control period, µs (median).
    pub sim_period_us: f64,
    /// Simulated time over wall-clock time of the whole loop.
    pub realtime_factor: f64,
    /// Largest normal force of each sensor, N (for the record).
    pub peak_normal_force_n: Vec<(String, f64)>,
    /// Events the controller refused, with its reasons.
    pub refused_events: Vec<String>,
    /// Whether every threshold of the scenario holds.
    pub passed: bool,
    /// The thresholds that failed.
    pub failures: Vec<String>,
    /// How the loop was closed over the network, when it was (see [`LinkSummary`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkSummary>,
}

/// What a networked [`ControlLink`] reports of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LinkSummary {
    /// `lock_step` or `real_time`.
    pub mode: String,
    /// States published.
    pub states: u64,
    /// Torques received that answered their state in time and were applied.
    pub torques: u64,
    /// Holds received (the service could not control that state).
    pub holds: u64,
    /// Real-time: steps that applied the latest, older torque (its own came too late).
    pub stale_torque_steps: u64,
    /// Real-time: steps that applied the safe fallback (joint damping) because no valid
    /// torque was recent enough.
    pub fallback_steps: u64,
    /// Real-time: steps that blended the service's torque in after a fallback.
    pub blended_steps: u64,
    /// Real-time: runs restarted on a service that came back.
    pub resumes: u64,
    /// Steps without a matching diagnostics report (metrics skip them).
    pub missing_reports: u64,
    /// State published → its torque received, µs.
    pub round_trip_us: StepTimes,
    /// State published → received by the service (wall clocks; synchronised clocks only), µs.
    pub up_us: StepTimes,
    /// Torque published by the service → received (same caveat), µs.
    pub down_us: StepTimes,
    /// Control steps per second of wall-clock time over the whole loop.
    pub loop_hz: f64,
}

/// Where to write the per-step time series (JSON lines), if anywhere.
pub struct Series<'a>(pub Option<&'a mut dyn Write>);

/// One record of the time series.
#[derive(Serialize)]
struct Record<'a> {
    t: f64,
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

/// One row of `J_c` as the runner sees it after a control step.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RowReport {
    /// The contact's name.
    pub contact: String,
    /// Row within the contact.
    pub row: usize,
    /// Supporting (else force-controlled).
    pub supporting: bool,
    /// `f_f*`, or the predicted supporting force.
    pub force: f64,
    /// The measured force along the row.
    pub measured: Option<f64>,
    /// A force-controlled row holding its target after its ramp.
    pub held: bool,
}

/// What a control step gives the runner.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Joint torques (n), N·m.
    pub tau: Vec<f64>,
    /// The rows of `J_c`.
    pub rows: Vec<RowReport>,
    /// The COM as the controller sees it, m.
    pub com: [f64; 3],
    /// The COM task's position error (its axes), m.
    pub com_error: Option<f64>,
}

/// Why a [`ControlLink`] gave no torque for a step, or did not apply a change. Each kind is
/// counted apart in the [`Summary`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinkError {
    /// No answer came in time (a torque, a configuration reply).
    #[error("timeout: {0}")]
    Timeout(String),
    /// The service answered the state with a hold (it could not control it), with its reason.
    #[error("hold: {0}")]
    Hold(String),
    /// The controller refused the change or failed the step (in process: its
    /// `ControlError`; over the network: the service's reason).
    #[error("controller: {0}")]
    Control(String),
    /// The link to the controller is broken (a publication or a request failed, a reply
    /// could not be decoded).
    #[error("disconnected: {0}")]
    Disconnected(String),
}

/// A controller the runner closes the loop with: the in-process [`InProcess`], or a service
/// reached over the network.
pub trait ControlLink {
    /// Applies a configuration change at time `t`; an error says why it was refused.
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError>;
    /// One control step for the state `(q, v)` and the measured wrenches.
    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError>;

    /// Called after each control step `k` of `n`, with the torque about to be applied over
    /// the next period (before the sim advances): a networked link publishes its trace here.
    fn observe(&mut self, _sim: &Simulator, _k: usize, _n: usize, _t: f64, _tau: &[f64]) {}

    /// What the link reports of the run, if it is networked.
    fn summary(&self) -> Option<LinkSummary> {
        None
    }
}

/// The controller in the same process.
pub struct InProcess {
    ctrl: Controller,
    com_task: Option<String>,
    report: StepReport,
}

impl InProcess {
    /// The scenario's controller at the state `(q, v)`.
    pub fn new(
        scenario: &Scenario,
        model: &pfc_dynamics::Model,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Result<Self, SimError> {
        let ctrl = Controller::new(model.clone(), &scenario.stack, q, v, 0.0)
            .map_err(|e| SimError::Control(e.to_string()))?;
        let com_task = match &scenario.metrics.com_task {
            Some(name) => Some(name.clone()),
            None => ctrl
                .tasks()
                .iter()
                .find(|t| matches!(t.spec, pfc_service::task::TaskSpec::Com { .. }))
                .map(|t| t.name.clone()),
        };
        Ok(Self {
            ctrl,
            com_task,
            report: StepReport {
                tau: vec![0.0; model.nv - 6],
                ..StepReport::default()
            },
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }
}

impl ControlLink for InProcess {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        self.ctrl
            .apply(change, t)
            .map_err(|e| LinkError::Control(e.to_string()))
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        self.ctrl
            .step(t, q, v, wrenches)
            .map_err(|e| LinkError::Control(e.to_string()))?;
        let (ctrl, r) = (&self.ctrl, &mut self.report);
        let out = ctrl.output();
        r.tau.copy_from_slice(out.tau.as_slice());
        r.rows.resize_with(out.rows.len(), RowReport::default);
        for (dst, src) in r.rows.iter_mut().zip(&out.rows) {
            let name = &ctrl.contacts()[src.contact].name;
            if &dst.contact != name {
                dst.contact.clone_from(name);
            }
            dst.row = src.row;
            dst.supporting = src.supporting;
            dst.force = src.force;
            dst.measured = src.measured;
            dst.held = src.held;
        }
        let com = ctrl.data().com;
        r.com = [com.x, com.y, com.z];
        r.com_error = self
            .com_task
            .as_ref()
            .and_then(|n| ctrl.tasks().iter().position(|t| &t.name == n))
            .map(|i| out.task_errors[i]);
        Ok(&self.report)
    }
}

/// Runs `scenario` closed-loop with the controller in this process and returns its summary;
/// the per-step series goes to `series`.
pub fn run(scenario: &Scenario, series: Series<'_>) -> Result<Summary, SimError> {
    let (sim, q0, v0) = scenario.build()?;
    let mut link = InProcess::new(scenario, sim.model(), &q0, &v0)?;
    run_with(scenario, sim, &mut link, series)
}

/// Runs `scenario` closed-loop on `sim` (from [`Scenario::build`]) with any controller link,
/// in lock-step: each control step waits for the link's torques.
pub fn run_with(
    scenario: &Scenario,
    mut sim: Simulator,
    link: &mut dyn ControlLink,
    mut series: Series<'_>,
) -> Result<Summary, SimError> {
    let model = sim.model().clone();
    let mut events: Vec<_> = scenario.events.iter().collect();
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next_event = 0;
    let period = 1.0 / scenario.control_hz;
    let n_steps = (scenario.duration * scenario.control_hz).round() as usize;
    let sub = scenario.steps_per_control();
    let metrics = &scenario.metrics;
    let mut wrenches: Vec<ContactWrench> = sim
        .groups()
        .iter()
        .map(|g| ContactWrench {
            name: g.name.clone(),
            force: [0.0; 3],
            moment: [0.0; 3],
        })
        .collect();
    let normals: Vec<Vector3<f64>> = sim
        .groups()
        .iter()
        .map(|g| {
            let n = scenario
                .sensors
                .iter()
                .find(|s| s.name == g.name)
                .map(|s| s.normal)
                .unwrap_or([0.0, 0.0, 1.0]);
            Vector3::from(n).normalize()
        })
        .collect();
    let sole: Vec<bool> = sim
        .groups()
        .iter()
        .map(|g| scenario.sensors.iter().any(|s| s.name == g.name && s.sole))
        .collect();
    let jump_group: Vec<bool> = sim
        .groups()
        .iter()
        .map(|g| metrics.jump_sensors.is_empty() || metrics.jump_sensors.contains(&g.name))
        .collect();
    let foot_start: Vec<Vector3<f64>> = (0..sim.groups().len())
        .map(|g| group_position(&sim, g))
        .collect();

    let mut s = Summary {
        scenario: scenario.name.clone(),
        duration_s: scenario.duration,
        control_hz: scenario.control_hz,
        sim_dt_s: scenario.sim_dt,
        min_corner_force_n: f64::INFINITY,
        peak_normal_force_n: sim.groups().iter().map(|g| (g.name.clone(), 0.0)).collect(),
        ..Summary::default()
    };
    let (mut force_se, mut com_se, mut com_n) = (0.0, 0.0, 0usize);
    let mut prev_normal: Vec<Option<f64>> = vec![None; sim.groups().len()];
    let mut prev_tau: Option<Vec<f64>> = None;
    let mut tau = vec![0.0; model.nv - 6];
    let mut step_us = Vec::with_capacity(n_steps);
    let mut sim_us = Vec::with_capacity(n_steps);
    let mut held_since: Vec<(String, usize, f64)> = Vec::new();
    let mut supporting = vec![false; sim.groups().len()];
    let mut last = StepReport::default();
    let wall = Instant::now();
    for k in 0..n_steps {
        let t = k as f64 * period;
        while next_event < events.len() && events[next_event].t <= t + 1e-9 {
            if let Err(e) = link.apply(&events[next_event].change, t) {
                s.refused_events
                    .push(format!("t = {:.3} s: {e}", events[next_event].t));
            }
            next_event += 1;
        }
        for (g, w) in wrenches.iter_mut().enumerate() {
            let x = sim.wrench(g);
            w.force = [x[0], x[1], x[2]];
            w.moment = [x[3], x[4], x[5]];
        }
        let started = Instant::now();
        let result = link.step(t, sim.q(), sim.v(), &wrenches);
        let elapsed = started.elapsed().as_secs_f64() * 1e6;
        step_us.push(elapsed);
        let measuring = t >= metrics.settle_time;
        match result {
            Ok(report) => {
                tau.copy_from_slice(&report.tau);
                for (g, sup) in supporting.iter_mut().enumerate() {
                    let name = &sim.groups()[g].name;
                    *sup = report
                        .rows
                        .iter()
                        .any(|r| &r.contact == name && r.supporting);
                }
                if measuring {
                    // Force rows held after their ramp.
                    for info in report.rows.iter().filter(|r| !r.supporting) {
                        let name = &info.contact;
                        if !info.held {
                            held_since.retain(|(n, r, _)| !(n == name && *r == info.row));
                            continue;
                        }
                        let since = match held_since
                            .iter()
                            .find(|(n, r, _)| n == name && *r == info.row)
                        {
                            Some(&(_, _, since)) => since,
                            None => {
                                held_since.push((name.clone(), info.row, t));
                                t
                            }
                        };
                        if let (Some(m), true) = (info.measured, t >= since + metrics.force_settle)
                        {
                            force_se += (m - info.force).powi(2);
                            s.force_samples += 1;
                        }
                    }
                    if let Some(e) = report.com_error {
                        com_se += e * e;
                        com_n += 1;
                    }
                }
                if series.0.is_some() {
                    last.clone_from(report);
                }
            }
            Err(LinkError::Control(_)) => s.non_finite_torques += 1,
            Err(LinkError::Hold(_)) => s.holds += 1,
            Err(LinkError::Timeout(_)) => s.link_timeouts += 1,
            Err(LinkError::Disconnected(_)) => s.link_disconnects += 1,
        }
        if measuring {
            if let Some(prev) = &prev_tau {
                let jump = prev
                    .iter()
                    .zip(&tau)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                s.max_torque_jump_nm = s.max_torque_jump_nm.max(jump);
            }
            match &mut prev_tau {
                Some(p) => p.copy_from_slice(&tau),
                None => prev_tau = Some(tau.clone()),
            }
        }
        sim.set_torque(&tau)?;
        link.observe(&sim, k, n_steps, t, &tau);
        let started = Instant::now();
        sim.advance(sub)?;
        sim_us.push(started.elapsed().as_secs_f64() * 1e6);

        // Sensor metrics after the step.
        for g in 0..sim.groups().len() {
            let w = sim.wrench(g);
            let normal = normals[g].dot(&Vector3::new(w[0], w[1], w[2]));
            s.peak_normal_force_n[g].1 = s.peak_normal_force_n[g].1.max(normal);
            if measuring && jump_group[g] {
                if let Some(p) = prev_normal[g] {
                    s.max_force_jump_n = s.max_force_jump_n.max((normal - p).abs());
                }
            }
            prev_normal[g] = Some(normal);
            if measuring && sole[g] && supporting[g] {
                s.min_corner_force_n = s.min_corner_force_n.min(min_corner_force(&sim, g));
                let drift = group_position(&sim, g) - foot_start[g];
                s.max_foot_slip_mm = s
                    .max_foot_slip_mm
                    .max(1e3 * (drift.x.powi(2) + drift.y.powi(2)).sqrt());
            }
        }
        if let Some(w) = series.0.as_deref_mut() {
            let rec = Record {
                t,
                com: last.com,
                com_error: last.com_error.unwrap_or(0.0),
                tau: &tau,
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
                normal_forces: (0..sim.groups().len())
                    .map(|g| {
                        let w = sim.wrench(g);
                        (
                            sim.groups()[g].name.as_str(),
                            normals[g].dot(&Vector3::new(w[0], w[1], w[2])),
                        )
                    })
                    .collect(),
                min_corner_forces: (0..sim.groups().len())
                    .filter(|&g| sole[g])
                    .map(|g| (sim.groups()[g].name.as_str(), min_corner_force(&sim, g)))
                    .collect(),
                step_us: elapsed,
            };
            serde_json::to_writer(&mut *w, &rec).map_err(|e| SimError::Scenario(e.to_string()))?;
            w.write_all(b"\n")
                .map_err(|e| SimError::Scenario(e.to_string()))?;
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    s.steps = n_steps;
    s.force_rmse_n = if s.force_samples > 0 {
        (force_se / s.force_samples as f64).sqrt()
    } else {
        0.0
    };
    s.com_rmse_mm = if com_n > 0 {
        1e3 * (com_se / com_n as f64).sqrt()
    } else {
        0.0
    };
    if s.min_corner_force_n == f64::INFINITY {
        s.min_corner_force_n = 0.0;
    }
    s.controller_step_us = percentiles(&mut step_us);
    s.sim_period_us = percentiles(&mut sim_us).p50;
    s.realtime_factor = scenario.duration / wall_s;
    s.link = link.summary();
    judge(scenario, &mut s);
    Ok(s)
}

/// The smallest force (magnitude) on the points of sensor group `g`, N.
fn min_corner_force(sim: &Simulator, g: usize) -> f64 {
    let npl = sim.planes().len();
    sim.points()
        .iter()
        .enumerate()
        .filter(|(_, p)| p.group == g)
        .map(|(i, _)| {
            (0..npl)
                .map(|j| sim.pairs()[i * npl + j].force.norm())
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

fn group_position(sim: &Simulator, g: usize) -> Vector3<f64> {
    sim.point_position(&sim.groups()[g].reference)
}

/// The median, 99th percentile and largest of `x` (sorted in place).
pub fn percentiles(x: &mut [f64]) -> StepTimes {
    if x.is_empty() {
        return StepTimes::default();
    }
    x.sort_by(f64::total_cmp);
    let at = |p: f64| x[((x.len() - 1) as f64 * p).round() as usize];
    StepTimes {
        p50: at(0.5),
        p99: at(0.99),
        max: x[x.len() - 1],
    }
}

fn judge(scenario: &Scenario, s: &mut Summary) {
    let th = &scenario.metrics.thresholds;
    let mut fail = |ok: bool, what: String| {
        if !ok {
            s.failures.push(what);
        }
    };
    if let Some(x) = th.force_rmse_n {
        fail(
            s.force_samples > 0 && s.force_rmse_n <= x,
            format!("force RMSE {:.4} N > {x} N (or no samples)", s.force_rmse_n),
        );
    }
    if let Some(x) = th.com_rmse_mm {
        fail(
            s.com_rmse_mm <= x,
            format!("COM RMSE {:.4} mm > {x} mm", s.com_rmse_mm),
        );
    }
    if let Some(x) = th.max_force_jump_n {
        fail(
            s.max_force_jump_n <= x,
            format!("force jump {:.3} N > {x} N", s.max_force_jump_n),
        );
    }
    if let Some(x) = th.min_force_jump_n {
        fail(
            s.max_force_jump_n >= x,
            format!(
                "force jump {:.3} N < {x} N (the hard switch should jump)",
                s.max_force_jump_n
            ),
        );
    }
    if let Some(x) = th.min_corner_force_n {
        fail(
            s.min_corner_force_n >= x,
            format!(
                "a supporting sole corner carried {:.2} N < {x} N",
                s.min_corner_force_n
            ),
        );
    }
    if let Some(x) = th.max_foot_slip_mm {
        fail(
            s.max_foot_slip_mm <= x,
            format!(
                "a supporting foot slipped {:.3} mm > {x} mm",
                s.max_foot_slip_mm
            ),
        );
    }
    let (nf, refused) = (s.non_finite_torques, s.refused_events.len());
    fail(
        nf == 0,
        format!("{nf} control steps failed in the controller"),
    );
    let h = s.holds;
    fail(h == 0, format!("{h} control steps held by the service"));
    let lt = s.link_timeouts;
    fail(lt == 0, format!("{lt} control steps timed out"));
    let ld = s.link_disconnects;
    fail(ld == 0, format!("{ld} control steps lost to a broken link"));
    fail(refused == 0, format!("{refused} events refused"));
    s.passed = s.failures.is_empty();
}
