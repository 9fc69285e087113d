//! `pfc demo <scenario>`: the service and the sim as two Zenoh sessions over loopback tcp in
//! one command (no router, nothing to set up), the scenario run in lock-step, its progress on
//! the terminal, its summary as a table (and as JSON with `--json FILE`).
//!
//! The service is the real node ([`DemoService`]: [`pfc_service::node::start`]) listening on
//! a free port of 127.0.0.1; the sim is the real [`ZenohLink`] connecting to it. They share
//! nothing but the network, exactly as two processes would.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use pfc_realtime::RealTimeCli;
use pfc_sim::node::{Pacing, RealTime, RunProgress, ZenohLink};
use pfc_sim::runner::{run_with, Series, Summary, ThresholdSet, METRICS};
use pfc_sim::scenario::{Scenario, Thresholds};

use crate::DemoService;

/// `pfc demo` arguments.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// A built-in scenario (`wall`, `switch`, `switch_hard`) or a scenario file.
    pub scenario: String,
    /// Write the summary as JSON to this file (the fields of `pfc-scenario --json`).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Run on the wall clock instead of lock-step (a late torque is replaced by the latest
    /// one; a gap over 20 ms blends into joint damping).
    #[arg(long)]
    pub real_time: bool,
    /// The real-time flags: `--priority` for the loop's threads (the sim's, the service's
    /// and zenoh's) and the CPUs kept awake, for a `--real-time` run; zenoh's low-latency
    /// transport between the service and the sim.
    #[command(flatten)]
    pub realtime: RealTimeCli,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
    // --- Rerun (`crate::record`): record the run.
    /// Save the run as a Rerun recording (open it with `rerun FILE`).
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Stream the run live to a Rerun viewer: the one listening on this machine, or a new one
    /// (the `rerun` binary on PATH, from `pip install rerun-sdk==0.36.3`).
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub viewer: bool,
    // --- end Rerun.
}

/// Runs `scenario` against a fresh [`DemoService`] over Zenoh and returns its summary;
/// `on_progress` is called about ten times a second while it runs.
pub fn run_scenario(
    scenario: &Scenario,
    pacing: Pacing,
    on_progress: impl FnMut(&RunProgress),
) -> anyhow::Result<Summary> {
    run_scenario_recorded(scenario, pacing, true, None, on_progress).map(|(s, _)| s)
}

// --- Rerun (`crate::record`): a recording on a session of its own, connected to the
// service (diagnostics) and listened to by the sim (scene, traces, events).
/// Where to record a demo run, and how.
#[cfg(feature = "rerun")]
pub type DemoRecord = (crate::record::Sink, crate::record::RecordOptions);
/// Recording needs the `rerun` feature.
#[cfg(not(feature = "rerun"))]
pub type DemoRecord = std::convert::Infallible;
/// What a recording took in.
#[cfg(feature = "rerun")]
pub type DemoRecordSummary = crate::record::RecordSummary;
/// Recording needs the `rerun` feature.
#[cfg(not(feature = "rerun"))]
pub type DemoRecordSummary = std::convert::Infallible;
// --- end Rerun.

/// [`run_scenario`], recorded into Rerun when `record` is given, on zenoh's low-latency
/// transport between the service and the sim when `low_latency`
/// ([`ZenohArgs::low_latency`](pfc_client::ZenohArgs::low_latency)); returns the recording's
/// summary too.
pub fn run_scenario_recorded(
    scenario: &Scenario,
    pacing: Pacing,
    low_latency: bool,
    record: Option<DemoRecord>,
    mut on_progress: impl FnMut(&RunProgress),
) -> anyhow::Result<(Summary, Option<DemoRecordSummary>)> {
    let (sim, q0, v0) = scenario.build()?;
    let service = DemoService::start_with(scenario, low_latency)?;
    let mut cfg = service.link_config();
    cfg.pacing = pacing;
    // --- Rerun.
    #[cfg(feature = "rerun")]
    let recording = match record {
        Some((sink, opts)) => {
            let r = crate::record::Recording::start(&[service.endpoint()], &cfg.keys, sink, opts)
                .context("starting the recording")?;
            cfg.zenoh.connect.push(r.endpoint().to_string());
            Some(r)
        }
        None => None,
    };
    #[cfg(not(feature = "rerun"))]
    let _ = record;
    // --- end Rerun.
    let (tx, rx) = std::sync::mpsc::channel();
    let sim_thread = {
        let scenario = scenario.clone();
        std::thread::Builder::new()
            .name("pfc-demo-sim".into())
            .spawn(move || -> anyhow::Result<Summary> {
                let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0)?;
                let _ = tx.send(link.progress());
                let summary = run_with(&scenario, sim, &mut link, Series(None))?;
                link.close();
                Ok(summary)
            })?
    };
    if let Ok(progress) = rx.recv() {
        while !sim_thread.is_finished() {
            on_progress(&progress);
            std::thread::sleep(Duration::from_millis(100));
        }
        on_progress(&progress);
    }
    let summary = sim_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the sim thread panicked"))?;
    // --- Rerun: the last messages in, then the sink flushed.
    #[cfg(feature = "rerun")]
    let recorded = match recording {
        Some(r) => {
            r.settle(Duration::from_millis(300), Duration::from_secs(5));
            Some(r.finish().context("finishing the recording")?)
        }
        None => None,
    };
    #[cfg(not(feature = "rerun"))]
    let recorded = None;
    // --- end Rerun.
    service.stop();
    Ok((summary?, recorded))
}

