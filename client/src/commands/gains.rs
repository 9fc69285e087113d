//! `pfc gains`: ramp a task's gains.

use crate::net::args::{block_on, NetArgs};
use crate::net::PfcClient;

/// Arguments of `pfc gains`.
#[derive(clap::Args, Debug)]
pub struct GainsArgs {
    /// The task's name.
    #[arg(long)]
    pub task: String,
    /// New `Kp`, 1/s².
    #[arg(long)]
    pub kp: f64,
    /// New `Kd`, 1/s (default `2·√Kp`).
    #[arg(long)]
    pub kd: Option<f64>,
    /// Ramp time, s.
    #[arg(long, default_value_t = 0.5)]
    pub duration: f64,
    /// Print the service's reply as JSON.
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc gains`.
pub fn run(args: GainsArgs) -> anyhow::Result<()> {
    let config = args.net.client_config()?;
    block_on(async move {
        let client = PfcClient::connect(config).await?;
        let reply = client
            .set_gains(&args.task, args.kp, args.kd, args.duration)
            .await;
        let _ = client.close().await;
        let reply = reply?;
        let kd = args
            .kd
            .map_or_else(|| "2·√Kp".to_string(), |kd| kd.to_string());
        let what = format!(
            "gains of '{}' → Kp {}, Kd {kd} over {} s",
            args.task, args.kp, args.duration
        );
        super::status::print_accepted(&reply, &what, args.json);
        Ok(())
    })?
}
