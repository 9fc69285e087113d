//! The Zenoh node of the service: the controller behind the keys of [`pfc_proto::keys`].
//!
//! - `<prefix>/state` (subscriber): each [`State`](pfc_proto::messages::State) is decoded,
//!   checked and stepped **in the subscriber's callback**, synchronously, and the
//!   [`Torque`](pfc_proto::messages::Torque) answering its `seq` is published from there at
//!   once (express, real-time priority, blocking congestion control): no task hop in the loop.
//! - `<prefix>/config` (queryable): each [`ConfigRequest`](pfc_proto::messages::ConfigRequest)
//!   is applied at the last state's time, as one transaction, and answered with a
//!   [`ConfigReply`](pfc_proto::messages::ConfigReply).
//! - `<prefix>/status` (queryable): a [`StatusReply`](pfc_proto::messages::StatusReply).
//! - `<prefix>/run` (queryable): a sim's [`RunRequest`](pfc_proto::messages::RunRequest)
//!   starts a new run (a new controller from the request's stack at the next state, the
//!   sequence books reset), answered with a [`RunReply`](pfc_proto::messages::RunReply).
//! - `<prefix>/diagnostics`: every `diagnostics_every`-th successful step, encoded and
//!   published by a tokio task off the control path (dropped and counted when it falls behind).
//! - `<prefix>/alive/service`: a liveliness token while the node runs.
//!
//! Bad input never stops the loop: see [`core::Core`] for what is ignored (no torque) and what
//! is answered with a hold (the last good torque, flagged `hold`, with the reason).
//!
//! ```no_run
//! # async fn f() -> Result<(), pfc_service::node::NodeError> {
//! use pfc_service::node::{NodeConfig, ZenohArgs};
//! let model = pfc_dynamics::models::coman23();
//! let mut config = NodeConfig::new(model, pfc_service::node::default_stack());
//! config.zenoh = ZenohArgs::tcp(&["127.0.0.1:7447"], &[]);
//! let node = pfc_service::node::start(config).await?;
//! // ... the sim publishes states on pfc/coman23/state ...
//! node.close().await;
//! # Ok(()) }
//! ```

pub mod core;

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use pfc_dynamics::Model;
use pfc_proto::config::{ContactConfig, StackConfig, TaskConfig};
use pfc_proto::keys::{KeyError, Keys};
use pfc_proto::messages::{encode, encode_into, Diagnostics, StatusReply};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

pub use self::core::{Core, CoreSettings, StateOutcome};
use crate::ControlError;
/// The Zenoh configuration layers (one set of rules for every participant: [`pfc_net`]).
pub use pfc_net::{Mode, ZenohArgs, ZenohConfigError};

/// Everything a node needs.
#[derive(Clone, Debug)]
pub struct NodeConfig {
    /// The robot model.
    pub model: Model,
    /// The robot's name (status reports it; the default prefix is `pfc/<robot>`).
    pub robot: String,
    /// The stack the controller starts with at the first valid state.
    pub stack: StackConfig,
    /// The keys served.
    pub keys: Keys,
    /// The Zenoh configuration layers.
    pub zenoh: ZenohArgs,
    /// Rates and thresholds.
    pub settings: CoreSettings,
}

impl NodeConfig {
    /// A node for `model` under `pfc/<model name>`, default settings, the default Zenoh layers.
    ///
    /// # Panics
    /// If the model's name is not a valid key chunk (use [`NodeConfig::with_prefix`] then).
    pub fn new(model: Model, stack: StackConfig) -> Self {
        let robot = model.name.clone();
        let keys = Keys::for_robot(&robot).expect("the model's name is a valid key chunk");
        Self {
            model,
            robot,
            stack,
            keys,
            zenoh: ZenohArgs::default(),
            settings: CoreSettings::default(),
        }
    }

    /// The same under another prefix.
    pub fn with_prefix(mut self, prefix: &str) -> Result<Self, KeyError> {
        self.keys = Keys::new(prefix)?;
        Ok(self)
    }
}

/// Why a node could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// A Zenoh configuration layer was refused.
    #[error(transparent)]
    Config(#[from] ZenohConfigError),
    /// Zenoh failed (opening the session, declaring a key).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The initial stack can never work with this model.
    #[error("the initial stack is refused: {0}")]
    Stack(#[from] ControlError),
}

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> NodeError + '_ {
    move |e| NodeError::Zenoh(format!("{what}: {e}"))
}