/// Runs `pfc demo`; the exit status says whether the scenario passed.
pub fn run(args: DemoArgs) -> anyhow::Result<u8> {
    let scenario = Scenario::load(&args.scenario)?;
    let pacing = if args.real_time {
        Pacing::RealTime(RealTime {
            keep_awake: args.realtime.keep_awake(),
            ..RealTime::default()
        })
    } else {
        Pacing::LockStep
    };
    if pacing.is_real_time() {
        // Before any session or runtime thread exists, so that they all inherit it.
        args.realtime.raise_priority("pfc demo");
    }
    let show = !args.quiet && std::io::stderr().is_terminal();
    let started = Instant::now();
    eprintln!(
        "pfc demo: {} ({} s at {} Hz): service and sim as two Zenoh sessions on loopback, {}",
        scenario.name, scenario.duration, scenario.control_hz, pacing
    );
    // --- Rerun: --rrd FILE, --viewer.
    #[cfg(feature = "rerun")]
    let record = {
        use crate::record::{RecordOptions, Sink};
        let opts = RecordOptions {
            robot: Some(scenario.robot.clone()),
            ..RecordOptions::default()
        };
        match (&args.rrd, args.viewer) {
            (Some(_), true) => anyhow::bail!("give --rrd FILE or --viewer, not both"),
            (Some(path), false) => Some((Sink::Rrd(path.clone()), opts)),
            (None, true) => Some((Sink::Spawn, opts)),
            (None, false) => None,
        }
    };
    #[cfg(not(feature = "rerun"))]
    let record = None;
    // --- end Rerun.
    let (summary, recorded) = run_scenario_recorded(
        &scenario,
        pacing,
        args.realtime.low_latency(),
        record,
        |p| {
            if show {
                draw_progress(p, &scenario, started);
            }
        },
    )?;
    if show {
        eprintln!();
    }
    // --- Rerun.
    #[cfg(feature = "rerun")]
    if let Some(r) = &recorded {
        eprintln!(
            "recorded {} messages ({} traces, {} diagnostics, {} events){}; {} malformed",
            r.messages(),
            r.traces,
            r.diagnostics,
            r.events,
            args.rrd
                .as_ref()
                .map_or(String::new(), |p| format!(" to {}", p.display())),
            r.malformed
        );
    }
    #[cfg(not(feature = "rerun"))]
    let _ = recorded;
    // --- end Rerun.
    print!("{}", table(&scenario, &summary));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&summary)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(pfc_sim::runner::exit_code(&summary))
}

fn draw_progress(p: &RunProgress, scenario: &Scenario, started: Instant) {
    let (done, total) = (p.done(), p.total().max(1));
    let frac = done as f64 / total as f64;
    let width = 30;
    let filled = (frac * width as f64).round() as usize;
    let elapsed = started.elapsed().as_secs_f64().max(1e-9);
    let mut err = std::io::stderr();
    let _ = write!(
        err,
        "\r  [{}{}] {:3.0}%  t = {:.2} / {:.2} s  ({:.1} kHz)",
        "#".repeat(filled),
        "-".repeat(width - filled),
        100.0 * frac,
        done as f64 / scenario.control_hz,
        scenario.duration,
        done as f64 / elapsed / 1e3,
    );
    let _ = err.flush();
}

