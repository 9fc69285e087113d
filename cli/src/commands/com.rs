//! `pfc com`: ramp the COM target.

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc com`.
#[derive(clap::Args, Debug)]
pub struct ComArgs {
    /// The new COM target `x,y,z`, m, world (only the task's axes are used).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1)]
    pub target: Vec<f64>,
    /// Ramp time (minimum jerk), s.
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// The COM task's name (default: the first COM task).
    #[arg(long)]
    pub task: Option<String>,
    /// Print the service's reply as JSON.
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc com`.
pub fn run(args: ComArgs) -> anyhow::Result<()> {
    let target = vec3(&args.target, "--target")?;
    let config = args.net.client_config()?;
    block_on(async move {
        let client = PfcClient::connect(config).await?;
        let reply = client
            .set_com(target, args.duration, args.task.as_deref())
            .await;
        let _ = client.close().await;
        let reply = reply?;
        let what = format!(
            "COM target → [{}, {}, {}] over {} s",
            target[0], target[1], target[2], args.duration
        );
        super::status::print_accepted(&reply, &what, args.json);
        Ok(())
    })?
}

/// Three comma-separated numbers.
pub fn vec3(v: &[f64], what: &str) -> anyhow::Result<[f64; 3]> {
    anyhow::ensure!(
        v.len() == 3,
        "{what}: expected 3 comma-separated numbers (x,y,z), got {}",
        v.len()
    );
    Ok([v[0], v[1], v[2]])
}
