//! [`DemoService`]: the real service node in this process, on a free loopback port, in a
//! Zenoh session of its own: what `pfc demo` runs the sim against, and what the tests start a
//! service with.

use std::net::TcpListener;

use anyhow::Context;
use pfc_proto::keys::Keys;
use pfc_service::node::{self, NodeConfig, ZenohArgs};
use pfc_sim::node::LinkConfig;
use pfc_sim::scenario::Scenario;

/// A service node serving a scenario's robot on a free loopback port, in this process but in
/// its own Zenoh session.
pub struct DemoService {
    rt: tokio::runtime::Runtime,
    node: Option<node::Node>,
    endpoint: String,
    keys: Keys,
    low_latency: bool,
}

impl DemoService {
    /// Starts the service for `scenario`'s robot (its controller model, not the plant's)
    /// with its stack on a free port, its link to the sim on zenoh's low-latency transport
    /// ([`ZenohArgs::low_latency`], as `pfc-service` and `pfc-sim` default to).
    pub fn start(scenario: &Scenario) -> anyhow::Result<Self> {
        Self::start_with(scenario, true)
    }

    /// [`DemoService::start`], on zenoh's ordinary transport unless `low_latency`.
    pub fn start_with(scenario: &Scenario, low_latency: bool) -> anyhow::Result<Self> {
        // A port the OS says is free now; a race with another program is reported by zenoh.
        let port = TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
        Self::start_on(scenario, port, low_latency)
    }

    /// The same on 127.0.0.1:`port`.
    pub fn start_on(scenario: &Scenario, port: u16, low_latency: bool) -> anyhow::Result<Self> {
        let address = format!("127.0.0.1:{port}");
        let mut config = NodeConfig::new(scenario.controller_model()?, scenario.stack.clone());
        config.zenoh = ZenohArgs::tcp(&[&address], &[]);
        config.zenoh.low_latency = low_latency;
        Self::start_node(config, format!("tcp/{address}"))
    }

    /// The service node of `config` (its own Zenoh layers, e.g. a client of a router with
    /// credentials), in this process; `endpoint` is where [`DemoService::link_config`]
    /// connects.
    pub fn start_node(config: NodeConfig, endpoint: String) -> anyhow::Result<Self> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .context("starting the tokio runtime")?;
        let keys = config.keys.clone();
        let low_latency = config.zenoh.low_latency;
        let node = rt
            .block_on(node::start(config))
            .with_context(|| format!("starting the service on {endpoint}"))?;
        Ok(Self {
            rt,
            node: Some(node),
            endpoint,
            keys,
            low_latency,
        })
    }

    /// The port the service listens on.
    pub fn port(&self) -> u16 {
        self.endpoint
            .rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0)
    }

    /// The endpoint the service listens on.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// A lock-step link configuration reaching this service (a session of its own, on the
    /// service's transport).
    pub fn link_config(&self) -> LinkConfig {
        let zenoh = ZenohArgs {
            connect: vec![self.endpoint.clone()],
            low_latency: self.low_latency,
            ..ZenohArgs::default()
        };
        let mut cfg = LinkConfig::new(self.keys.clone(), zenoh);
        cfg.name = format!("pfc-demo-sim-{}", std::process::id());
        cfg
    }

    /// The service's status now.
    pub fn status(&self) -> Option<pfc_proto::messages::StatusReply> {
        self.node.as_ref().map(|n| n.status())
    }

    /// Stops the service.
    pub fn stop(mut self) {
        if let Some(node) = self.node.take() {
            self.rt.block_on(node.close());
        }
    }
}
