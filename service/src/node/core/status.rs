//! The status reply: health, the last state, the configuration view, counters and timing.

use std::time::Instant;

use pfc_proto::messages::*;

use super::Core;

impl Core {
    /// The status now.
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
        }
    }
}
