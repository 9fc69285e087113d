//! The run's [`Summary`] (what `--json` writes), what a networked link adds to it
//! ([`LinkSummary`]), and the verdict against the scenario's thresholds.

use serde::Serialize;

use crate::scenario::Scenario;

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
    /// Control steps after settling (`metrics.settle_time`), which the metrics are taken on.
    pub measured_steps: usize,
    /// The row the paper's figure is for (`metrics.normal_row`), e.g. `r_hand row 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_row: Option<String>,
    /// The paper's figure: RMS error of the normal row's true force (the plant's sensor,
    /// along its normal) against `f_f*` (during a ramp, the ramp's reference) over the whole
    /// time the row is force-controlled, ramps included, N.
    pub force_rmse_n: f64,
    /// Control steps in the force RMSE.
    pub force_samples: usize,
    /// The same over the row's held phase (its target reached, `force_settle` after), N.
    pub held_force_rmse_n: f64,
    /// Control steps in the held force RMSE.
    pub held_force_samples: usize,
    /// Every force-controlled row, per phase (against the force the controller measured).
    pub rows: Vec<RowMetrics>,
    /// RMS error of the COM task (its axes) over the whole run after settling, mm.
    pub com_rmse_mm: f64,
    /// Control steps in the COM RMSE.
    pub com_samples: usize,
    /// Largest change of the normal force between two control steps over the jump sensors
    /// (`metrics.jump_sensors`, default all), N.
    pub max_force_jump_n: f64,
    /// The same per sensor, every sensor, N.
    pub force_jumps_n: Vec<(String, f64)>,
    /// Largest change of a joint torque between two control steps, N·m.
    pub max_torque_jump_nm: f64,
    /// Smallest force on a sole corner while its foot supports, N.
    pub min_corner_force_n: f64,
    /// Largest horizontal drift of a supporting foot's sensor frame, mm.
    pub max_foot_slip_mm: f64,
    /// Control periods with a supporting sole (samples of the corner force and the slip).
    pub support_samples: usize,
    /// Control steps whose torque was clipped to a limit on some joint (so not eq. (2)'s).
    pub clipped_steps: usize,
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

/// One force-controlled row's errors, per phase.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RowMetrics {
    /// The contact.
    pub contact: String,
    /// The row within the contact (a surface's rows 3–6 are moments).
    pub row: usize,
    /// `N` (a force row) or `N m` (a moment row).
    pub unit: &'static str,
    /// The whole time the row was force-controlled, ramps included.
    pub force_controlled: PhaseMetrics,
    /// While its reference ramped (making, breaking, a new target).
    pub ramp: PhaseMetrics,
    /// While it held its target (`force_settle` after its ramp).
    pub held: PhaseMetrics,
}

/// A row's error over a phase: measured force against `f_f*`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PhaseMetrics {
    /// Control steps.
    pub samples: usize,
    /// RMS error.
    pub rmse: f64,
    /// Largest error.
    pub max_error: f64,
}

/// What a networked [`ControlLink`](super::ControlLink) reports of a run.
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

pub(super) fn judge(scenario: &Scenario, s: &mut Summary) {
    let metrics = &scenario.metrics;
    let th = &metrics.thresholds;
    let mut failures = Vec::new();
    let mut check = |x: Option<f64>, samples: usize, ok: &dyn Fn(f64) -> bool, what: String| {
        if let Some(x) = x {
            if samples == 0 {
                failures.push(format!("{what}: no samples"));
            } else if !ok(x) {
                failures.push(what);
            }
        }
    };
    let row = s.normal_row.as_deref().unwrap_or("no normal row");
    check(
        th.force_rmse_n,
        s.force_samples,
        &|x| s.force_rmse_n <= x,
        format!(
            "force RMSE ({row}) {:.5} N > {} N",
            s.force_rmse_n,
            th.force_rmse_n.unwrap_or(0.0)
        ),
    );
    check(
        th.held_force_rmse_n,
        s.held_force_samples,
        &|x| s.held_force_rmse_n <= x,
        format!(
            "held force RMSE ({row}) {:.5} N > {} N",
            s.held_force_rmse_n,
            th.held_force_rmse_n.unwrap_or(0.0)
        ),
    );
    let worst = s
        .rows
        .iter()
        .filter(|r| r.force_controlled.samples > 0)
        .max_by(|a, b| a.force_controlled.rmse.total_cmp(&b.force_controlled.rmse));
    check(
        th.max_row_rmse,
        worst.map_or(0, |r| r.force_controlled.samples),
        &|x| worst.is_some_and(|r| r.force_controlled.rmse <= x),
        match worst {
            Some(r) => format!(
                "{} row {} RMSE {:.5} {} > {}",
                r.contact,
                r.row,
                r.force_controlled.rmse,
                r.unit,
                th.max_row_rmse.unwrap_or(0.0)
            ),
            None => "the force-controlled rows' RMSE".into(),
        },
    );
    check(
        th.com_rmse_mm,
        s.com_samples,
        &|x| s.com_rmse_mm <= x,
        format!(
            "COM RMSE {:.5} mm > {} mm",
            s.com_rmse_mm,
            th.com_rmse_mm.unwrap_or(0.0)
        ),
    );
    let changes = s.measured_steps.saturating_sub(1);
    let jump_samples = changes * usize::from(!s.force_jumps_n.is_empty());
    check(
        th.max_force_jump_n,
        jump_samples,
        &|x| s.max_force_jump_n <= x,
        format!(
            "force jump {:.3} N > {} N",
            s.max_force_jump_n,
            th.max_force_jump_n.unwrap_or(0.0)
        ),
    );
    check(
        th.min_force_jump_n,
        jump_samples,
        &|x| s.max_force_jump_n >= x,
        format!(
            "force jump {:.3} N < {} N (the hard switch should jump)",
            s.max_force_jump_n,
            th.min_force_jump_n.unwrap_or(0.0)
        ),
    );
    check(
        th.max_torque_jump_nm,
        changes,
        &|x| s.max_torque_jump_nm <= x,
        format!(
            "torque jump {:.3} N m > {} N m",
            s.max_torque_jump_nm,
            th.max_torque_jump_nm.unwrap_or(0.0)
        ),
    );
    check(
        th.min_corner_force_n,
        s.support_samples,
        &|x| s.min_corner_force_n >= x,
        format!(
            "a supporting sole corner carried {:.2} N < {} N",
            s.min_corner_force_n,
            th.min_corner_force_n.unwrap_or(0.0)
        ),
    );
    check(
        th.max_foot_slip_mm,
        s.support_samples,
        &|x| s.max_foot_slip_mm <= x,
        format!(
            "a supporting foot slipped {:.3} mm > {} mm",
            s.max_foot_slip_mm,
            th.max_foot_slip_mm.unwrap_or(0.0)
        ),
    );
    let mut count = |n: usize, what: &str| {
        if n > 0 {
            failures.push(format!("{n} {what}"));
        }
    };
    if !metrics.allow_clipping {
        count(s.clipped_steps, "control steps with a clipped torque");
    }
    count(
        s.non_finite_torques,
        "control steps failed in the controller",
    );
    count(s.holds, "control steps held by the service");
    count(s.link_timeouts, "control steps timed out");
    count(s.link_disconnects, "control steps lost to a broken link");
    count(s.refused_events.len(), "events refused");
    s.failures = failures;
    s.passed = s.failures.is_empty();
}
