//! [`Recording`]: a [`Bridge`] with a Zenoh session and a tokio runtime of its own, for
//! synchronous callers such as `pfc demo`.
//!
//! Zenoh peers do not forward for one another, so the recording's session must meet both
//! publishers directly: it connects to the service's endpoint (diagnostics) and listens on a
//! free loopback port of its own, [`Recording::endpoint`], that the sim connects to (traces,
//! scene, events): add it to the sim link's `zenoh.connect`.

use std::net::TcpListener;

use pfc_proto::keys::Keys;

use super::{Bridge, BridgeProgress, RecordError, RecordOptions, RecordSummary, Sink};
use pfc_client::ZenohArgs;

/// A recording running on its own session and runtime (see the module docs).
pub struct Recording {
    rt: tokio::runtime::Runtime,
    session: Option<zenoh::Session>,
    bridge: Option<Bridge>,
    endpoint: String,
}

impl Recording {
    /// Opens a peer session (multicast scouting off) listening on a free port of 127.0.0.1
    /// and connecting to the endpoints `connect` (e.g. the service's `tcp/127.0.0.1:<port>`),
    /// and starts a [`Bridge`] on it.
    pub fn start(
        connect: &[&str],
        keys: &Keys,
        sink: Sink,
        opts: RecordOptions,
    ) -> Result<Self, RecordError> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .map_err(|e| RecordError::Thread(format!("starting its runtime: {e}")))?;
        // A port the OS says is free now; a race with another program is reported by zenoh.
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(|e| RecordError::Zenoh(format!("finding a free port: {e}")))?
            .port();
        let listen = format!("127.0.0.1:{port}");
        let config = ZenohArgs {
            listen: vec![format!("tcp/{listen}")],
            connect: connect.iter().map(|e| e.to_string()).collect(),
            ..ZenohArgs::default()
        }
        .build()
        .map_err(|e| RecordError::Zenoh(e.to_string()))?;
        let (session, bridge) = rt.block_on(async {
            let session = zenoh::open(config)
                .await
                .map_err(|e| RecordError::Zenoh(format!("opening the session: {e}")))?;
            let bridge = Bridge::start(&session, keys, sink, opts).await?;
            Ok::<_, RecordError>((session, bridge))
        })?;
        Ok(Self {
            rt,
            session: Some(session),
            bridge: Some(bridge),
            endpoint: format!("tcp/{listen}"),
        })
    }

    /// The endpoint this recording listens on (`tcp/127.0.0.1:<port>`), for the sim.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// Live counters.
    pub fn progress(&self) -> BridgeProgress {
        self.bridge
            .as_ref()
            .map(Bridge::progress)
            .unwrap_or_default()
    }

    /// Waits up to `timeout` for `n` payloads in all to have arrived (the last ones of a run
    /// may still be on their way when the run returns).
    pub fn wait_for(&self, n: u64, timeout: std::time::Duration) -> bool {
        let progress = self.progress();
        let end = std::time::Instant::now() + timeout;
        while progress.received() < n {
            if std::time::Instant::now() >= end {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        true
    }

    /// Waits until nothing has arrived for `quiet`, for at most `max` (the last messages of a
    /// run may still be on their way when it returns).
    pub fn settle(&self, quiet: std::time::Duration, max: std::time::Duration) {
        let progress = self.progress();
        let end = std::time::Instant::now() + max;
        let (mut seen, mut since) = (progress.received(), std::time::Instant::now());
        while std::time::Instant::now() < end && since.elapsed() < quiet {
            std::thread::sleep(std::time::Duration::from_millis(10));
            let n = progress.received();
            if n != seen {
                (seen, since) = (n, std::time::Instant::now());
            }
        }
    }

    /// Records everything received, flushes the sink, closes the session.
    pub fn finish(mut self) -> Result<RecordSummary, RecordError> {
        let bridge = self.bridge.take().expect("finished once");
        let session = self.session.take().expect("finished once");
        self.rt.block_on(async {
            let summary = bridge.finish().await;
            let _ = session.close().await;
            summary
        })
    }
}
