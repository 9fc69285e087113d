//! `pfc-scenario`: runs a scenario closed-loop in one process (simulator + controller) and
//! prints its summary; `--json FILE` writes it, `--series FILE` writes the per-step series.

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use pfc_sim::runner::{run, Series};
use pfc_sim::scenario::Scenario;

#[derive(Parser)]
#[command(
    name = "pfc-scenario",
    about = "Run a pfc scenario (a built-in one, such as wall, wall_1row or switch, or a file) in one process"
)]
struct Args {
    /// A built-in scenario (wall, wall_1row, wall_lean, switch, switch_hard, ...) or a
    /// scenario file.
    scenario: String,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
    /// Write the per-control-step time series (JSON lines) to this file.
    #[arg(long)]
    series: Option<std::path::PathBuf>,
    /// Run with the paper's least-norm internal forces (the QP over the supporting forces
    /// off), for comparison.
    #[arg(long)]
    least_norm: bool,
}

fn main() -> ExitCode {
    match real_main() {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("pfc-scenario: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs the scenario; its exit status ([`pfc_sim::runner::exit_code`]: 0 passed, 1 failed, 3
/// fell).
fn real_main() -> anyhow::Result<u8> {
    let args = Args::parse();
    let mut scenario = Scenario::load(&args.scenario)?;
    if args.least_norm {
        scenario = scenario.with_least_norm_internal_forces();
    }
    let mut file = match &args.series {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    let summary = run(
        &scenario,
        Series(file.as_mut().map(|f| f as &mut dyn std::io::Write)),
    )?;
    let text = serde_json::to_string_pretty(&summary)?;
    println!("{text}");
    if let Some(p) = &args.json {
        std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(pfc_sim::runner::exit_code(&summary))
}
