//! The summary as a table for people: each figure beside its threshold and the paper's
//! figure, per row and per phase (`pfc-scenario` and `pfc demo` print it).

use super::summary::{PhaseMetrics, Summary};
use crate::scenario::Scenario;

/// The summary of a run of `scenario` as a table.
pub fn table(scenario: &Scenario, s: &Summary) -> String {
    let th = &scenario.metrics.thresholds;
    let paper = &scenario.metrics.paper;
    let le = |x: Option<f64>| x.map_or(String::new(), |x| format!("<= {x}"));
    let ge = |x: Option<f64>| x.map_or(String::new(), |x| format!(">= {x}"));
    let opt = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x}"));
    // (metric, value, threshold, paper)
    let mut rows: Vec<[String; 4]> = Vec::new();
    let row = s.normal_row.as_deref().unwrap_or("none");
    if s.normal_row.is_some() {
        rows.push([
            format!("force RMSE (N), {row}, force-controlled"),
            format!("{:.5} ({} steps)", s.force_rmse_n, s.force_samples),
            le(th.force_rmse_n),
            opt(paper.force_rmse_n),
        ]);
        rows.push([
            format!("force RMSE (N), {row}, held"),
            format!(
                "{:.5} ({} steps)",
                s.held_force_rmse_n, s.held_force_samples
            ),
            le(th.held_force_rmse_n),
            String::new(),
        ]);
    }
    let phase = |p: &PhaseMetrics| {
        if p.samples == 0 {
            "-".to_string()
        } else {
            format!("{:.5}", p.rmse)
        }
    };
    for r in &s.rows {
        rows.push([
            format!(
                "  {} row {} RMSE all / ramp / held ({})",
                r.contact, r.row, r.unit
            ),
            format!(
                "{} / {} / {}",
                phase(&r.force_controlled),
                phase(&r.ramp),
                phase(&r.held)
            ),
            le(th.max_row_rmse),
            String::new(),
        ]);
    }
    rows.push([
        "COM RMSE (mm), after settling".into(),
        format!("{:.5} ({} steps)", s.com_rmse_mm, s.com_samples),
        le(th.com_rmse_mm),
        opt(paper.com_rmse_mm),
    ]);
    rows.push([
        "largest force jump per step (N)".into(),
        format!("{:.3}", s.max_force_jump_n),
        match (th.max_force_jump_n, th.min_force_jump_n) {
            (Some(x), _) => format!("<= {x}"),
            (None, x) => ge(x),
        },
        String::new(),
    ]);
    for (name, j) in &s.force_jumps_n {
        rows.push([
            format!("  force jump per step, {name} (N)"),
            format!("{j:.3}"),
            String::new(),
            String::new(),
        ]);
    }
    rows.push([
        "smallest sole-corner force (N)".into(),
        format!("{:.2}", s.min_corner_force_n),
        ge(th.min_corner_force_n),
        String::new(),
    ]);
    rows.push([
        "largest foot slip (mm)".into(),
        format!("{:.3}", s.max_foot_slip_mm),
        le(th.max_foot_slip_mm),
        String::new(),
    ]);
    rows.push([
        "largest torque jump per step (N m)".into(),
        format!("{:.3}", s.max_torque_jump_nm),
        le(th.max_torque_jump_nm),
        String::new(),
    ]);
    rows.push([
        "steps with a clipped torque".into(),
        s.clipped_steps.to_string(),
        if scenario.metrics.allow_clipping {
            "allowed".into()
        } else {
            "0".into()
        },
        String::new(),
    ]);
    rows.push([
        "failed steps: controller / holds / timeouts / link".into(),
        format!(
            "{} / {} / {} / {}",
            s.non_finite_torques, s.holds, s.link_timeouts, s.link_disconnects
        ),
        "0".into(),
        String::new(),
    ]);
    if let Some(l) = &s.link {
        let info =
            |name: &str, value: String| [name.to_string(), value, String::new(), String::new()];
        rows.extend([
            info(
                "state -> torque round trip p50 / p99 (us)",
                format!("{:.0} / {:.0}", l.round_trip_us.p50, l.round_trip_us.p99),
            ),
            info(
                "one way up / down p50 (us)",
                format!("{:.0} / {:.0}", l.up_us.p50, l.down_us.p50),
            ),
            info("loop rate (Hz)", format!("{:.0}", l.loop_hz)),
            info(
                "holds / stale torques / fallback steps",
                format!(
                    "{} / {} / {}",
                    l.holds, l.stale_torque_steps, l.fallback_steps
                ),
            ),
        ]);
    }
    let width = |k: usize| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0);
    let (w0, w1, w2) = (width(0), width(1).max(5), width(2).max(9));
    let mode = s.link.as_ref().map_or("in process", |l| l.mode.as_str());
    let mut out = format!(
        "\n{}: {} ({}, {} steps, {:.1} s simulated, real-time factor {:.1})\n",
        s.scenario,
        if s.passed { "PASSED" } else { "FAILED" },
        mode.replace('_', "-"),
        s.steps,
        s.duration_s,
        s.realtime_factor
    );
    let pad = |x: &str, w: usize| format!("{x}{}", " ".repeat(w.saturating_sub(x.chars().count())));
    out += &format!(
        "  {}  {}  {}  paper\n",
        pad("metric", w0),
        pad("value", w1),
        pad("threshold", w2)
    );
    for [name, value, threshold, paper] in &rows {
        out += &format!(
            "  {}  {}  {}  {paper}\n",
            pad(name, w0),
            pad(value, w1),
            pad(threshold, w2)
        );
    }
    for f in &s.failures {
        out += &format!("  FAILED: {f}\n");
    }
    for e in &s.refused_events {
        out += &format!("  refused event: {e}\n");
    }
    out
}
