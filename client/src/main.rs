//! The `pfc` command line. `main` only parses arguments and dispatches; each subcommand lives
//! in `pfc_client::commands`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use pfc_client::commands;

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
    /// Ramp a task's gains on the running service.
    Gains(commands::gains::GainsArgs),
    /// The running service's health, configuration, counters and timing.
    Status(commands::status::StatusArgs),
    /// Live diagnostics of the running service.
    Watch(commands::watch::WatchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pfc: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Dynamics {
            robot,
            input,
            frames,
        } => {
            let model = pfc_dynamics::models::load(&robot)
                .with_context(|| format!("loading robot '{robot}'"))?;
            let text = std::fs::read_to_string(&input)
                .with_context(|| format!("reading {}", input.display()))?;
            let doc: commands::dynamics::DynamicsInput = serde_json::from_str(&text)
                .with_context(|| format!("parsing {}", input.display()))?;
            let out = commands::dynamics::run(&model, &doc, &frames)?;
            println!("{}", serde_json::to_string(&out)?);
            Ok(())
        }
        Command::Control(args) => commands::control::run(args),
        Command::Force(args) => commands::force::run(args),
        Command::Com(args) => commands::com::run(args),
        Command::Contact(args) => commands::contact::run(args),
        Command::Gains(args) => commands::gains::run(args),
        Command::Status(args) => commands::status::run(args),
        Command::Watch(args) => commands::watch::run(args),
    }
}
