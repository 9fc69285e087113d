//! What the link counts and measures: its [`LinkSummary`] counters, the latencies, the loop
//! rate, and the run's [`RunProgress`] for whoever shows it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::Pacing;
use crate::runner::{percentiles, LinkSummary};

/// How far a run is, shared with whoever shows it (steps done of the total).
#[derive(Clone, Debug, Default)]
pub struct RunProgress(Arc<(AtomicU64, AtomicU64)>);

impl RunProgress {
    /// Control steps done.
    pub fn done(&self) -> u64 {
        self.0 .0.load(Ordering::Relaxed)
    }

    /// Control steps in the run (0 until the first step).
    pub fn total(&self) -> u64 {
        self.0 .1.load(Ordering::Relaxed)
    }

    pub(super) fn set(&self, done: usize, total: usize) {
        self.0 .0.store(done as u64, Ordering::Relaxed);
        self.0 .1.store(total as u64, Ordering::Relaxed);
    }
}

/// The link's books.
#[derive(Default)]
pub(super) struct Books {
    /// The counters (the latencies and the loop rate are filled by [`Books::summary`]).
    pub summary: LinkSummary,
    /// State published → its torque received, µs.
    pub round_trip: Vec<f64>,
    /// State published → received by the service (wall clocks), µs.
    pub up: Vec<f64>,
    /// Torque published → received (wall clocks), µs.
    pub down: Vec<f64>,
    /// The round trip's stages (see [`LinkSummary`]), µs.
    pub encode: Vec<f64>,
    pub publish: Vec<f64>,
    pub service: Vec<f64>,
    pub step: Vec<f64>,
    pub decode: Vec<f64>,
    pub handoff: Vec<f64>,
    /// Real time: how late the sim's thread started its step, µs.
    pub wake: Vec<f64>,
    pub first_step: Option<Instant>,
    pub last_step: Option<Instant>,
}

impl Books {
    /// Books for a run paced by `pacing`.
    pub fn new(pacing: Pacing) -> Self {
        Self {
            summary: LinkSummary {
                mode: pacing,
                ..LinkSummary::default()
            },
            ..Self::default()
        }
    }

    /// The summary so far: the counters, the latency percentiles and the loop rate.
    pub fn summary(&self) -> LinkSummary {
        let mut s = self.summary.clone();
        s.round_trip_us = percentiles(&mut self.round_trip.clone());
        s.up_us = percentiles(&mut self.up.clone());
        s.down_us = percentiles(&mut self.down.clone());
        s.encode_us = percentiles(&mut self.encode.clone());
        s.publish_us = percentiles(&mut self.publish.clone());
        s.service_us = percentiles(&mut self.service.clone());
        s.step_us = percentiles(&mut self.step.clone());
        s.decode_us = percentiles(&mut self.decode.clone());
        s.handoff_us = percentiles(&mut self.handoff.clone());
        s.wake_late_us = percentiles(&mut self.wake.clone());
        if let (Some(a), Some(z)) = (self.first_step, self.last_step) {
            let secs = z.saturating_duration_since(a).as_secs_f64();
            if secs > 0.0 && s.states > 1 {
                s.loop_hz = (s.states - 1) as f64 / secs;
            }
        }
        s
    }
}
