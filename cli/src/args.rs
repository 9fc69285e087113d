//! The network arguments every `pfc` network command takes.

use std::time::Duration;

use anyhow::Context;

use pfc_proto::keys::Keys;

use pfc_net::{DefaultEndpoint, ZenohCli, DEFAULT_ENDPOINT};

use pfc_client::ClientConfig;

/// Where the service is and how to reach it.
#[derive(clap::Args, Clone, Debug)]
pub struct NetArgs {
    /// The robot (`coman23`, a name, or a URDF file: its robot's name): the default prefix is
    /// `pfc/<robot>`, as `pfc-service --robot` makes it.
    #[arg(long, default_value = "coman23")]
    pub robot: String,
    /// Key prefix of the service (default `pfc/<robot>`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// How to reach the service (default: connect to tcp/127.0.0.1:7447).
    #[command(flatten)]
    pub zenoh: ZenohCli,
    /// How long to wait for a reply (and for the service at start), ms.
    #[arg(long, default_value_t = 3000)]
    pub timeout_ms: u64,
}

impl NetArgs {
    /// The client configuration these arguments describe.
    pub fn client_config(&self) -> anyhow::Result<ClientConfig> {
        let keys = match &self.prefix {
            Some(p) => Keys::new(p)?,
            None => Keys::for_robot(&robot_name(&self.robot)?)?,
        };
        let timeout = Duration::from_millis(self.timeout_ms);
        Ok(ClientConfig {
            zenoh: self
                .zenoh
                .clone()
                .layers(DefaultEndpoint::Connect(DEFAULT_ENDPOINT)),
            keys,
            timeout,
            wait_for_service: timeout,
            name: None,
        })
    }
}

/// The name a robot's default prefix is made from: a URDF file's robot name (what
/// `pfc-service --robot FILE` serves under), else the name given.
pub fn robot_name(robot: &str) -> anyhow::Result<String> {
    if robot == "coman23" || !std::path::Path::new(robot).is_file() {
        return Ok(robot.to_string());
    }
    let model = pfc_dynamics::models::load(robot)
        .with_context(|| format!("reading the robot's name from {robot}"))?;
    Ok(model.name)
}

/// Runs a future on a small multi-threaded tokio runtime (the CLI's commands are one-shot).
pub fn block_on<F: std::future::Future>(f: F) -> anyhow::Result<F::Output> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    Ok(rt.block_on(f))
}
