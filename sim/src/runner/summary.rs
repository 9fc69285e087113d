//! The run's [`Summary`] (what `--json` writes), what a networked link adds to it
//! ([`LinkSummary`]), and the verdict against the scenario's thresholds.

use serde::Serialize;

use super::metric_table::{self, ThresholdSet};
use super::rows::ForceRowSummary;
use crate::pacing::Pacing;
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

/// The exit status of a program that ran a scenario: 0 passed, 1 failed its thresholds, 3
/// fell (2 is an error: no run).
pub fn exit_code(s: &Summary) -> u8 {
    match (s.passed, &s.fall) {
        (_, Some(_)) => 3,
        (true, None) => 0,
        (false, None) => 1,
    }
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
    /// RMS error of the normal rows' measured force against `f_f*` over their held phases,
    /// N: the paper's force figure (one row, the wall's normal). See [`ForceRowSummary::normal`].
    pub normal_force_rmse_n: f64,
    /// Samples (row-steps) in `normal_force_rmse_n`.
    pub normal_force_samples: usize,
    /// RMS error of every force-controlled row's measured force against `f_f*`, pooled, over
    /// their held phases (a target reached after its ramp, `force_settle` passed), N.
    pub force_rmse_n: f64,
    /// Samples (row-steps, summed over rows) in `force_rmse_n`.
    pub force_samples: usize,
    /// Each force-controlled row's figures: over the whole time it is force-controlled, ramps
    /// included, and over its held phase.
    pub force_rows: Vec<ForceRowSummary>,
    /// RMS error of the COM task (its axes) over every control step after settling (every
    /// transition included), mm.
    pub com_rmse_mm: f64,
    /// Samples in the COM RMSE (control steps after settling with a COM task).
    pub com_samples: usize,
    /// Largest change of a sensor's measured normal force between two control steps, over
    /// the sensors of `metrics.jump_sensors` (default: all), after settling, N.
    pub max_force_jump_n: f64,
    /// The same for every sensor on its own, N.
    pub max_force_jump_by_sensor_n: Vec<(String, f64)>,
    /// `max_force_jump_n` leaving out impacts: the period a sensor's normal force rises from
    /// zero (a touch) and the 20 after it, on every sensor. What the controller and the link
    /// make jump, rather than the collision itself, N.
    pub max_force_jump_off_impact_n: f64,
    /// Simulator periods the sensor figures (jumps, corner forces, slips) were measured over
    /// (those after settling): a threshold on them fails with none.
    pub measured_periods: usize,
    /// Largest change of a joint torque between two control steps, N·m.
    pub max_torque_jump_nm: f64,
    /// Smallest force on a sole corner while its foot supports, N.
    pub min_corner_force_n: f64,
    /// Largest horizontal drift of a supporting foot's sensor frame, mm.
    pub max_foot_slip_mm: f64,
    /// How far the COM leaned before a limit (with `metrics.lean`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lean: Option<super::lean::Lean>,
    /// Control steps the controller failed (in process: no finite torque); the previous
    /// torque was held.
    pub non_finite_torques: usize,
    /// Control steps whose torque the controller clipped to its safety limits on some joint,
    /// so that τ was not eq. (2)'s. A scenario fails on any unless it allows clipping
    /// (`metrics.thresholds.allow_clipping`).
    pub clipped_steps: usize,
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
    /// The run fell, when it did: it ended there ([`super::Fall`]), and failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fall: Option<super::Fall>,
    /// How the loop was closed over the network, when it was (see [`LinkSummary`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkSummary>,
}

/// What a networked [`ControlLink`] reports of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LinkSummary {
    /// How the run was paced (written `lock_step` or `real_time`).
    pub mode: Pacing,
    /// States published.
    pub states: u64,
    /// Torques received that answered their state in time and were applied.
    pub torques: u64,
    /// Holds received (the service could not control that state).
    pub holds: u64,
    /// Real-time: steps that applied the latest, older torque (its own came too late, and
    /// the older one answers a state at most `max_age` periods back).
    pub stale_torque_steps: u64,
    /// Real-time: the oldest torque that stood in, in periods behind its step.
    pub max_stale_periods: u64,
    /// Real-time: steps the service did not serve (no valid torque within `max_age`
    /// periods, or a hold): the latest torque blended out into the safe fallback (joint
    /// damping), then the fallback alone: `blended_out_steps + damping_steps`.
    pub fallback_steps: u64,
    /// Real-time: of the fallback steps, those that blended the latest torque out.
    pub blended_out_steps: u64,
    /// Real-time: steps that applied the fallback alone.
    pub damping_steps: u64,
    /// Real-time: steps that blended the service's torque back in after a fallback.
    pub blended_steps: u64,
    /// Real-time: runs restarted on a service that came back.
    pub resumes: u64,
    /// Steps without a matching diagnostics report (metrics skip them).
    pub missing_reports: u64,
    /// State published → its torque received, µs.
    pub round_trip_us: StepTimes,
    /// The round trip stage by stage, µs (the wall-clock stages need synchronised clocks):
    /// the sim encodes the state (`encode_us`) and puts it (`publish_us`, the call's
    /// duration); `up_us` is the sim's stamp, taken before the encode, to the service's
    /// callback; `service_us` the callback to the torque's stamp (decode, checks, the
    /// step `step_us`, the certificate); `down_us` the stamp to the sim's callback (the
    /// service encodes and puts the torque, zenoh carries it); the sim's callback decodes it
    /// (`decode_us`) and hands it to the sim's thread (`handoff_us`, until it has it).
    pub up_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub down_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub encode_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub publish_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub service_us: StepTimes,
    /// See [`LinkSummary::up_us`] (from the diagnostics).
    pub step_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub decode_us: StepTimes,
    /// See [`LinkSummary::up_us`].
    pub handoff_us: StepTimes,
    /// Real time: how late the sim's thread woke for its step (after the period's start it
    /// slept until), µs; the round trip's budget is the deadline less this.
    pub wake_late_us: StepTimes,
    /// Control steps per second of wall-clock time over the whole loop.
    pub loop_hz: f64,
    /// Real time: what kept the CPUs awake, if anything (`pfc_realtime::keep_awake`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub keep_awake: Option<String>,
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

/// The verdict on `s`: its figures against the scenario's pass thresholds and the regression
/// guard that applies ([`ThresholdSet::guard_of`]: the real-time one for a run paced on the
/// wall clock), by the [metric table](super::metric_table); then every step served (none
/// failed, held, timed out or lost, none clipped unless the scenario allows it) and every
/// event accepted.
pub(super) fn judge(scenario: &Scenario, s: &mut Summary) {
    let m = &scenario.metrics;
    let mut failures = Vec::new();
    for set in [ThresholdSet::Paper, ThresholdSet::guard_of(s)] {
        if let Some(th) = set.of(m) {
            failures.extend(metric_table::failures(th, s, set.label()));
        }
    }
    s.failures = failures;
    let allow_clipping = m.thresholds.allow_clipping;
    let mut fail = |ok: bool, what: String| {
        if !ok {
            s.failures.push(what);
        }
    };
    let c = s.clipped_steps;
    fail(
        c == 0 || allow_clipping,
        format!(
            "{c} control steps applied a clipped torque (τ is not eq. (2)'s; the scenario does \
             not allow clipping)"
        ),
    );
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
    if let Some(f) = &s.fall {
        let line = format!("fell at t = {:.3} s: {}", f.t, f.why);
        s.failures.insert(0, line);
    }
    s.passed = s.failures.is_empty();
}
