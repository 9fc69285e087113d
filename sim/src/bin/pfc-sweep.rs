//! `pfc-sweep`: the model-error sweep (see `pfc_sim::sweep`): each scenario on plants whose
//! link masses and inertias are off by 0, 5, 10 and 20 %, for four controllers, in process;
//! prints one table per scenario (markdown). `--json FILE` writes every run's summary.

use anyhow::Context;
use clap::Parser;
use pfc_sim::sweep::{sweep, table, SweepConfig, SWEEP};

#[derive(Parser)]
#[command(
    name = "pfc-sweep",
    about = "Sweep the plant's model error for several controllers (in process)"
)]
struct Args {
    /// A sweep definition (default: the shipped `sim/scenarios/sweep.json`).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Only these errors, in percent (e.g. `--errors 0,10`).
    #[arg(long, value_delimiter = ',')]
    errors: Vec<f64>,
    /// Only these scenarios (e.g. `--scenarios wall`).
    #[arg(long, value_delimiter = ',')]
    scenarios: Vec<String>,
    /// Write every run's summary as JSON to this file.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let text = match &args.config {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => SWEEP.to_string(),
    };
    let mut cfg: SweepConfig = serde_json::from_str(&text).context("the sweep definition")?;
    if !args.errors.is_empty() {
        cfg.errors = args.errors.iter().map(|e| e / 100.0).collect();
    }
    if !args.scenarios.is_empty() {
        cfg.scenarios = args.scenarios.clone();
    }
    let runs = sweep(&cfg, |r| {
        let what = match &r.result {
            Ok(s) if s.passed => "passed".to_string(),
            Ok(s) => format!("failed: {}", s.failures.join("; ")),
            Err(e) => format!("not run: {e}"),
        };
        eprintln!(
            "pfc-sweep: {} ±{:.0} % {}: {what}",
            r.scenario,
            100.0 * r.error,
            r.controller
        );
    })?;
    print!("{}", table(&runs));
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&runs)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
