//! A typed async client of the pfc service over Zenoh: what a program that drives a running
//! service needs, and nothing of the service, the simulator or Rerun (the `pfc` CLI,
//! `pfc-cli`, is built on it).
//!
//! Every change is a query on `<prefix>/config` carrying a
//! [`ConfigRequest`](pfc_proto::messages::ConfigRequest) with this client's name and the next
//! request id; an accepted change returns its [`ConfigReply`], a refused one
//! [`ClientError::Rejected`] with the service's words.
//!
//! ```no_run
//! # async fn f() -> Result<(), pfc_client::ClientError> {
//! use pfc_client::{ClientConfig, PfcClient, ZenohArgs};
//! let mut config = ClientConfig::for_robot("coman23");
//! config.zenoh = ZenohArgs::tcp(&[], &["127.0.0.1:7447"]);
//! let client = PfcClient::connect(config).await?;
//! client.set_force("r_hand", 0, 20.0, 1.0).await?;
//! let status = client.status().await?;
//! println!("{:?} after {} states", status.health, status.counters.states);
//! let mut diagnostics = client.watch().await?;
//! while let Some(d) = diagnostics.next().await {
//!     println!("t = {}", d?.t);
//! }
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use pfc_net::QueryError;
use pfc_proto::config::{ConfigChange, ContactConfig, ForceGains};
use pfc_proto::keys::Keys;
use pfc_proto::messages::{
    decode, encode, ConfigReply, ConfigRequest, DecodeError, Diagnostics, StatusReply,
    StatusRequest, PROTOCOL_VERSION,
};

/// The Zenoh configuration layers (one set of rules for every participant: [`pfc_net`]).
pub use pfc_net::{zenoh_config, Mode, ZenohArgs, ZenohConfigError};

/// How to reach a service.
#[derive(Clone, Debug)]
pub struct ClientConfig {
    /// The Zenoh configuration layers.
    pub zenoh: ZenohArgs,
    /// The service's keys.
    pub keys: Keys,
    /// How long a request waits for its reply.
    pub timeout: Duration,
    /// How long [`PfcClient::connect`] waits for the service's liveliness token (zero: do
    /// not wait).
    pub wait_for_service: Duration,
    /// The client's name in requests (default: `pfc-client-<pid>-<random>`).
    pub name: Option<String>,
}

impl ClientConfig {
    /// The default keys of `robot` (`pfc/<robot>`), a 2 s timeout, the default Zenoh layers.
    ///
    /// # Panics
    /// If `robot` is not a valid key chunk.
    pub fn for_robot(robot: &str) -> Self {
        Self::new(Keys::for_robot(robot).expect("a valid robot name"))
    }

    /// A configuration for `keys`.
    pub fn new(keys: Keys) -> Self {
        Self {
            zenoh: ZenohArgs::default(),
            keys,
            timeout: Duration::from_secs(2),
            wait_for_service: Duration::from_secs(3),
            name: None,
        }
    }
}

