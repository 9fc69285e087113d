//! The link's Zenoh session: what it declares when it connects, and the channels its
//! subscribers fill.
//!
//! - subscribers on `<prefix>/torque` and `<prefix>/diagnostics`, whose callbacks decode each
//!   message and hand it over a bounded channel to the sim's thread (a malformed one is no
//!   answer, so the step times out or falls back);
//! - publishers on `<prefix>/state` (real-time priority, express, blocking), `<prefix>/trace`
//!   (lock-step: blocking, so no trace is lost; real-time: dropped rather than waited for) and
//!   `<prefix>/events`;
//! - the scene's queryable on `<prefix>/scene`;
//! - a liveliness subscriber counting the service's tokens (a new one is a restarted service)
//!   and the sim's own token `<prefix>/alive/sim`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver};
use std::sync::Arc;
use std::time::Instant;

use pfc_net::wall_clock_us;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{
    decode, encode, encode_into, Diagnostics, Event, Torque, Trace, PROTOCOL_VERSION,
};
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use super::{ConnectError, LinkConfig, Pacing};

/// Messages queued between a subscriber's callback and the sim's thread.
const QUEUE: usize = 1024;

/// A torque as it arrived: the message, when (and the wall clock then, µs), and when it
/// was decoded.
pub(super) struct Arrived {
    pub torque: Torque,
    pub at: Instant,
    pub wall_us: u64,
    pub decoded: Instant,
}

pub(super) fn zerr(what: &'static str) -> impl Fn(zenoh::Error) -> ConnectError {
    move |e| ConnectError::Zenoh(format!("{what}: {e}"))
}

/// The session and everything declared on it.
pub(super) struct Session {
    pub session: zenoh::Session,
    pub keys: Keys,
    pub state_pub: Publisher<'static>,
    trace_pub: Publisher<'static>,
    events_pub: Publisher<'static>,
    pub torques: Receiver<Arrived>,
    pub diagnostics: Receiver<Diagnostics>,
    /// Bumped by each new service liveliness token.
    service_epoch: Arc<AtomicU64>,
    _token: zenoh::liveliness::LivelinessToken,
    /// The sim's name, the source of its events.
    name: String,
}

impl Session {
    /// Opens the session of `cfg` and declares everything; `scene` is served on
    /// `<prefix>/scene` (and put once by [`Session::put_scene`]).
    pub fn open(cfg: &LinkConfig, scene: Vec<u8>) -> Result<Self, ConnectError> {
        let session = zenoh::open(cfg.zenoh.build()?)
            .wait()
            .map_err(zerr("opening the session"))?;
        let keys = cfg.keys.clone();

        let (torque_tx, torques) = sync_channel::<Arrived>(QUEUE);
        session
            .declare_subscriber(keys.torque())
            .callback(move |sample| {
                let (at, wall_us) = (Instant::now(), wall_clock_us());
                if let Ok(torque) = decode::<Torque>(&sample.payload().to_bytes()) {
                    let _ = torque_tx.try_send(Arrived {
                        torque,
                        at,
                        wall_us,
                        decoded: Instant::now(),
                    });
                }
            })
            .background()
            .wait()
            .map_err(zerr("subscribing to the torque"))?;
        let (diag_tx, diagnostics) = sync_channel::<Diagnostics>(QUEUE);
        session
            .declare_subscriber(keys.diagnostics())
            .callback(move |sample| {
                if let Ok(d) = decode::<Diagnostics>(&sample.payload().to_bytes()) {
                    let _ = diag_tx.try_send(d);
                }
            })
            .background()
            .wait()
            .map_err(zerr("subscribing to the diagnostics"))?;
        let state_pub = session
            .declare_publisher(keys.state())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .wait()
            .map_err(zerr("declaring the state publisher"))?;
        let trace_pub = session
            .declare_publisher(keys.trace())
            // Lock-step waits anyway: lose no trace. Real time never waits for a watcher.
            .congestion_control(match cfg.pacing {
                Pacing::LockStep => CongestionControl::Block,
                Pacing::RealTime(_) => CongestionControl::Drop,
            })
            .priority(Priority::DataLow)
            .wait()
            .map_err(zerr("declaring the trace publisher"))?;
        let events_pub = session
            .declare_publisher(keys.events())
            .wait()
            .map_err(zerr("declaring the events publisher"))?;
        {
            let key = keys.scene();
            session
                .declare_queryable(keys.scene())
                .callback(move |query| {
                    let _ = query.reply(key.as_str(), scene.clone()).wait();
                })
                .background()
                .wait()
                .map_err(zerr("declaring the scene queryable"))?;
        }
        // A service token that appears after we started is a service (re)started.
        let service_epoch = Arc::new(AtomicU64::new(0));
        {
            let epoch = service_epoch.clone();
            session
                .liveliness()
                .declare_subscriber(keys.alive_service())
                .callback(move |sample| {
                    if sample.kind() == zenoh::sample::SampleKind::Put {
                        epoch.fetch_add(1, Ordering::Relaxed);
                    }
                })
                .background()
                .wait()
                .map_err(zerr("subscribing to the service's liveliness"))?;
        }
        let token = session
            .liveliness()
            .declare_token(keys.alive_sim())
            .wait()
            .map_err(zerr("declaring the liveliness token"))?;
        Ok(Self {
            session,
            keys,
            state_pub,
            trace_pub,
            events_pub,
            torques,
            diagnostics,
            service_epoch,
            _token: token,
            name: cfg.name.clone(),
        })
    }

    /// The number of service liveliness tokens seen so far.
    pub fn service_epoch(&self) -> u64 {
        self.service_epoch.load(Ordering::Relaxed)
    }

    /// Whether the state publisher sees a subscriber (the service's).
    pub fn state_seen(&self) -> bool {
        self.state_pub
            .matching_status()
            .wait()
            .is_ok_and(|m| m.matching())
    }

    /// Puts the scene once, for whoever listens already.
    pub fn put_scene(&self, scene: Vec<u8>) {
        let _ = self.session.put(self.keys.scene(), scene).wait();
    }

    /// Publishes a trace (encoded into `buf`).
    pub fn put_trace(&self, trace: &Trace, buf: &mut Vec<u8>) {
        encode_into(trace, buf);
        let _ = self.trace_pub.put(buf.as_slice()).wait();
    }

    /// Reports `text` at sim time `t` on `<prefix>/events`.
    pub fn event(&self, t: f64, text: String) {
        let e = Event {
            version: PROTOCOL_VERSION,
            t,
            source: self.name.clone(),
            text,
        };
        let _ = self.events_pub.put(encode(&e)).wait();
    }

    /// Closes the session.
    pub fn close(self) {
        let _ = self.session.close().wait();
    }
}
