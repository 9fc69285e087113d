//! The rate limits of configuration requests: one token bucket per client, a shared bucket
//! over all of them, and a reserve for the running sim, so that no client's flood can refuse
//! another client's request.
//!
//! - Each client (by the request's `client` name) has its own bucket of `config_rate` per
//!   second, `config_burst` at once. A flood under one name empties that name's bucket only.
//! - At most [`MAX_BUCKETS`] names have a bucket; a new name beyond that takes the bucket of
//!   the least recently used one. So that a flood under ever new names (each with a fresh
//!   bucket) is bounded too, every client request also takes a token from one shared bucket
//!   of [`TOTAL_FACTOR`] times the per-client rate and burst: a client that stays under its
//!   own limit is refused only when several clients together exceed that.
//! - The run's sim (its requests carry the token of the current run's
//!   [`RunReply`](pfc_proto::messages::RunReply)) has a bucket of its own, outside the shared
//!   one and refilled at each run: nobody else can drain it.
//!
//! A refused request takes no token and records nothing: the same request (same id) is
//! accepted when retried once the bucket has refilled.

use std::collections::HashMap;
use std::time::Instant;

use super::books::RateLimiter;

/// Largest number of clients with a bucket of their own.
pub(super) const MAX_BUCKETS: usize = 1024;

/// The shared bucket's rate and burst, in multiples of the per-client ones.
pub(super) const TOTAL_FACTOR: f64 = 4.0;

/// Which bucket refused a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Limited {
    /// The client's own bucket (or the run's sim's).
    Own,
    /// The bucket shared by all clients.
    Shared,
}

/// A client's bucket and when it was last used (a counter: its least recently used goes).
#[derive(Clone, Debug)]
struct Bucket {
    limiter: RateLimiter,
    used: u64,
}

/// The buckets of configuration requests.
#[derive(Clone, Debug)]
pub(super) struct ConfigLimits {
    rate: f64,
    burst: f64,
    clients: HashMap<String, Bucket>,
    shared: RateLimiter,
    run: RateLimiter,
    uses: u64,
}

impl ConfigLimits {
    /// `rate` per second and `burst` at once, per client.
    pub(super) fn new(rate: f64, burst: f64, now: Instant) -> Self {
        Self {
            rate,
            burst,
            clients: HashMap::new(),
            shared: RateLimiter::new(rate * TOTAL_FACTOR, burst * TOTAL_FACTOR, now),
            run: RateLimiter::new(rate, burst, now),
            uses: 0,
        }
    }

    /// A new run: the run's sim starts with a full bucket.
    pub(super) fn new_run(&mut self, now: Instant) {
        self.run = RateLimiter::new(self.rate, self.burst, now);
    }

    /// Takes a token for a request of the run's sim.
    pub(super) fn allow_run(&mut self, now: Instant) -> Result<(), Limited> {
        self.run.allow(now).then_some(()).ok_or(Limited::Own)
    }

    /// Takes a token for a request of `client` (from its bucket and the shared one, or from
    /// neither).
    pub(super) fn allow_client(&mut self, client: &str, now: Instant) -> Result<(), Limited> {
        self.uses += 1;
        let uses = self.uses;
        if !self.clients.contains_key(client) && self.clients.len() >= MAX_BUCKETS {
            if let Some(oldest) = self
                .clients
                .iter()
                .min_by_key(|(_, b)| b.used)
                .map(|(k, _)| k.clone())
            {
                self.clients.remove(&oldest);
            }
        }
        let (rate, burst) = (self.rate, self.burst);
        let bucket = self
            .clients
            .entry(client.to_string())
            .or_insert_with(|| Bucket {
                limiter: RateLimiter::new(rate, burst, now),
                used: uses,
            });
        bucket.used = uses;
        if !bucket.limiter.has_token(now) {
            return Err(Limited::Own);
        }
        if !self.shared.has_token(now) {
            return Err(Limited::Shared);
        }
        bucket.limiter.take();
        self.shared.take();
        Ok(())
    }

    /// The number of clients with a bucket.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.clients.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_flood_under_one_name_refuses_nobody_else() {
        let now = Instant::now();
        let mut l = ConfigLimits::new(10.0, 5.0, now);
        for _ in 0..5 {
            assert_eq!(l.allow_client("flood", now), Ok(()));
        }
        for _ in 0..1000 {
            assert_eq!(l.allow_client("flood", now), Err(Limited::Own));
        }
        assert_eq!(l.allow_client("operator", now), Ok(()));
        assert_eq!(l.allow_run(now), Ok(()));
        // Refilled at 10 per second.
        let later = now + Duration::from_millis(100);
        assert_eq!(l.allow_client("flood", later), Ok(()));
        assert_eq!(l.allow_client("flood", later), Err(Limited::Own));
    }

    #[test]
    fn many_names_share_one_bounded_bucket_and_the_sim_keeps_its_reserve() {
        let now = Instant::now();
        let mut l = ConfigLimits::new(10.0, 5.0, now);
        let mut ok = 0;
        for k in 0..5000 {
            if l.allow_client(&format!("c{k}"), now).is_ok() {
                ok += 1;
            }
        }
        assert_eq!(ok, (5.0 * TOTAL_FACTOR) as usize);
        assert_eq!(l.len(), MAX_BUCKETS);
        for _ in 0..5 {
            assert_eq!(l.allow_run(now), Ok(()));
        }
        assert_eq!(l.allow_run(now), Err(Limited::Own));
        l.new_run(now);
        assert_eq!(l.allow_run(now), Ok(()));
    }
}