/// What went wrong with a request.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClientError {
    /// A Zenoh configuration layer was refused.
    #[error(transparent)]
    Config(#[from] ZenohConfigError),
    /// Zenoh failed.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// No service's liveliness token was seen.
    #[error("no pfc-service is alive under '{prefix}' (no token on {key} within {waited:?}); check --prefix and the endpoints (--connect)")]
    NoService {
        /// The prefix.
        prefix: String,
        /// The token's key.
        key: String,
        /// How long it waited.
        waited: Duration,
    },
    /// No reply in time.
    #[error("no reply on {key} within {timeout:?}")]
    Timeout {
        /// The key queried.
        key: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The service refused the request.
    #[error("the service refused the request: {}", .0.error.as_deref().unwrap_or("(no reason given)"))]
    Rejected(Box<ConfigReply>),
    /// A reply that does not decode.
    #[error("bad reply: {0}")]
    Decode(#[from] DecodeError),
    /// An error reply from the queryable.
    #[error("error reply on {key}: {message}")]
    ErrorReply {
        /// The key queried.
        key: String,
        /// Its payload, as text.
        message: String,
    },
}

/// A connected client.
pub struct PfcClient {
    session: zenoh::Session,
    keys: Keys,
    timeout: Duration,
    name: String,
    next_id: AtomicU64,
}

impl From<QueryError> for ClientError {
    fn from(e: QueryError) -> Self {
        match e {
            QueryError::Timeout { key, timeout } => ClientError::Timeout { key, timeout },
            QueryError::ErrorReply { key, message } => ClientError::ErrorReply { key, message },
            QueryError::Decode(e) => ClientError::Decode(e),
            QueryError::Zenoh { message, .. } => {
                ClientError::Zenoh(format!("sending the query: {message}"))
            }
            e => ClientError::Zenoh(e.to_string()),
        }
    }
}

fn zerr(what: &'static str) -> impl Fn(zenoh::Error) -> ClientError {
    move |e| ClientError::Zenoh(format!("{what}: {e}"))
}

impl PfcClient {
    /// Opens a Zenoh session and waits (up to `wait_for_service`) until the service's
    /// liveliness token is visible, so that the first request finds its queryable.
    pub async fn connect(config: ClientConfig) -> Result<Self, ClientError> {
        let session = zenoh::open(config.zenoh.build()?)
            .await
            .map_err(zerr("opening the session"))?;
        let name = config.name.clone().unwrap_or_else(default_name);
        let client = Self {
            session,
            keys: config.keys,
            timeout: config.timeout,
            name,
            next_id: AtomicU64::new(1),
        };
        if !config.wait_for_service.is_zero() {
            client.wait_for_service(config.wait_for_service).await?;
        }
        Ok(client)
    }

    async fn wait_for_service(&self, wait: Duration) -> Result<(), ClientError> {
        let key = self.keys.alive_service();
        let deadline = Instant::now() + wait;
        loop {
            let replies = self
                .session
                .liveliness()
                .get(&key)
                .timeout(Duration::from_millis(250))
                .await
                .map_err(zerr("querying liveliness"))?;
            if let Ok(reply) = replies.recv_async().await {
                if reply.result().is_ok() {
                    return Ok(());
                }
            }
            if Instant::now() >= deadline {
                return Err(ClientError::NoService {
                    prefix: self.keys.prefix().to_string(),
                    key,
                    waited: wait,
                });
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// The keys this client talks to.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// This client's name in its requests.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sends a query with `payload` on `key` and returns the first reply's payload.
    pub async fn query_raw(&self, key: &str, payload: Vec<u8>) -> Result<Vec<u8>, ClientError> {
        Ok(pfc_net::query_async(&self.session, key, payload, self.timeout).await?)
    }

    /// Applies `changes` as one transaction; `Err(Rejected)` if the service refused any (then
    /// none is applied).
    pub async fn configure(&self, changes: Vec<ConfigChange>) -> Result<ConfigReply, ClientError> {
        self.configure_at(changes, None).await
    }

    /// [`PfcClient::configure`] at sim time `t` (`None`: the last state's time; a time before
    /// it is refused).
    pub async fn configure_at(
        &self,
        changes: Vec<ConfigChange>,
        t: Option<f64>,
    ) -> Result<ConfigReply, ClientError> {
        let request = ConfigRequest {
            version: PROTOCOL_VERSION,
            client: self.name.clone(),
            id: self.next_id.fetch_add(1, Ordering::Relaxed),
            changes,
            t,
            token: None,
        };
        let reply =
            pfc_net::config_request_async(&self.session, &self.keys, &request, self.timeout)
                .await?;
        if reply.accepted {
            Ok(reply)
        } else {
            Err(ClientError::Rejected(Box::new(reply)))
        }
    }

    /// Ramps a contact row's force target to `target` (N, N·m for moment rows) over
    /// `duration` s; a supporting row becomes force-controlled from its measured force.
    pub async fn set_force(
        &self,
        contact: &str,
        row: usize,
        target: f64,
        duration: f64,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::SetForce {
            contact: contact.into(),
            row,
            target,
            duration,
        }])
        .await
    }

    /// Turns a force-controlled row back into a supporting row.
    pub async fn support_row(&self, contact: &str, row: usize) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::SupportRow {
            contact: contact.into(),
            row,
        }])
        .await
    }

    /// Ramps the COM target (m, world) over `duration` s; `task` defaults to the first COM task.
    pub async fn set_com(
        &self,
        target: [f64; 3],
        duration: f64,
        task: Option<&str>,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::SetCom {
            task: task.map(String::from),
            target,
            duration,
        }])
        .await
    }

    /// Makes a contact: added once touching (or at once if `immediate`), its force ramped
    /// from the measured one over `duration` s; `release_task` is removed when it touches.
    pub async fn add_contact(
        &self,
        contact: ContactConfig,
        duration: f64,
        release_task: Option<&str>,
        immediate: bool,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::AddContact {
            contact,
            duration,
            release_task: release_task.map(String::from),
            immediate,
        }])
        .await
    }

    /// Breaks a contact: its force ramps to zero over `duration` s, then it is removed.
    pub async fn remove_contact(
        &self,
        contact: &str,
        duration: f64,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::RemoveContact {
            contact: contact.into(),
            duration,
        }])
        .await
    }

    /// Ramps a task's gains over `duration` s (`kd` default `2·√kp`).
    pub async fn set_gains(
        &self,
        task: &str,
        kp: f64,
        kd: Option<f64>,
        duration: f64,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::SetGains {
            task: task.into(),
            kp,
            kd,
            duration,
        }])
        .await
    }

    /// Sets the force-feedback gains of a contact's force-controlled rows, at once.
    pub async fn set_force_gains(
        &self,
        contact: &str,
        gains: ForceGains,
    ) -> Result<ConfigReply, ClientError> {
        self.configure(vec![ConfigChange::SetForceGains {
            contact: contact.into(),
            gains,
        }])
        .await
    }

    /// The service's status.
    pub async fn status(&self) -> Result<StatusReply, ClientError> {
        let request = StatusRequest {
            version: PROTOCOL_VERSION,
        };
        let bytes = self
            .query_raw(&self.keys.status(), encode(&request))
            .await?;
        Ok(decode(&bytes)?)
    }

    /// Subscribes to the diagnostics stream. The subscription keeps the last 256 messages: a
    /// slow reader loses the oldest, never slows the service.
    pub async fn watch(&self) -> Result<DiagnosticsStream, ClientError> {
        let sub = self
            .session
            .declare_subscriber(self.keys.diagnostics())
            .with(zenoh::handlers::RingChannel::new(256))
            .await
            .map_err(zerr("subscribing to diagnostics"))?;
        Ok(DiagnosticsStream { sub })
    }

    /// Closes the session.
    pub async fn close(self) -> Result<(), ClientError> {
        self.session
            .close()
            .await
            .map_err(zerr("closing the session"))
    }
}

/// The diagnostics published by the service, as they come.
pub struct DiagnosticsStream {
    sub: zenoh::pubsub::Subscriber<zenoh::handlers::RingChannelHandler<zenoh::sample::Sample>>,
}

impl DiagnosticsStream {
    /// The next diagnostics message (`None` once the session is closed); a payload that does
    /// not decode is returned as an error, and the stream goes on.
    pub async fn next(&mut self) -> Option<Result<Diagnostics, DecodeError>> {
        let sample = self.sub.recv_async().await.ok()?;
        Some(decode(&sample.payload().to_bytes()))
    }
}

fn default_name() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    format!("pfc-client-{}-{nanos:08x}", std::process::id())
}
