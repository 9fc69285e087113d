//! `pfc sweep`: a scenario on plants with growing model errors, for four controllers
//! (partial force control with feedback, the paper's feed-forward law, the Righetti baseline,
//! the hard switch), in this process; prints a Markdown table.
//!
//! ```text
//! pfc sweep wall_model_error switch_model_error --errors 0,5,10,20 --json sweep.json
//! pfc sweep wall_robust switch_robust --sensing    # with their noise and delay
//! ```

use std::path::PathBuf;

use anyhow::Context;
use pfc_sim::scenario::Scenario;
use pfc_sim::sweep::{sweep, table};

/// Arguments of `pfc sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Scenarios (built-in names or files); their force feedback gains are the feedback
    /// controller's.
    #[arg(default_values_t = ["wall_model_error".to_string(), "switch_model_error".to_string()])]
    pub scenarios: Vec<String>,
    /// The bounds of the mass and inertia errors, in percent.
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 5.0, 10.0, 20.0])]
    pub errors: Vec<f64>,
    /// Keep the scenarios' measurement noise, biases, delay and torque errors (by default
    /// they are removed, so that the table shows the model error alone).
    #[arg(long)]
    pub sensing: bool,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write the cells as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Runs `pfc sweep`.
pub fn run(args: SweepArgs) -> anyhow::Result<()> {
    let scenarios = args
        .scenarios
        .iter()
        .map(|s| Scenario::load(s).with_context(|| format!("loading scenario '{s}'")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for e in &args.errors {
        if !(e.is_finite() && (0.0..100.0).contains(e)) {
            anyhow::bail!("--errors: {e} % is not a bound in [0, 100)");
        }
    }
    let errors: Vec<f64> = args.errors.iter().map(|e| e / 100.0).collect();
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let cells = sweep(&scenarios, &errors, args.sensing, threads);
    print!("{}", table(&cells));
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&cells)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
