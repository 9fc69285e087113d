//! The status reply: health, the last state, the configuration view, counters and timing.

use std::time::Instant;

use pfc_proto::messages::*;

use super::Core;

impl Core {
    /// The answer to a status query's payload: written in the version of its
    /// [`StatusRequest`], in version 1 when it has none (a version 1 client sends an empty
    /// payload), in the newest version when it is not a status request.
    pub fn on_status(&mut self, payload: &[u8], now: Instant) -> StatusReply {
        let version = if payload.is_empty() {
            1
        } else {
            decode::<StatusRequest>(payload).map_or(PROTOCOL_VERSION, |r| r.version)
        };
        let mut reply = self.status(now);
        reply.set_version(version);
        reply
    }

    /// The status now, in the newest version.
    pub fn status(&mut self, now: Instant) -> StatusReply {
        self.counters.status_requests += 1;
        let stale = self.is_stale(now);
        let health = if self.controller.is_none() && !self.holding {
            Health::WaitingForState
        } else if stale {
            Health::Stale
        } else if self.holding {
            Health::Holding
        } else {
            Health::Ok
        };
        StatusReply {
            version: PROTOCOL_VERSION,
            robot: self.robot.clone(),
            prefix: self.prefix.clone(),
            health,
            stale,
            stale_after_ms: self.settings.stale_after.as_millis() as u64,
            last_state: self
                .last_seq
                .zip(self.last_state_at)
                .map(|(seq, at)| LastState {
                    seq,
                    t: self.last_t,
                    age_ms: now.saturating_duration_since(at).as_secs_f64() * 1e3,
                }),
            config: self.controller.as_ref().map(|c| c.config_view(self.last_t)),
            generation: self.generation,
            counters: self.counters.clone(),
            rejected: self.rejected.clone(),
            timing: self.timing.summary(),
            last_error: self.last_error.clone(),
            uptime_s: now.saturating_duration_since(self.started).as_secs_f64(),
            protocol: Some(ProtocolVersions::THIS),
        }
    }
}
