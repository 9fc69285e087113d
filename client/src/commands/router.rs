//! `pfc router`: a Zenoh router, for runs whose service, sim and clients reach each other only
//! through it (other machines, other networks). Any Zenoh router works as well (`zenohd`).

use std::path::PathBuf;

use anyhow::Context;
use pfc_service::node::{Mode, ZenohArgs};

/// Where the router listens when no endpoint and no Zenoh file is given.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Arguments of `pfc router`.
#[derive(clap::Args, Debug)]
pub struct RouterArgs {
    /// Endpoints to listen on (default tcp/127.0.0.1:7447; tcp/0.0.0.0:7447 for every
    /// interface).
    #[arg(long, value_delimiter = ',')]
    pub listen: Vec<String>,
    /// Other routers to connect to.
    #[arg(long, value_delimiter = ',')]
    pub connect: Vec<String>,
    /// A Zenoh JSON5 configuration file (e.g. with access-control rules).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Zenoh configuration override KEY:VALUE (VALUE in JSON5), applied last (repeatable).
    #[arg(long)]
    pub cfg: Vec<String>,
}

/// Runs the router until Ctrl-C or SIGTERM.
pub fn run(args: RouterArgs) -> anyhow::Result<()> {
    let mut listen = args.listen;
    if listen.is_empty() && args.config.is_none() {
        listen.push(DEFAULT_LISTEN.to_string());
    }
    let zenoh = ZenohArgs {
        config_file: args.config,
        mode: Some(Mode::Router),
        connect: args.connect,
        listen: listen.clone(),
        cfg: args.cfg,
    };
    let config = zenoh.build()?;
    crate::net::args::block_on(async move {
        let session = zenoh::open(config)
            .await
            .map_err(|e| anyhow::anyhow!("opening the router session: {e}"))?;
        eprintln!(
            "pfc router: listening on {}, zenoh id {}",
            if listen.is_empty() {
                "the configured endpoints".to_string()
            } else {
                listen.join(", ")
            },
            session.zid()
        );
        wait_for_signal().await.context("waiting for a signal")?;
        eprintln!("pfc router: stopping");
        session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing the session: {e}"))
    })?
}

async fn wait_for_signal() -> std::io::Result<()> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate())?;
    tokio::select! {
        r = tokio::signal::ctrl_c() => r,
        _ = term.recv() => Ok(()),
    }
}
