//! `pfc-scenario`: runs a scenario closed-loop in one process (simulator + controller) and
//! prints its summary as a table (figures per row and per phase, beside the thresholds and
//! the paper's figures); `--json FILE` writes the summary, `--series FILE` the per-step
//! series.

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use pfc_sim::runner::{run, table, Series};
use pfc_sim::scenario::Scenario;

#[derive(Parser)]
#[command(
    name = "pfc-scenario",
    about = "Run a pfc scenario (wall, switch, switch_hard or a file) in one process"
)]
struct Args {
    /// A built-in scenario (wall, switch, switch_hard) or a scenario file.
    scenario: String,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
    /// Write the per-control-step time series (JSON lines) to this file.
    #[arg(long)]
    series: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    match real_main() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("pfc-scenario: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn real_main() -> anyhow::Result<bool> {
    let args = Args::parse();
    let scenario = Scenario::load(&args.scenario)?;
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
    print!("{}", table(&scenario, &summary));
    if let Some(p) = &args.json {
        let text = serde_json::to_string_pretty(&summary)?;
        std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(summary.passed)
}
