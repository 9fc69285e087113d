//! [`Metrics`]: what a run is measured on, gathered after each control step, after each
//! simulator period, and summed up at the finish.

use nalgebra::Vector3;

use super::link::{LinkError, StepReport};
use super::summary::{judge, percentiles, LinkSummary, PhaseMetrics, RowMetrics, Summary};
use crate::scenario::{MetricsConfig, Scenario};
use crate::simulator::Simulator;

/// How the runner reads the sensor groups: each one's normal (for its normal force) and
/// whether its points are sole corners.
pub(super) struct Sensors {
    /// The unit normal of each group.
    pub normals: Vec<Vector3<f64>>,
    /// Whether each group is a sole.
    pub sole: Vec<bool>,
}

impl Sensors {
    pub fn new(scenario: &Scenario, sim: &Simulator) -> Self {
        let config = |name: &str| scenario.sensors.iter().find(|s| s.name == name);
        let groups = sim.groups();
        Self {
            normals: groups
                .iter()
                .map(|g| {
                    let n = config(&g.name).map(|s| s.normal).unwrap_or([0.0, 0.0, 1.0]);
                    Vector3::from(n).normalize()
                })
                .collect(),
            sole: groups
                .iter()
                .map(|g| config(&g.name).is_some_and(|s| s.sole))
                .collect(),
        }
    }

    /// The normal force measured by group `g`, N.
    pub fn normal_force(&self, sim: &Simulator, g: usize) -> f64 {
        let w = sim.wrench(g);
        self.normals[g].dot(&Vector3::new(w[0], w[1], w[2]))
    }
}

/// A sum of squared errors.
#[derive(Clone, Copy, Debug, Default)]
struct Errors {
    n: usize,
    se: f64,
    max: f64,
}

impl Errors {
    fn add(&mut self, e: f64) {
        self.n += 1;
        self.se += e * e;
        self.max = self.max.max(e.abs());
    }

    fn rms(&self) -> f64 {
        if self.n > 0 {
            (self.se / self.n as f64).sqrt()
        } else {
            0.0
        }
    }

    fn phase(&self) -> PhaseMetrics {
        PhaseMetrics {
            samples: self.n,
            rmse: self.rms(),
            max_error: self.max,
        }
    }
}

/// A force-controlled row's errors by phase, and since when it holds its target.
struct RowErrors {
    contact: String,
    row: usize,
    held_since: Option<f64>,
    whole: Errors,
    ramp: Errors,
    held: Errors,
}

/// The normal row of `metrics.normal_row`, measured on the plant's true force.
struct NormalRow {
    contact: String,
    row: usize,
    /// Its sensor group.
    group: usize,
    held_since: Option<f64>,
    whole: Errors,
    held: Errors,
}

/// The run's metrics as they accumulate.
pub(super) struct Metrics<'a> {
    cfg: &'a MetricsConfig,
    sensors: Sensors,
    /// Groups whose normal-force jumps are judged.
    jump_group: Vec<bool>,
    /// Where each group's reference point started (for the slip).
    foot_start: Vec<Vector3<f64>>,
    /// Whether each group's contact supports, as of the last control step.
    supporting: Vec<bool>,
    /// Past the settling time.
    measuring: bool,
    rows: Vec<RowErrors>,
    normal: Option<NormalRow>,
    com: Errors,
    jumps: Vec<f64>,
    prev_normal: Vec<Option<f64>>,
    prev_tau: Option<Vec<f64>>,
    step_us: Vec<f64>,
    sim_us: Vec<f64>,
    s: Summary,
}

