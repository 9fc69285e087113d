//! `pfc force`: ramp a contact row's force target (a supporting row becomes force-controlled,
//! from its measured force), or `--support` to turn a row back into a supporting row.

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc force`.
#[derive(clap::Args, Debug)]
pub struct ForceArgs {
    /// The contact's name in the stack.
    #[arg(long)]
    pub contact: String,
    /// The row within the contact (0..3 force, 3..6 moment; along its row directions).
    #[arg(long)]
    pub row: usize,
    /// The new target, N (N·m for moment rows), on the robot along the row direction.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "support")]
    pub target: Option<f64>,
    /// Ramp time (minimum jerk), s.
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Turn the row back into a supporting row instead.
    #[arg(long, conflicts_with = "target")]
    pub support: bool,
    /// Print the service's reply as JSON.
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc force`.
pub fn run(args: ForceArgs) -> anyhow::Result<()> {
    let config = args.net.client_config()?;
    block_on(async move {
        let client = PfcClient::connect(config).await?;
        let reply = match args.target {
            Some(target) if !args.support => {
                client
                    .set_force(&args.contact, args.row, target, args.duration)
                    .await
            }
            _ => client.support_row(&args.contact, args.row).await,
        };
        let _ = client.close().await;
        let reply = reply?;
        let what = match args.target {
            Some(t) if !args.support => format!(
                "force target of '{}' row {} → {t} over {} s",
                args.contact, args.row, args.duration
            ),
            _ => format!("'{}' row {} supporting", args.contact, args.row),
        };
        super::status::print_accepted(&reply, &what, args.json);
        Ok(())
    })?
}
