//! Configuration requests: size and rate limits (`limits.rs`), one increasing id per client
//! (the run's sim, known by its run token, has books of its own), the changes applied at the
//! last state's time as one transaction.

use std::time::Instant;

use pfc_proto::config::ConfigChange;
use pfc_proto::messages::*;

use super::limits::Limited;
use super::{Core, MAX_CONFIG_BYTES};

/// Largest number of clients whose last request id is remembered.
const MAX_CLIENTS: usize = 4096;

impl Core {
    /// Handles one configuration request payload; the reply says what was applied or why
    /// nothing was.
    pub fn on_config(&mut self, payload: &[u8], now: Instant) -> ConfigReply {
        self.counters.config_requests += 1;
        let reply = ConfigReply {
            version: PROTOCOL_VERSION,
            client: None,
            id: None,
            accepted: false,
            kind: None,
            failed_change: None,
            error: None,
            t: None,
            generation: self.generation,
        };
        match self.admit(payload, reply, now) {
            Ok((req, reply)) => self.apply_request(&req, reply),
            Err(refused) => refused,
        }
    }

    /// Reads a request and checks what is the node's own: its size, version and form, the
    /// client's rate and id, a controller to apply it to. The reply so far comes with it.
    fn admit(
        &mut self,
        payload: &[u8],
        mut reply: ConfigReply,
        now: Instant,
    ) -> Result<(ConfigRequest, ConfigReply), ConfigReply> {
        let req = self.decode_request(payload, &mut reply)?;
        // Answered in the version the client wrote (ConfigReply has the same fields in both).
        reply.version = req.version;
        reply.client = Some(req.client.clone());
        reply.id = Some(req.id);
        if req.client.is_empty() || req.client.len() > 128 {
            self.rejected.config_malformed += 1;
            return Err(self.refuse(
                reply,
                RejectKind::Malformed,
                "'client' must be 1 to 128 characters".into(),
            ));
        }
        // The run's sim: its own bucket and id books, which no other client can drain.
        let run_sim = req.token.is_some() && req.token == self.run_token;
        if let Err(why) = self.check_rate(&req.client, run_sim, now) {
            self.rejected.config_rate_limited += 1;
            return Err(self.refuse(reply, RejectKind::RateLimited, why));
        }
        if let Err(why) = self.check_order(&req, run_sim) {
            self.rejected.config_out_of_order += 1;
            return Err(self.refuse(reply, RejectKind::OutOfOrder, why));
        }
        if self.controller.is_none() {
            self.rejected.config_no_state += 1;
            return Err(self.refuse(
                reply,
                RejectKind::NoState,
                "no state received yet: the controller starts with the first state".into(),
            ));
        }
        if run_sim {
            self.run_last_id = Some(req.id);
        } else {
            self.remember_client(&req.client, req.id, now);
        }
        Ok((req, reply))
    }

    /// The request in `payload`, or the refusal of one too large or that does not parse.
    fn decode_request(
        &mut self,
        payload: &[u8],
        reply: &mut ConfigReply,
    ) -> Result<ConfigRequest, ConfigReply> {
        if payload.len() > MAX_CONFIG_BYTES {
            self.rejected.config_malformed += 1;
            return Err(self.refuse(
                reply.clone(),
                RejectKind::Malformed,
                format!(
                    "request of {} bytes is over the limit of {MAX_CONFIG_BYTES}",
                    payload.len()
                ),
            ));
        }
        decode::<ConfigRequest>(payload).map_err(|e| {
            let kind = match e {
                DecodeError::Version { .. } => {
                    self.rejected.config_version += 1;
                    RejectKind::Version
                }
                _ => {
                    self.rejected.config_malformed += 1;
                    RejectKind::Malformed
                }
            };
            self.refuse(reply.clone(), kind, e.to_string())
        })
    }

