//! [`Metrics`]: what a run is measured on, gathered after each control step, after each
//! simulator period, and summed up at the finish.

use nalgebra::Vector3;

use super::lean::LeanTracker;
use super::link::{LinkError, RowReport, StepReport};
use super::rows::{pooled_held, rms, RowForces};
use super::summary::{judge, percentiles, LinkSummary, Summary};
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

/// The periods after a touch whose force jumps `max_force_jump_off_impact_n` leaves out, the
/// touch's own included: 20 ms at 1 kHz. A compliant contact's force jumps at a touch by its
/// damping times the approach speed, whatever the controller does, and may bounce: a hand
/// touching a wall at 6 mm/s jumped by 5.86 N, bounced once and settled within 20 periods (its
/// jumps down to 0.03 N). `wall`'s hand now closes in at 0.3 mm/s (0.35 N).
const IMPACT_PERIODS: usize = 20;

/// The run's metrics as they accumulate.
pub(super) struct Metrics<'a> {
    cfg: &'a MetricsConfig,
    sensors: Sensors,
    /// Groups whose normal-force jumps count.
    jump_group: Vec<bool>,
    /// Where each group's reference point started (for the slip).
    foot_start: Vec<Vector3<f64>>,
    /// Whether each group's contact supports, as of the last control step.
    supporting: Vec<bool>,
    /// Past the settling time.
    measuring: bool,
    /// The force-controlled rows' errors, whole and held.
    rows: RowForces,
    com_se: f64,
    com_n: usize,
    prev_normal: Vec<Option<f64>>,
    /// This period's normal force of each group (reused, not reallocated).
    normal: Vec<f64>,
    /// Periods left in the latest impact's window (see `IMPACT_PERIODS`).
    impact_left: usize,
    prev_tau: Option<Vec<f64>>,
    step_us: Vec<f64>,
    sim_us: Vec<f64>,
    lean: Option<LeanTracker>,
    /// The time of the last control step.
    t: f64,
    s: Summary,
}