impl<'a> Metrics<'a> {
    /// Metrics of `scenario` run on `sim` for `n_steps` control steps.
    pub fn new(scenario: &'a Scenario, sim: &Simulator, n_steps: usize) -> Self {
        let cfg = &scenario.metrics;
        let groups = sim.groups();
        let normal = cfg.normal_row.as_ref().and_then(|r| {
            Some(NormalRow {
                contact: r.contact.clone(),
                row: r.row,
                group: groups.iter().position(|g| g.name == r.contact)?,
                held_since: None,
                whole: Errors::default(),
                held: Errors::default(),
            })
        });
        Self {
            cfg,
            sensors: Sensors::new(scenario, sim),
            jump_group: groups
                .iter()
                .map(|g| cfg.jump_sensors.is_empty() || cfg.jump_sensors.contains(&g.name))
                .collect(),
            foot_start: (0..groups.len()).map(|g| group_position(sim, g)).collect(),
            supporting: vec![false; groups.len()],
            measuring: false,
            rows: Vec::new(),
            normal,
            com: Errors::default(),
            jumps: vec![0.0; groups.len()],
            prev_normal: vec![None; groups.len()],
            prev_tau: None,
            step_us: Vec::with_capacity(n_steps),
            sim_us: Vec::with_capacity(n_steps),
            s: Summary {
                scenario: scenario.name.clone(),
                duration_s: scenario.duration,
                control_hz: scenario.control_hz,
                sim_dt_s: scenario.sim_dt,
                steps: n_steps,
                normal_row: cfg
                    .normal_row
                    .as_ref()
                    .map(|r| format!("{} row {}", r.contact, r.row)),
                min_corner_force_n: f64::INFINITY,
                peak_normal_force_n: groups.iter().map(|g| (g.name.clone(), 0.0)).collect(),
                ..Summary::default()
            },
        }
    }

    /// The sensor groups as the metrics read them.
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// The controller refused the change scheduled at `t`.
    pub fn refused(&mut self, t: f64, e: &LinkError) {
        self.s.refused_events.push(format!("t = {t:.3} s: {e}"));
    }

    /// After the control step at `t` on the state `sim` is in, which took `step_us`: its
    /// result, and the torque that will be applied (the step's, or the previous one when
    /// the step failed).
    pub fn after_control(
        &mut self,
        sim: &Simulator,
        t: f64,
        result: Result<&StepReport, &LinkError>,
        tau: &[f64],
        step_us: f64,
    ) {
        self.step_us.push(step_us);
        self.measuring = t >= self.cfg.settle_time;
        if self.measuring {
            self.s.measured_steps += 1;
        }
        match result {
            Ok(report) => self.report(sim, t, report),
            Err(LinkError::Control(_)) => self.s.non_finite_torques += 1,
            Err(LinkError::Hold(_)) => self.s.holds += 1,
            Err(LinkError::Timeout(_)) => self.s.link_timeouts += 1,
            Err(LinkError::Disconnected(_)) => self.s.link_disconnects += 1,
        }
        if self.measuring {
            if let Some(prev) = &self.prev_tau {
                let jump = prev
                    .iter()
                    .zip(tau)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                self.s.max_torque_jump_nm = self.s.max_torque_jump_nm.max(jump);
            }
            match &mut self.prev_tau {
                Some(p) => p.copy_from_slice(tau),
                None => self.prev_tau = Some(tau.to_vec()),
            }
        }
    }

    /// The rows, the clipping and the COM error of a step's report.
    fn report(&mut self, sim: &Simulator, t: f64, report: &StepReport) {
        for (g, sup) in self.supporting.iter_mut().enumerate() {
            let name = &sim.groups()[g].name;
            *sup = report
                .rows
                .iter()
                .any(|r| &r.contact == name && r.supporting);
        }
        if report.clipped > 0 {
            self.s.clipped_steps += 1;
        }
        if !self.measuring {
            return;
        }
        let settle = self.cfg.force_settle;
        // Past its ramp (and `force_settle` after): the row holds its target.
        let held = |since: &mut Option<f64>, held: bool| {
            if !held {
                *since = None;
                return false;
            }
            t >= *since.get_or_insert(t) + settle
        };
        for info in report.rows.iter().filter(|r| !r.supporting) {
            let k = match self
                .rows
                .iter()
                .position(|r| r.contact == info.contact && r.row == info.row)
            {
                Some(k) => k,
                None => {
                    self.rows.push(RowErrors {
                        contact: info.contact.clone(),
                        row: info.row,
                        held_since: None,
                        whole: Errors::default(),
                        ramp: Errors::default(),
                        held: Errors::default(),
                    });
                    self.rows.len() - 1
                }
            };
            let r = &mut self.rows[k];
            let is_held = held(&mut r.held_since, info.held);
            if let Some(m) = info.measured {
                let e = m - info.force;
                r.whole.add(e);
                if is_held {
                    r.held.add(e);
                } else {
                    r.ramp.add(e);
                }
            }
        }
        // The rows no longer force-controlled start a new held phase when they are again.
        for r in &mut self.rows {
            if !report
                .rows
                .iter()
                .any(|i| !i.supporting && i.contact == r.contact && i.row == r.row)
            {
                r.held_since = None;
            }
        }
        if let Some(n) = &mut self.normal {
            let row = report
                .rows
                .iter()
                .find(|i| !i.supporting && i.contact == n.contact && i.row == n.row);
            match row {
                Some(info) => {
                    let e = self.sensors.normal_force(sim, n.group) - info.force;
                    n.whole.add(e);
                    if held(&mut n.held_since, info.held) {
                        n.held.add(e);
                    }
                }
                None => n.held_since = None,
            }
        }
        if let Some(e) = report.com_error {
            self.com.add(e);
        }
    }