/// The summary as a table: each metric of the metric table ([`METRICS`]) beside the
/// scenario's threshold (what any plant must meet: the paper's figures, physical limits) and
/// its regression guard (near what pfc's simulator achieves: the real-time one for a run paced
/// on the wall clock); the steps not served; then each force-controlled row's figures, whole
/// and held, each sensor's force jump and the link's figures.
pub fn table(scenario: &Scenario, s: &Summary) -> String {
    let none = Thresholds::default();
    let limits = |set: ThresholdSet| set.of(&scenario.metrics).unwrap_or(&none);
    let (th, guard) = (
        limits(ThresholdSet::Paper),
        limits(ThresholdSet::guard_of(s)),
    );
    let mut rows: Vec<[String; 4]> = METRICS
        .iter()
        .map(|m| {
            [
                m.label.to_string(),
                m.shown(s),
                m.limits_shown(th),
                m.limits_shown(guard),
            ]
        })
        .collect();
    rows.push([
        "failed / held / timed-out / clipped steps".into(),
        format!(
            "{} / {} / {} / {}",
            s.non_finite_torques, s.holds, s.link_timeouts, s.clipped_steps
        ),
        "0 / 0 / 0 / 0".into(),
        String::new(),
    ]);
    for r in &s.force_rows {
        rows.push([
            format!(
                "  row {} {}{}: whole / held (N)",
                r.contact,
                r.row,
                if r.normal { " (normal)" } else { "" }
            ),
            format!(
                "{:.4} ({}) / {:.6} ({})",
                r.rmse_n, r.samples, r.held_rmse_n, r.held_samples
            ),
            format!("max error {:.3}", r.max_error_n),
            String::new(),
        ]);
    }
    for (name, x) in &s.max_force_jump_by_sensor_n {
        rows.push([
            format!("  force jump of {name} (N)"),
            format!("{x:.3}"),
            String::new(),
            String::new(),
        ]);
    }
    if let Some(l) = &s.link {
        rows.extend([
            [
                "state -> torque round trip p50 / p99 (us)".into(),
                format!("{:.0} / {:.0}", l.round_trip_us.p50, l.round_trip_us.p99),
                String::new(),
                String::new(),
            ],
            [
                "one way up / down p50 (us)".into(),
                format!("{:.0} / {:.0}", l.up_us.p50, l.down_us.p50),
                String::new(),
                String::new(),
            ],
            [
                "  sim encode / put, service / step, sim decode / wake p50 (us)".into(),
                format!(
                    "{:.0} / {:.0}, {:.0} / {:.0}, {:.0} / {:.0}",
                    l.encode_us.p50,
                    l.publish_us.p50,
                    l.service_us.p50,
                    l.step_us.p50,
                    l.decode_us.p50,
                    l.handoff_us.p50
                ),
                String::new(),
                String::new(),
            ],
            [
                "  sim's step starts late p50 / p99 (us)".into(),
                format!("{:.0} / {:.0}", l.wake_late_us.p50, l.wake_late_us.p99),
                String::new(),
                String::new(),
            ],
            [
                "loop rate (Hz)".into(),
                format!("{:.0}", l.loop_hz),
                String::new(),
                String::new(),
            ],
            [
                "holds / stale torques (oldest) / fallback steps (blending out)".into(),
                format!(
                    "{} / {} ({}) / {} ({})",
                    l.holds,
                    l.stale_torque_steps,
                    l.max_stale_periods,
                    l.fallback_steps,
                    l.blended_out_steps
                ),
                String::new(),
                String::new(),
            ],
        ]);
    }
    let width = |k: usize| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0);
    let (w0, w1, w2) = (width(0), width(1).max(5), width(2).max(9));
    let mode = s
        .link
        .as_ref()
        .map_or("in process".to_string(), |l| l.mode.to_string());
    let mut out = format!(
        "\n{}: {} ({}, {} steps, {:.1} s simulated, real-time factor {:.1})\n",
        s.scenario,
        if s.passed { "PASSED" } else { "FAILED" },
        mode,
        s.steps,
        s.duration_s,
        s.realtime_factor
    );
    out += &format!(
        "  {:w0$}  {:w1$}  {:w2$}  regression guard\n",
        "metric", "value", "threshold"
    );
    for [name, value, threshold, guard] in rows {
        out += format!("  {name:w0$}  {value:w1$}  {threshold:w2$}  {guard}").trim_end();
        out.push('\n');
    }
    for f in &s.failures {
        out += &format!("  FAILED: {f}\n");
    }
    for e in &s.refused_events {
        out += &format!("  refused event: {e}\n");
    }
    out
}