/// A running node. Dropping it without [`Node::close`] stops it too, less politely.
pub struct Node {
    core: Arc<Mutex<Core>>,
    keys: Keys,
    session: zenoh::Session,
    _token: zenoh::liveliness::LivelinessToken,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

fn lock(core: &Mutex<Core>) -> MutexGuard<'_, Core> {
    // A panic while holding the lock cannot leave the books inconsistent in a way that
    // matters more than stopping the robot: keep serving.
    core.lock().unwrap_or_else(|p| p.into_inner())
}

/// Declares a queryable on `key` answering each query's payload with `answer(payload)`.
async fn serve(
    session: &zenoh::Session,
    key: String,
    what: &'static str,
    answer: impl Fn(&[u8]) -> Vec<u8> + Send + Sync + 'static,
) -> Result<(), NodeError> {
    let reply_key = key.clone();
    session
        .declare_queryable(key)
        .callback(move |query| {
            let payload = query
                .payload()
                .map(|p| p.to_bytes().into_owned())
                .unwrap_or_default();
            let reply = answer(&payload);
            if let Err(e) = query.reply(reply_key.as_str(), reply).wait() {
                eprintln!("pfc-service: replying to {what}: {e}");
            }
        })
        .background()
        .await
        .map_err(|e| NodeError::Zenoh(format!("declaring the queryable for {what}: {e}")))
}

/// A publisher of the node, shared with the callbacks.
type SharedPublisher = Arc<zenoh::pubsub::Publisher<'static>>;

/// Opens the Zenoh session and serves the keys until [`Node::close`].
pub async fn start(config: NodeConfig) -> Result<Node, NodeError> {
    self::core::check_stack(&config.model, &config.stack)?;
    let zconfig = config.zenoh.build()?;
    let session = zenoh::open(zconfig)
        .await
        .map_err(zerr("opening the session"))?;
    let keys = config.keys.clone();
    let core = Arc::new(Mutex::new(Core::new(
        config.model,
        config.robot,
        keys.prefix().to_string(),
        config.stack,
        config.settings.clone(),
        Instant::now(),
    )));
    let torque_pub = Arc::new(
        session
            .declare_publisher(keys.torque())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .await
            .map_err(zerr("declaring the torque publisher"))?,
    );
    let diag_pub = Arc::new(
        session
            .declare_publisher(keys.diagnostics())
            .congestion_control(CongestionControl::Drop)
            .priority(Priority::DataLow)
            .await
            .map_err(zerr("declaring the diagnostics publisher"))?,
    );
    let (diag_tx, diag_rx) = tokio::sync::mpsc::channel::<Box<Diagnostics>>(64);
    let mut tasks = vec![spawn_diagnostics(core.clone(), diag_pub.clone(), diag_rx)];
    subscribe_state(&session, &keys, core.clone(), torque_pub.clone(), diag_tx).await?;
    serve_requests(&session, &keys, &core, torque_pub, diag_pub).await?;
    let token = session
        .liveliness()
        .declare_token(keys.alive_service())
        .await
        .map_err(zerr("declaring the liveliness token"))?;
    let stale_after = config.settings.stale_after;
    tasks.push(spawn_stale_watch(
        core.clone(),
        stale_after,
        keys.prefix().to_string(),
    ));
    Ok(Node {
        core,
        keys,
        session,
        _token: token,
        tasks,
    })
}

/// Publishes the diagnostics the control path queues, off the control path.
fn spawn_diagnostics(
    core: Arc<Mutex<Core>>,
    diag_pub: SharedPublisher,
    mut diag_rx: tokio::sync::mpsc::Receiver<Box<Diagnostics>>,
) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        while let Some(d) = diag_rx.recv().await {
            let ok = diag_pub.put(encode(&*d)).await.is_ok();
            lock(&core).count_diagnostics(ok);
        }
    })
}