    /// Takes a request of `client` (the run's sim when `run_sim`) from its bucket and the
    /// shared one; or says which is empty.
    fn check_rate(&mut self, client: &str, run_sim: bool, now: Instant) -> Result<(), String> {
        let limited = if run_sim {
            self.limits.allow_run(now)
        } else {
            self.limits.allow_client(client, now)
        };
        let Err(which) = limited else {
            return Ok(());
        };
        let (rate, burst) = (self.settings.config_rate, self.settings.config_burst);
        let f = super::limits::TOTAL_FACTOR;
        let who = match which {
            Limited::Own if run_sim => {
                format!("the run's sim '{client}' sent more than {rate}")
            }
            Limited::Own => format!("client '{client}' sent more than {rate}"),
            Limited::Shared => format!("all clients together sent more than {}", rate * f),
        };
        let burst = if which == Limited::Shared {
            burst * f
        } else {
            burst
        };
        Err(format!(
            "{who} requests per second (burst {burst}): retry later with the same id"
        ))
    }

    /// Refuses an id not above the client's previous one.
    fn check_order(&self, req: &ConfigRequest, run_sim: bool) -> Result<(), String> {
        let last = if run_sim {
            self.run_last_id
        } else {
            self.clients.get(&req.client).map(|(last, _)| *last)
        };
        match last {
            Some(last) if req.id <= last => Err(format!(
                "request id {} of client '{}' is not above its previous id {last} (out of order or repeated)",
                req.id, req.client
            )),
            _ => Ok(()),
        }
    }

    /// Applies the changes of an admitted request, all or none, at its time (the last
    /// state's when it gives none).
    fn apply_request(&mut self, req: &ConfigRequest, mut reply: ConfigReply) -> ConfigReply {
        if req.changes.is_empty() {
            self.rejected.config_refused += 1;
            return self.refuse(
                reply,
                RejectKind::Refused,
                "the request has no changes".into(),
            );
        }
        let t = match req.t {
            Some(t) if !t.is_finite() || t < self.last_t => {
                self.rejected.config_refused += 1;
                return self.refuse(
                    reply,
                    RejectKind::Refused,
                    format!(
                        "t = {t} is before the last state's t = {} (or not finite)",
                        self.last_t
                    ),
                );
            }
            Some(t) => t,
            None => self.last_t,
        };
        reply.t = Some(t);
        let controller = self.controller.as_mut().expect("checked on admission");
        if let Err((i, e)) = controller.apply_all(&req.changes, t) {
            self.rejected.config_refused += 1;
            reply.failed_change = Some(i);
            return self.refuse(
                reply,
                RejectKind::Refused,
                format!("change {i} ({}) refused: {e}", op_name(&req.changes[i])),
            );
        }
        self.generation += 1;
        self.counters.config_accepted += 1;
        reply.accepted = true;
        reply.generation = self.generation;
        reply
    }

    fn refuse(&mut self, mut reply: ConfigReply, kind: RejectKind, why: String) -> ConfigReply {
        let error = format!("{why}; the previous configuration is kept");
        self.last_error = Some(format!("config request refused: {error}"));
        reply.accepted = false;
        reply.kind = Some(kind);
        reply.error = Some(error);
        reply.generation = self.generation;
        reply
    }

    fn remember_client(&mut self, client: &str, id: u64, now: Instant) {
        if !self.clients.contains_key(client) && self.clients.len() >= MAX_CLIENTS {
            if let Some(oldest) = self
                .clients
                .iter()
                .min_by_key(|(_, (_, at))| *at)
                .map(|(k, _)| k.clone())
            {
                self.clients.remove(&oldest);
            }
        }
        self.clients.insert(client.to_string(), (id, now));
    }
}

/// The `op` of a change, as its JSON names it.
pub fn op_name(c: &ConfigChange) -> &'static str {
    match c {
        ConfigChange::SetForce { .. } => "set_force",
        ConfigChange::SetForceGains { .. } => "set_force_gains",
        ConfigChange::SupportRow { .. } => "support_row",
        ConfigChange::SetCom { .. } => "set_com",
        ConfigChange::SetFrame { .. } => "set_frame",
        ConfigChange::SetPosture { .. } => "set_posture",
        ConfigChange::SetGains { .. } => "set_gains",
        ConfigChange::AddContact { .. } => "add_contact",
        ConfigChange::RemoveContact { .. } => "remove_contact",
        ConfigChange::RemoveTask { .. } => "remove_task",
        ConfigChange::AddTask { .. } => "add_task",
        ConfigChange::SetStack { .. } => "set_stack",
    }
}
