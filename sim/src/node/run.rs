//! The link's run protocol: wait for the service, start a run (and repeat the request until
//! both sides see each other's subscribers), resume on a restarted service, and apply the
//! scenario's changes as configuration requests (retried while the service refuses them as
//! rate-limited, up to [`RATE_LIMIT_RETRY`]).

use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_net::QueryError;
use pfc_proto::config::ConfigChange;
use pfc_proto::messages::{
    decode, encode, ConfigReply, ConfigRequest, RejectKind, RunReply, RunRequest, PROTOCOL_VERSION,
};
use zenoh::Wait;

use super::link::ZenohLink;
use super::session::zerr;
use super::ConnectError;
use crate::runner::LinkError;

/// How long (wall clock) a scenario change refused as `rate_limited` is retried, with the
/// same request id, before the change is given up as refused (the run then fails, naming
/// it). The run's sim has a rate bucket of its own on the service (see the service's
/// `core/limits.rs`), so a refusal only comes from the sim's own excess; its bucket refills
/// within 1 / `config_rate` s (1 ms by default), well inside this bound. The sim's time stands
/// still meanwhile (lock-step or real time, the change is applied before the step at its time).
pub const RATE_LIMIT_RETRY: Duration = Duration::from_secs(2);

impl ZenohLink {
    /// Waits (up to the connect timeout) for the service's liveliness token.
    pub(super) fn wait_for_service(&self) -> Result<(), ConnectError> {
        let start = Instant::now();
        let key = self.cfg.keys.alive_service();
        while start.elapsed() < self.cfg.connect_timeout {
            let replies = self
                .net
                .session
                .liveliness()
                .get(&key)
                .timeout(Duration::from_millis(250))
                .wait()
                .map_err(zerr("querying liveliness"))?;
            if replies.recv().is_ok_and(|r| r.result().is_ok()) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Err(self.no_service("no liveliness token <prefix>/alive/service"))
    }

    fn no_service(&self, what: &'static str) -> ConnectError {
        ConnectError::NoService {
            prefix: self.cfg.keys.prefix().to_string(),
            secs: self.cfg.connect_timeout.as_secs_f64(),
            what,
        }
    }

    /// Starts the run, repeating the request until the service sees our subscribers and we
    /// see its state subscriber.
    pub(super) fn start_run(
        &mut self,
        q0: &DVector<f64>,
        v0: &DVector<f64>,
    ) -> Result<(), ConnectError> {
        let start = Instant::now();
        while start.elapsed() < self.cfg.connect_timeout {
            if self.try_run(0.0, q0, v0, self.cfg.request_timeout)? {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(self.no_service("the run was not accepted with our subscribers seen"))
    }

    /// One run request from the state `(t, q, v)` with the scenario's stack: `Ok(true)` when
    /// accepted with the subscribers seen both ways, `Ok(false)` when not yet (no reply, or
    /// not subscribed yet), an error when refused.
    fn try_run(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        timeout: Duration,
    ) -> Result<bool, ConnectError> {
        let request = encode(&RunRequest {
            version: PROTOCOL_VERSION,
            sim: self.cfg.name.clone(),
            robot: self.robot.clone(),
            nq: q.len(),
            nv: v.len(),
            stack: Some(self.stack.clone()),
            diagnostics_every: Some(1),
            t: Some(t),
            q: Some(q.as_slice().to_vec()),
            v: Some(v.as_slice().to_vec()),
        });
        let key = self.cfg.keys.run();
        let bytes = match pfc_net::query(&self.net.session, &key, request, timeout) {
            Ok(bytes) => bytes,
            Err(QueryError::Timeout { .. }) => return Ok(false),
            Err(QueryError::ErrorReply { message, .. }) => {
                return Err(ConnectError::Refused(message))
            }
            Err(QueryError::Zenoh { message, .. }) => {
                return Err(ConnectError::Zenoh(format!("querying the run: {message}")))
            }
            Err(e) => return Err(ConnectError::Refused(e.to_string())),
        };
        let r = decode::<RunReply>(&bytes).map_err(|e| ConnectError::Refused(e.to_string()))?;
        if !r.accepted {
            return Err(ConnectError::Refused(r.error.unwrap_or_default()));
        }
        // Our states and requests carry the run's token from now on.
        self.state.token = r.token;
        Ok(r.subscribed && self.net.state_seen())
    }

    /// Real-time: a service that (re)appeared gets a new run from this state, and the
    /// scenario changes applied so far, in order, at `t`.
    pub(super) fn resume(&mut self, t: f64, q: &DVector<f64>, v: &DVector<f64>) {
        let epoch = self.net.service_epoch();
        if epoch == self.run_epoch {
            return;
        }
        let timeout = Duration::from_secs_f64(self.period * 20.0);
        match self.try_run(t, q, v, timeout) {
            Ok(true) => {
                self.run_epoch = epoch;
                self.books.summary.resumes += 1;
                for change in std::mem::take(&mut self.applied) {
                    // `request` records it again when accepted.
                    let _ = self.request(&change, t);
                }
                self.net.event(
                    t,
                    "the service is back: new run from the current state".into(),
                );
            }
            Ok(false) => {} // Not ready yet: try again at the next step.
            Err(e) => {
                self.run_epoch = epoch;
                self.net
                    .event(t, format!("the service is back but refused the run: {e}"));
            }
        }
    }

    /// Applies `change` at sim time `t` with one configuration request (retried with the same
    /// id while refused as rate-limited, up to [`RATE_LIMIT_RETRY`]), and reports it on
    /// `<prefix>/events`; an accepted change is kept to be replayed on a resumed run.
    pub(super) fn request(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        let request = ConfigRequest {
            version: PROTOCOL_VERSION,
            client: self.cfg.name.clone(),
            id: self.next_id,
            changes: vec![change.clone()],
            t: Some(t),
            token: self.state.token,
        };
        self.next_id += 1;
        let what = serde_json::to_string(change).unwrap_or_default();
        let start = Instant::now();
        let mut tries = 0u32;
        let mut pause = Duration::from_millis(1);
        let result = loop {
            tries += 1;
            let reply = pfc_net::config_request(
                &self.net.session,
                &self.cfg.keys,
                &request,
                self.cfg.request_timeout,
            )
            .map_err(|e| match e {
                QueryError::Timeout { key, timeout } => LinkError::Timeout {
                    what: crate::runner::Awaited::ConfigReply {
                        key,
                        id: request.id,
                    },
                    waited: timeout,
                },
                QueryError::ErrorReply { .. } => LinkError::Refused {
                    reason: e.to_string(),
                },
                _ => LinkError::Disconnected { source: e.into() },
            });
            match reply {
                Ok(ConfigReply { accepted: true, .. }) => break Ok(()),
                Ok(r) if r.kind == Some(RejectKind::RateLimited) => {
                    let why = r.error.unwrap_or_else(|| "rate limited".into());
                    if start.elapsed() >= RATE_LIMIT_RETRY {
                        break Err(LinkError::Refused {
                            reason: format!(
                                "the scenario's change {what} at t = {t} s (request id {}) was still refused as rate-limited after {tries} tries over {:.1} s: {why}",
                                request.id,
                                RATE_LIMIT_RETRY.as_secs_f64()
                            ),
                        });
                    }
                    std::thread::sleep(pause);
                    pause = (pause * 2).min(Duration::from_millis(50));
                }
                Ok(r) => {
                    break Err(LinkError::Refused {
                        reason: r.error.unwrap_or_else(|| "refused".into()),
                    })
                }
                Err(e) => break Err(e),
            }
        };
        match &result {
            Ok(()) => {
                self.applied.push(change.clone());
                self.net.event(t, format!("{what}: accepted"));
            }
            Err(e) => self.net.event(t, format!("{what}: refused: {e}")),
        }
        result
    }
}
