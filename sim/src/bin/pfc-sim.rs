//! `pfc-sim`: runs a scenario against a `pfc-service` over Zenoh (lock-step or real-time),
//! prints its summary (JSON) and writes it with `--json FILE`; exits 0 when it passes.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use pfc_net::{DefaultEndpoint, ZenohArgs, ZenohCli, DEFAULT_ENDPOINT};
use pfc_proto::keys::Keys;
use pfc_realtime::RealTimeCli;
use pfc_sim::node::{LinkConfig, Pacing, RealTime, ZenohLink};
use pfc_sim::runner::{run_with, Series};
use pfc_sim::scenario::Scenario;

#[derive(Parser, Debug)]
#[command(
    name = "pfc-sim",
    version,
    about = "Run a pfc scenario against a pfc-service over Zenoh"
)]
struct Args {
    /// A built-in scenario (wall, switch, switch_hard) or a scenario file.
    scenario: String,
    /// Run on the wall clock (default: lock-step, deterministic).
    #[arg(long)]
    real_time: bool,
    /// Real-time: the torque must answer its state within this fraction of the period.
    #[arg(long, default_value_t = RealTime::default().deadline)]
    deadline: f64,
    /// Real-time: a late torque may be replaced by one answering a state this many periods older.
    #[arg(long, default_value_t = RealTime::default().max_age)]
    max_age: u64,
    /// Real-time: the safe fallback's joint damping, N·m·s/rad.
    #[arg(long, default_value_t = RealTime::default().damping)]
    damping: f64,
    /// Real-time: after a fallback, blend the service's torque in over this many steps.
    #[arg(long, default_value_t = RealTime::default().blend_steps)]
    blend_steps: usize,
    /// The real-time flags: `--priority` for the loop's threads (the sim's and zenoh's) and
    /// the CPUs kept awake, for a `--real-time` run; zenoh's low-latency transport.
    #[command(flatten)]
    realtime: RealTimeCli,
    /// Key prefix of the service (default `pfc/<robot name>`).
    #[arg(long)]
    prefix: Option<String>,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// How long to wait for the service, s.
    #[arg(long, default_value_t = 10.0)]
    wait: f64,
    /// How to reach the service (default: connect to tcp/127.0.0.1:7447).
    #[command(flatten)]
    zenoh: ZenohCli,
}

fn main() -> ExitCode {
    match real_main() {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("pfc-sim: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs the scenario; its exit status ([`pfc_sim::runner::exit_code`]: 0 passed, 1 failed, 3
/// fell).
fn real_main() -> anyhow::Result<u8> {
    let args = Args::parse();
    let scenario = Scenario::load(&args.scenario)?;
    let (sim, q0, v0) = scenario.build()?;
    let keys = match &args.prefix {
        Some(p) => Keys::new(p)?,
        None => Keys::for_robot(&sim.model().name).with_context(|| {
            format!(
                "the robot's name '{}' makes no valid prefix: give --prefix",
                sim.model().name
            )
        })?,
    };
    let zenoh = ZenohArgs {
        low_latency: args.realtime.low_latency(),
        ..args
            .zenoh
            .layers(DefaultEndpoint::Connect(DEFAULT_ENDPOINT))
    };
    let mut cfg = LinkConfig::new(keys, zenoh);
    anyhow::ensure!(args.wait > 0.0, "--wait must be positive");
    cfg.connect_timeout = Duration::from_secs_f64(args.wait);
    if args.real_time {
        anyhow::ensure!(
            args.deadline > 0.0 && args.deadline <= 1.0,
            "--deadline must be in (0, 1]"
        );
        anyhow::ensure!(args.damping >= 0.0, "--damping must not be negative");
        // Before the session opens, so that zenoh's threads inherit it.
        args.realtime.raise_priority("pfc-sim");
        cfg.pacing = Pacing::RealTime(RealTime {
            deadline: args.deadline,
            max_age: args.max_age,
            damping: args.damping,
            blend_steps: args.blend_steps,
            keep_awake: args.realtime.keep_awake(),
        });
    }
    eprintln!(
        "pfc-sim: {} on {} ({}), waiting for the service",
        scenario.name,
        cfg.keys.prefix(),
        cfg.pacing
    );
    let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0)?;
    if let Some(a) = link.keep_awake() {
        eprintln!("pfc-sim: keeping the CPUs awake: {a}");
    }
    let summary = run_with(&scenario, sim, &mut link, Series(None))?;
    link.close();
    let text = serde_json::to_string_pretty(&summary)?;
    println!("{text}");
    if let Some(p) = &args.json {
        std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(pfc_sim::runner::exit_code(&summary))
}
