//! `pfc demo <scenario>`: the service and the sim as two Zenoh sessions over loopback tcp in
//! one command (no router, nothing to set up), the scenario run in lock-step, its progress on
//! the terminal, its summary as a table (and as JSON with `--json FILE`).
//!
//! The service is the real node ([`pfc_service::node::start`]) listening on a free port of
//! 127.0.0.1; the sim is the real [`ZenohLink`] connecting to it. They share nothing but the
//! network, exactly as two processes would.

use std::io::{IsTerminal, Write};
use std::net::TcpListener;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use pfc_proto::keys::Keys;
use pfc_service::node::{self, NodeConfig, ZenohArgs};
use pfc_sim::node::{LinkConfig, Pacing, Progress, RealTime, ZenohLink};
use pfc_sim::runner::{run_with, Series, Summary};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;

/// `pfc demo` arguments.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// A built-in scenario (`wall`, `switch`, `switch_hard`) or a scenario file.
    pub scenario: String,
    /// Write the summary as JSON to this file (the fields of `pfc-scenario --json`).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Run on the wall clock instead of lock-step (late torques fall back to joint damping).
    #[arg(long)]
    pub real_time: bool,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
    // --- Rerun (issue 6, `crate::record`): record the run.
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

/// A service node serving a scenario's robot on a free loopback port, in this process but in
/// its own Zenoh session.
pub struct DemoService {
    rt: tokio::runtime::Runtime,
    node: Option<node::Node>,
    endpoint: String,
    keys: Keys,
}

impl DemoService {
    /// Starts the service for `sim`'s robot with `scenario`'s stack on a free port.
    pub fn start(scenario: &Scenario, sim: &Simulator) -> anyhow::Result<Self> {
        // A port the OS says is free now; a race with another program is reported by zenoh.
        let port = TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
        Self::start_on(scenario, sim, port)
    }

    /// The same on 127.0.0.1:`port`.
    pub fn start_on(scenario: &Scenario, sim: &Simulator, port: u16) -> anyhow::Result<Self> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .context("starting the tokio runtime")?;
        let address = format!("127.0.0.1:{port}");
        // The controller's model, not the sim's plant (which may differ from it).
        let _ = sim;
        let mut config = NodeConfig::new(scenario.controller_model()?, scenario.stack.clone());
        config.zenoh = ZenohArgs::tcp(&[&address], &[]);
        let endpoint = format!("tcp/{address}");
        let keys = config.keys.clone();
        let node = rt
            .block_on(node::start(config))
            .with_context(|| format!("starting the service on {endpoint}"))?;
        Ok(Self {
            rt,
            node: Some(node),
            endpoint,
            keys,
        })
    }

    /// The port the service listens on.
    pub fn port(&self) -> u16 {
        self.endpoint
            .rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0)
    }

    /// The endpoint the service listens on.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// A lock-step link configuration reaching this service (a session of its own).
    pub fn link_config(&self) -> LinkConfig {
        let zenoh = ZenohArgs {
            connect: vec![self.endpoint.clone()],
            ..ZenohArgs::default()
        };
        let mut cfg = LinkConfig::new(self.keys.clone(), zenoh);
        cfg.name = format!("pfc-demo-sim-{}", std::process::id());
        cfg
    }

    /// The service's status now.
    pub fn status(&self) -> Option<pfc_proto::messages::StatusReply> {
        self.node.as_ref().map(|n| n.status())
    }

    /// Stops the service.
    pub fn stop(mut self) {
        if let Some(node) = self.node.take() {
            self.rt.block_on(node.close());
        }
    }
}

/// Runs `scenario` against a fresh [`DemoService`] over Zenoh and returns its summary;
/// `on_progress` is called about ten times a second while it runs.
pub fn run_scenario(
    scenario: &Scenario,
    pacing: Pacing,
    on_progress: impl FnMut(&Progress),
) -> anyhow::Result<Summary> {
    run_scenario_recorded(scenario, pacing, None, on_progress).map(|(s, _)| s)
}

// --- Rerun (issue 6, `crate::record`): a recording on a session of its own, connected to the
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

/// [`run_scenario`], recorded into Rerun when `record` is given; returns the recording's
/// summary too.
pub fn run_scenario_recorded(
    scenario: &Scenario,
    pacing: Pacing,
    record: Option<DemoRecord>,
    mut on_progress: impl FnMut(&Progress),
) -> anyhow::Result<(Summary, Option<DemoRecordSummary>)> {
    let (sim, q0, v0) = scenario.build()?;
    let service = DemoService::start(scenario, &sim)?;
    let mut cfg = service.link_config();
    cfg.pacing = pacing;
    // --- Rerun (issue 6).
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
    // --- Rerun (issue 6): the last messages in, then the sink flushed.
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
pub fn run(args: DemoArgs) -> anyhow::Result<bool> {
    let scenario = Scenario::load(&args.scenario)?;
    let pacing = if args.real_time {
        Pacing::RealTime(RealTime::default())
    } else {
        Pacing::LockStep
    };
    let show = !args.quiet && std::io::stderr().is_terminal();
    let started = Instant::now();
    eprintln!(
        "pfc demo: {} ({} s at {} Hz): service and sim as two Zenoh sessions on loopback, {}",
        scenario.name,
        scenario.duration,
        scenario.control_hz,
        if args.real_time {
            "real-time"
        } else {
            "lock-step"
        }
    );
    // --- Rerun (issue 6): --rrd FILE, --viewer.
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
    let (summary, recorded) = run_scenario_recorded(&scenario, pacing, record, |p| {
        if show {
            draw_progress(p, &scenario, started);
        }
    })?;
    if show {
        eprintln!();
    }
    // --- Rerun (issue 6).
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
    Ok(summary.passed)
}

fn draw_progress(p: &Progress, scenario: &Scenario, started: Instant) {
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

/// The summary as a table: each measured figure beside the scenario's threshold and the
/// paper's figure, per row and per phase (`pfc-scenario`'s table).
pub fn table(scenario: &Scenario, s: &Summary) -> String {
    pfc_sim::runner::table(scenario, s)
}
