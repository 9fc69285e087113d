//! The node's books that are not the controller's: the token bucket behind the limits of
//! configuration requests (`limits.rs`) and the window of step durations behind the timing
//! statistics.

use std::time::Instant;

use pfc_proto::messages::Timing;

/// Control steps kept for the timing statistics.
const TIMING_WINDOW: usize = 4096;

/// A token bucket: `rate` per second, `burst` at once.
#[derive(Clone, Debug)]
pub(super) struct RateLimiter {
    rate: f64,
    burst: f64,
    tokens: f64,
    last: Instant,
}

impl RateLimiter {
    pub(super) fn new(rate: f64, burst: f64, now: Instant) -> Self {
        Self {
            rate,
            burst,
            tokens: burst,
            last: now,
        }
    }

    /// Takes a token if there is one (after refilling up to `now`).
    pub(super) fn allow(&mut self, now: Instant) -> bool {
        if self.has_token(now) {
            self.take();
            true
        } else {
            false
        }
    }

    /// Refills up to `now` and says whether a token is there, without taking it.
    pub(super) fn has_token(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = self.last.max(now);
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        self.tokens >= 1.0
    }

    /// Takes the token [`RateLimiter::has_token`] found.
    pub(super) fn take(&mut self) {
        self.tokens -= 1.0;
    }
}

/// A ring of the last step durations.
#[derive(Clone, Debug)]
pub(super) struct TimingWindow {
    us: Vec<f64>,
    next: usize,
}

impl TimingWindow {
    pub(super) fn new() -> Self {
        Self {
            us: Vec::with_capacity(TIMING_WINDOW),
            next: 0,
        }
    }

    pub(super) fn push(&mut self, us: f64) {
        if self.us.len() < TIMING_WINDOW {
            self.us.push(us);
        } else {
            self.us[self.next] = us;
        }
        self.next = (self.next + 1) % TIMING_WINDOW;
    }

    pub(super) fn summary(&self) -> Timing {
        if self.us.is_empty() {
            return Timing::default();
        }
        let mut s = self.us.clone();
        s.sort_by(f64::total_cmp);
        let at = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
        Timing {
            samples: s.len() as u64,
            p50_us: at(0.5),
            p99_us: at(0.99),
            max_us: s[s.len() - 1],
        }
    }
}
