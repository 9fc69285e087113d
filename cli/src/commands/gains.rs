//! `pfc gains`: ramp a task's gains, or set a contact's force-feedback gains.

use pfc_proto::config::ForceGains;

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc gains`.
///
/// ```text
/// pfc gains --task com --kp 200              # a task's Kp (and Kd), ramped
/// pfc gains --contact r_hand --kp 0.2 --ki 100   # a contact's force feedback, at once
/// ```
#[derive(clap::Args, Debug)]
pub struct GainsArgs {
    /// The task's name.
    #[arg(long, required_unless_present = "contact", conflicts_with = "contact")]
    pub task: Option<String>,
    /// A contact: set the force feedback of its force-controlled rows instead
    /// (`f_f* = f_ref + Kp·e + Ki·∫e`).
    #[arg(long)]
    pub contact: Option<String>,
    /// New `Kp`: 1/s² for a task; dimensionless for a contact's force feedback.
    #[arg(long)]
    pub kp: f64,
    /// New `Kd`, 1/s (default `2·√Kp`); tasks only.
    #[arg(long, conflicts_with = "contact")]
    pub kd: Option<f64>,
    /// New force-feedback `Ki`, 1/s (default 0); contacts only.
    #[arg(long, requires = "contact")]
    pub ki: Option<f64>,
    /// Ramp time, s (tasks; a contact's force gains change at once).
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
        let (reply, what) = match (&args.task, &args.contact) {
            (_, Some(contact)) => {
                let gains = ForceGains {
                    kp: args.kp,
                    ki: args.ki.unwrap_or(0.0),
                };
                let what = format!(
                    "force feedback of '{contact}' → Kp {}, Ki {} 1/s",
                    gains.kp, gains.ki
                );
                (client.set_force_gains(contact, gains).await, what)
            }
            (Some(task), None) => {
                let kd = args
                    .kd
                    .map_or_else(|| "2·√Kp".to_string(), |kd| kd.to_string());
                let what = format!(
                    "gains of '{task}' → Kp {}, Kd {kd} over {} s",
                    args.kp, args.duration
                );
                let reply = client
                    .set_gains(task, args.kp, args.kd, args.duration)
                    .await;
                (reply, what)
            }
            (None, None) => unreachable!("clap requires --task or --contact"),
        };
        let _ = client.close().await;
        super::status::print_accepted(&reply?, &what, args.json);
        Ok(())
    })?
}