/// Steps each state in the subscriber's callback and publishes the torque from there.
async fn subscribe_state(
    session: &zenoh::Session,
    keys: &Keys,
    core: Arc<Mutex<Core>>,
    torque_pub: SharedPublisher,
    diag_tx: tokio::sync::mpsc::Sender<Box<Diagnostics>>,
) -> Result<(), NodeError> {
    let buf = Mutex::new(Vec::<u8>::with_capacity(1024));
    session
        .declare_subscriber(keys.state())
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            let outcome = lock(&core).on_state(&payload, Instant::now());
            if let StateOutcome::Answer {
                torque,
                diagnostics,
            } = outcome
            {
                let mut buf = buf.lock().unwrap_or_else(|p| p.into_inner());
                encode_into(&torque, &mut buf);
                // A failed put (the session closing) has nobody to tell but the log.
                if let Err(e) = torque_pub.put(buf.as_slice()).wait() {
                    eprintln!("pfc-service: publishing torque seq {}: {e}", torque.seq);
                }
                if let Some(d) = diagnostics {
                    if diag_tx.try_send(d).is_err() {
                        lock(&core).count_diagnostics(false);
                    }
                }
            }
        })
        .background()
        .await
        .map_err(zerr("subscribing to the state"))
}

/// The queryables: config, run (which asks whether the publishers are matched) and status.
async fn serve_requests(
    session: &zenoh::Session,
    keys: &Keys,
    core: &Arc<Mutex<Core>>,
    torque_pub: SharedPublisher,
    diag_pub: SharedPublisher,
) -> Result<(), NodeError> {
    {
        let core = core.clone();
        serve(session, keys.config(), "a config request", move |payload| {
            encode(&lock(&core).on_config(payload, Instant::now()))
        })
        .await?;
    }
    {
        let core = core.clone();
        let matched = |p: &zenoh::pubsub::Publisher<'_>| {
            p.matching_status().wait().is_ok_and(|m| m.matching())
        };
        serve(session, keys.run(), "a run request", move |payload| {
            let reply = lock(&core).on_run(payload, |every_step| {
                matched(&torque_pub) && (!every_step || matched(&diag_pub))
            });
            encode(&reply)
        })
        .await?;
    }
    let core = core.clone();
    serve(session, keys.status(), "a status request", move |payload| {
        encode(&lock(&core).on_status(payload, Instant::now()))
    })
    .await
}

/// Says once when the state stops coming (for more than `stale_after`), and when it is back.
fn spawn_stale_watch(
    core: Arc<Mutex<Core>>,
    stale_after: Duration,
    prefix: String,
) -> tokio::task::JoinHandle<()> {
    let period = (stale_after / 2).max(Duration::from_millis(5));
    tokio::spawn(async move {
        let mut stale = false;
        let mut tick = tokio::time::interval(period);
        loop {
            tick.tick().await;
            let now_stale = lock(&core).is_stale(Instant::now());
            if now_stale != stale {
                stale = now_stale;
                if stale {
                    eprintln!(
                        "pfc-service: {prefix}: no state for more than {} ms: stale",
                        stale_after.as_millis()
                    );
                } else {
                    eprintln!("pfc-service: {prefix}: states are coming again");
                }
            }
        }
    })
}

impl Node {
    /// The keys served.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// The status, as a query on `<prefix>/status` would get it.
    pub fn status(&self) -> StatusReply {
        lock(&self.core).status(Instant::now())
    }

    /// The Zenoh session's id.
    pub fn zid(&self) -> String {
        self.session.zid().to_string()
    }

    /// Stops serving: undeclares everything and closes the session.
    pub async fn close(self) {
        for t in &self.tasks {
            t.abort();
        }
        if let Err(e) = self.session.close().await {
            eprintln!("pfc-service: closing the session: {e}");
        }
    }
}

/// Runs a node until Ctrl-C or SIGTERM.
pub async fn run(config: NodeConfig) -> Result<(), NodeError> {
    let robot = config.robot.clone();
    let (nq, nv) = (config.model.nq, config.model.nv);
    let node = start(config).await?;
    eprintln!(
        "pfc-service: serving {} (robot {robot}, nq {nq}, nv {nv}), zenoh id {}",
        node.keys().prefix(),
        node.zid()
    );
    wait_for_signal().await;
    eprintln!("pfc-service: stopping");
    node.close().await;
    Ok(())
}

async fn wait_for_signal() {
    let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
        Ok(s) => s,
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
            return;
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term.recv() => {}
    }
}

/// The default stack of a biped with `l_sole` and `r_sole` frames (as `coman23`): both feet
/// supporting (6 rows each), the COM held in x and y (Kp 100), and the posture of all `nv`
/// (Kp 10), targets taken from the first state.
pub fn default_stack() -> StackConfig {
    StackConfig {
        contacts: vec![
            ContactConfig::surface("l_foot", "l_sole"),
            ContactConfig::surface("r_foot", "r_sole"),
        ],
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: Default::default(),
    }
}
