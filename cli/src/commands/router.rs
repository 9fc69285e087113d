//! `pfc router`: a Zenoh router, for runs whose service, sim and clients reach each other only
//! through it (other machines, other networks). Any Zenoh router works as well (`zenohd`).

use anyhow::Context;
use pfc_net::{DefaultEndpoint, Mode, ZenohCli, DEFAULT_ENDPOINT};

/// Arguments of `pfc router`.
#[derive(clap::Args, Debug)]
pub struct RouterArgs {
    /// Endpoints (default: listen on tcp/127.0.0.1:7447; tcp/0.0.0.0:7447 for every
    /// interface). `--mode` is always router.
    #[command(flatten)]
    pub zenoh: ZenohCli,
}

/// The router's Zenoh configuration: the layers of `args` (e.g. `--config
/// deploy/zenoh/router.json5`), in router mode. [`run`] opens a session on it; the tests open
/// the same one.
pub fn zenoh_config(args: RouterArgs) -> anyhow::Result<zenoh::Config> {
    let mut zenoh = args.zenoh;
    zenoh.mode = Some(Mode::Router);
    if zenoh.listen.is_empty() && zenoh.config.is_none() {
        zenoh.listen.push(DEFAULT_ENDPOINT.to_string());
    }
    let zenoh = zenoh.layers(DefaultEndpoint::Listen(DEFAULT_ENDPOINT));
    Ok(zenoh.build()?)
}

/// Runs the router until Ctrl-C or SIGTERM.
pub fn run(args: RouterArgs) -> anyhow::Result<()> {
    let mut listen = args.zenoh.listen.clone();
    if listen.is_empty() && args.zenoh.config.is_none() {
        listen.push(DEFAULT_ENDPOINT.to_string());
    }
    let config = zenoh_config(args)?;
    crate::args::block_on(async move {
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
