//! The `pfc` command line. `main` only parses arguments and dispatches; each subcommand lives
//! in `pfc_cli::commands`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use pfc_cli::commands;

#[derive(Parser)]
#[command(
    name = "pfc",
    version,
    about = "Partial force control of floating-base robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (wall, switch, ...) against the service over Zenoh, in lock-step.
    Demo(commands::demo::DemoArgs),
    /// Rigid-body dynamics of a batch of states, as JSON (RNEA, h, g, M, ABA, COM, frames).
    Dynamics {
        /// `coman23` (built in) or a URDF file (a free-flyer is added at its root).
        #[arg(long, default_value = "coman23")]
        robot: String,
        /// `{"states": [{"q", "v", "a", "tau"?}]}`.
        #[arg(long)]
        input: PathBuf,
        /// Comma-separated frame names (URDF links or joints) to report.
        #[arg(long, value_delimiter = ',')]
        frames: Vec<String>,
    },
    /// The partial force controller on a batch of states, as JSON (τ, q̈₁, f_f*, f_s, J_c layout).
    Control(commands::control::ControlArgs),
    /// Ramp a contact row's force target on the running service.
    Force(commands::force::ForceArgs),
    /// Ramp the COM target on the running service.
    Com(commands::com::ComArgs),
    /// Make or break a contact on the running service.
    Contact(commands::contact::ContactArgs),
    /// Ramp a task's gains, or set a contact's force-feedback gains, on the running service.
    Gains(commands::gains::GainsArgs),
    /// The running service's health, configuration, counters and timing.
    Status(commands::status::StatusArgs),
    /// Live diagnostics of the running service.
    Watch(commands::watch::WatchArgs),
    /// A scenario on plants with growing model errors, for four controllers (a table).
    Sweep(commands::sweep::SweepArgs),
    /// A standing pose for a biped from its URDF: a scenario's initial block.
    Stand(commands::stand::StandArgs),
    /// The paper's tests for your robot (`new`), a scenario file checked (`check`).
    Scenario(commands::scenario::ScenarioArgs),
    /// A Zenoh router, for service, sim and clients on different machines.
    Router(commands::router::RouterArgs),
    /// Record the run (scene, traces, diagnostics, events) into Rerun: a saved .rrd or live.
    #[cfg(feature = "rerun")]
    Record(commands::record::RecordArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("pfc: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs a command; `pfc demo` exits 1 when its scenario fails, 3 when the robot falls.
fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let done = |r: anyhow::Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        Command::Dynamics {
            robot,
            input,
            frames,
        } => {
            let model = pfc_dynamics::models::load(&robot)
                .with_context(|| format!("loading robot '{robot}'"))?;
            for w in &model.warnings {
                eprintln!("pfc: warning: {w}");
            }
            let text = std::fs::read_to_string(&input)
                .with_context(|| format!("reading {}", input.display()))?;
            let doc: commands::dynamics::DynamicsInput = serde_json::from_str(&text)
                .with_context(|| format!("parsing {}", input.display()))?;
            let out = commands::dynamics::run(&model, &doc, &frames)?;
            println!("{}", serde_json::to_string(&out)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Demo(args) => Ok(ExitCode::from(commands::demo::run(args)?)),
        Command::Control(args) => done(commands::control::run(args)),
        Command::Force(args) => done(commands::force::run(args)),
        Command::Com(args) => done(commands::com::run(args)),
        Command::Contact(args) => done(commands::contact::run(args)),
        Command::Gains(args) => done(commands::gains::run(args)),
        Command::Status(args) => done(commands::status::run(args)),
        Command::Watch(args) => done(commands::watch::run(args)),
        Command::Sweep(args) => done(commands::sweep::run(args)),
        Command::Router(args) => done(commands::router::run(args)),
        Command::Stand(args) => done(commands::stand::run(args)),
        Command::Scenario(args) => done(commands::scenario::run(args)),
        #[cfg(feature = "rerun")]
        Command::Record(args) => done(commands::record::run(args)),
    }
}