impl<'a> Metrics<'a> {
    /// Metrics of `scenario` run on `sim` for `n_steps` control steps.
    pub fn new(scenario: &'a Scenario, sim: &Simulator, n_steps: usize) -> Self {
        let cfg = &scenario.metrics;
        let groups = sim.groups();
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
            rows: RowForces::new(cfg.force_settle),
            com_se: 0.0,
            com_n: 0,
            prev_normal: vec![None; groups.len()],
            normal: vec![0.0; groups.len()],
            impact_left: 0,
            prev_tau: None,
            step_us: Vec::with_capacity(n_steps),
            sim_us: Vec::with_capacity(n_steps),
            lean: cfg.lean.as_ref().map(LeanTracker::new),
            t: 0.0,
            s: Summary {
                scenario: scenario.name.clone(),
                duration_s: scenario.duration,
                control_hz: scenario.control_hz,
                sim_dt_s: scenario.sim_dt,
                steps: n_steps,
                min_corner_force_n: f64::INFINITY,
                peak_normal_force_n: groups.iter().map(|g| (g.name.clone(), 0.0)).collect(),
                max_force_jump_by_sensor_n: groups.iter().map(|g| (g.name.clone(), 0.0)).collect(),
                ..Summary::default()
            },
        }
    }

    /// Whether the scenario's lean (`metrics.lean`) has reached its limit.
    pub fn lean_reached(&self) -> bool {
        self.lean.as_ref().is_some_and(LeanTracker::reached)
    }

    /// Whether some sensor measured a normal force in the last period.
    pub fn supported(&self) -> bool {
        self.normal.iter().any(|&n| n > 0.0)
    }

    /// The run fell ([`super::Fall`]): it ends here, and its verdict says so.
    pub fn fell(&mut self, fall: super::Fall) {
        self.s.fall = Some(fall);
    }

    /// The sensor groups as the metrics read them.
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// The controller refused the change scheduled at `t`.
    pub fn refused(&mut self, t: f64, e: &LinkError) {
        self.s.refused_events.push(format!("t = {t:.3} s: {e}"));
    }

    /// After the control step at `t`, which took `step_us`: its result, and the torque
    /// that will be applied (the step's, or the previous one when the step failed).
    pub fn after_control(
        &mut self,
        sim: &Simulator,
        t: f64,
        result: Result<&StepReport, &LinkError>,
        tau: &[f64],
        step_us: f64,
    ) {
        self.step_us.push(step_us);
        self.t = t;
        self.measuring = t >= self.cfg.settle_time;
        match result {
            Ok(report) => self.report(sim, t, report),
            Err(LinkError::Control(_) | LinkError::Refused { .. }) => {
                self.s.non_finite_torques += 1
            }
            Err(LinkError::Hold { .. }) => self.s.holds += 1,
            Err(LinkError::Timeout { .. }) => self.s.link_timeouts += 1,
            Err(LinkError::Disconnected { .. }) => self.s.link_disconnects += 1,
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

    /// The rows and the COM error of a step's report.
    fn report(&mut self, sim: &Simulator, t: f64, report: &StepReport) {
        if report.clipped > 0 {
            self.s.clipped_steps += 1;
        }
        for (g, sup) in self.supporting.iter_mut().enumerate() {
            let name = &sim.groups()[g].name;
            *sup = report
                .rows
                .iter()
                .any(|r| &r.contact == name && r.supporting);
        }
        if let Some(lean) = &mut self.lean {
            lean.com(t, report.com);
        }
        if !self.measuring {
            return;
        }
        // Every force-controlled row, whole and held.
        let (groups, sensors) = (sim.groups(), &self.sensors);
        let group = |contact: &str| groups.iter().position(|g| g.name == contact);
        // The true force along a row the controller measured (it may be given noisy or
        // delayed wrenches): the controller's own formula on the sensor's true wrench.
        let true_force = |r: &RowReport| {
            r.measured?;
            let w = sim.wrench(group(&r.contact)?);
            let (d, b) = (r.direction, if r.row < 3 { 0 } else { 3 });
            Some(d[0] * w[b] + d[1] * w[b + 1] + d[2] * w[b + 2])
        };
        self.rows.add(
            t,
            &report.rows,
            |contact| group(contact).map(|g| sensors.normals[g]),
            true_force,
        );
        if let Some(e) = report.com_error {
            self.com_se += e * e;
            self.com_n += 1;
        }
    }

    /// After the simulator advanced one control period, which took `sim_us`: the sensors.
    pub fn after_step(&mut self, sim: &Simulator, sim_us: f64) {
        self.sim_us.push(sim_us);
        let s = &mut self.s;
        s.measured_periods += usize::from(self.measuring);
        // A touch (a sensor's normal force rising from zero) opens an impact window.
        let mut touched = false;
        for g in 0..sim.groups().len() {
            self.normal[g] = self.sensors.normal_force(sim, g);
            touched |= self.prev_normal[g].is_some_and(|p| p <= 0.0) && self.normal[g] > 0.0;
        }
        if touched {
            self.impact_left = IMPACT_PERIODS + 1;
        }
        self.impact_left = self.impact_left.saturating_sub(1);
        for g in 0..sim.groups().len() {
            let normal = self.normal[g];
            s.peak_normal_force_n[g].1 = s.peak_normal_force_n[g].1.max(normal);
            if let (true, Some(p)) = (self.measuring, self.prev_normal[g]) {
                let jump = (normal - p).abs();
                let by_sensor = &mut s.max_force_jump_by_sensor_n[g].1;
                *by_sensor = by_sensor.max(jump);
                if self.jump_group[g] {
                    s.max_force_jump_n = s.max_force_jump_n.max(jump);
                    if self.impact_left == 0 {
                        s.max_force_jump_off_impact_n = s.max_force_jump_off_impact_n.max(jump);
                    }
                }
            }
            self.prev_normal[g] = Some(normal);
            if self.measuring && self.sensors.sole[g] && self.supporting[g] {
                let corner = min_corner_force(sim, g);
                s.min_corner_force_n = s.min_corner_force_n.min(corner);
                if let Some(lean) = &mut self.lean {
                    lean.corner(self.t, &sim.groups()[g].name, corner);
                }
                let drift = group_position(sim, g) - self.foot_start[g];
                s.max_foot_slip_mm = s
                    .max_foot_slip_mm
                    .max(1e3 * (drift.x.powi(2) + drift.y.powi(2)).sqrt());
            }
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
        s.force_rows = self.rows.finish();
        (s.force_rmse_n, s.force_samples) = pooled_held(&s.force_rows, |_| true);
        (s.normal_force_rmse_n, s.normal_force_samples) = pooled_held(&s.force_rows, |r| r.normal);
        s.com_samples = self.com_n;
        s.com_rmse_mm = 1e3 * rms(self.com_se, self.com_n);
        if s.min_corner_force_n == f64::INFINITY {
            s.min_corner_force_n = 0.0;
        }
        s.controller_step_us = percentiles(&mut self.step_us);
        s.sim_period_us = percentiles(&mut self.sim_us).p50;
        s.realtime_factor = scenario.duration / wall_s;
        s.link = link;
        s.lean = self.lean.map(LeanTracker::finish);
        judge(scenario, &mut s);
        s
    }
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