    /// After the simulator advanced one control period, which took `sim_us`: the sensors.
    pub fn after_step(&mut self, sim: &Simulator, sim_us: f64) {
        self.sim_us.push(sim_us);
        let s = &mut self.s;
        let mut supported = false;
        for g in 0..sim.groups().len() {
            let normal = self.sensors.normal_force(sim, g);
            s.peak_normal_force_n[g].1 = s.peak_normal_force_n[g].1.max(normal);
            if self.measuring {
                if let Some(p) = self.prev_normal[g] {
                    self.jumps[g] = self.jumps[g].max((normal - p).abs());
                }
            }
            self.prev_normal[g] = Some(normal);
            if self.measuring && self.sensors.sole[g] && self.supporting[g] {
                supported = true;
                s.min_corner_force_n = s.min_corner_force_n.min(min_corner_force(sim, g));
                let drift = group_position(sim, g) - self.foot_start[g];
                s.max_foot_slip_mm = s
                    .max_foot_slip_mm
                    .max(1e3 * (drift.x.powi(2) + drift.y.powi(2)).sqrt());
            }
        }
        if supported {
            s.support_samples += 1;
        }
    }

    /// The summary of the run, which took `wall_s` of wall-clock time, judged against the
    /// scenario's thresholds.
    pub fn finish(
        mut self,
        scenario: &Scenario,
        wall_s: f64,
        link: Option<LinkSummary>,
    ) -> Summary {
        let mut s = self.s;
        if let Some(n) = &self.normal {
            (s.force_rmse_n, s.force_samples) = (n.whole.rms(), n.whole.n);
            (s.held_force_rmse_n, s.held_force_samples) = (n.held.rms(), n.held.n);
        }
        s.rows = self
            .rows
            .iter()
            .map(|r| RowMetrics {
                contact: r.contact.clone(),
                row: r.row,
                unit: if r.row < 3 { "N" } else { "N m" },
                force_controlled: r.whole.phase(),
                ramp: r.ramp.phase(),
                held: r.held.phase(),
            })
            .collect();
        (s.com_rmse_mm, s.com_samples) = (1e3 * self.com.rms(), self.com.n);
        s.force_jumps_n = sim_names(&s.peak_normal_force_n)
            .zip(&self.jumps)
            .map(|(n, &j)| (n.to_string(), j))
            .collect();
        s.max_force_jump_n = self
            .jumps
            .iter()
            .zip(&self.jump_group)
            .filter(|&(_, &judged)| judged)
            .map(|(&j, _)| j)
            .fold(0.0, f64::max);
        if s.min_corner_force_n == f64::INFINITY {
            s.min_corner_force_n = 0.0;
        }
        s.controller_step_us = percentiles(&mut self.step_us);
        s.sim_period_us = percentiles(&mut self.sim_us).p50;
        s.realtime_factor = scenario.duration / wall_s;
        s.link = link;
        judge(scenario, &mut s);
        s
    }
}

/// The sensor names, in group order.
fn sim_names(peaks: &[(String, f64)]) -> impl Iterator<Item = &str> {
    peaks.iter().map(|(n, _)| n.as_str())
}

/// The smallest force (magnitude) on the points of sensor group `g`, N.
pub(super) fn min_corner_force(sim: &Simulator, g: usize) -> f64 {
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
