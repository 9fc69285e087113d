//! The network arguments every `pfc` network command takes.

use std::path::PathBuf;
use std::time::Duration;

use pfc_proto::keys::Keys;

use super::{ClientConfig, Mode, ZenohArgs};

/// The endpoint the service listens on, and clients connect to, when no endpoint and no Zenoh
/// configuration file is given (zenoh's usual port, loopback only).
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// Where the service is and how to reach it.
#[derive(clap::Args, Clone, Debug)]
pub struct NetArgs {
    /// The robot: the default prefix is `pfc/<robot>`.
    #[arg(long, default_value = "coman23")]
    pub robot: String,
    /// Key prefix of the service (default `pfc/<robot>`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Zenoh endpoints to connect to (default tcp/127.0.0.1:7447 when neither --connect,
    /// --listen nor --config is given).
    #[arg(long, value_delimiter = ',')]
    pub connect: Vec<String>,
    /// Zenoh endpoints to listen on.
    #[arg(long, value_delimiter = ',')]
    pub listen: Vec<String>,
    /// Zenoh mode: peer, client or router.
    #[arg(long)]
    pub mode: Option<Mode>,
    /// A Zenoh JSON5 configuration file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Zenoh configuration override KEY:VALUE (VALUE in JSON5), applied last (repeatable).
    #[arg(long)]
    pub cfg: Vec<String>,
    /// How long to wait for a reply (and for the service at start), ms.
    #[arg(long, default_value_t = 3000)]
    pub timeout_ms: u64,
}

impl NetArgs {
    /// The client configuration these arguments describe.
    pub fn client_config(&self) -> anyhow::Result<ClientConfig> {
        let keys = match &self.prefix {
            Some(p) => Keys::new(p)?,
            None => Keys::for_robot(&self.robot)?,
        };
        let mut connect = self.connect.clone();
        if connect.is_empty() && self.listen.is_empty() && self.config.is_none() {
            connect.push(DEFAULT_ENDPOINT.to_string());
        }
        let timeout = Duration::from_millis(self.timeout_ms);
        Ok(ClientConfig {
            zenoh: ZenohArgs {
                config_file: self.config.clone(),
                mode: self.mode,
                connect,
                listen: self.listen.clone(),
                cfg: self.cfg.clone(),
            },
            keys,
            timeout,
            wait_for_service: timeout,
            name: None,
        })
    }
}

/// Runs a future on a small multi-threaded tokio runtime (the CLI's commands are one-shot).
pub fn block_on<F: std::future::Future>(f: F) -> anyhow::Result<F::Output> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    Ok(rt.block_on(f))
}
