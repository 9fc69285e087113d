//! How far the COM leans before a limit is reached (`metrics.lean` of a scenario): the
//! horizontal distance of the controller's COM from where it was at `lean.from`, up to the
//! first simulator period in which a corner of a supporting sole carries less than
//! `lean.corner_n` (the foot starts to tilt), or to the end of the run. The run stops there:
//! what follows is the robot tipping over.

use serde::Serialize;

use crate::scenario::LeanConfig;

/// The lean a run reached.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Lean {
    /// Largest horizontal distance of the COM from where it was at `lean.from`, mm.
    pub com_shift_mm: f64,
    /// When the lean ended, s.
    pub until_s: f64,
    /// What ended it: a sole corner unloading, or the end of the run.
    pub limit: String,
}

/// The lean as it accumulates.
pub(super) struct LeanTracker {
    cfg: LeanConfig,
    origin: Option<[f64; 2]>,
    done: bool,
    lean: Lean,
}

impl LeanTracker {
    pub fn new(cfg: &LeanConfig) -> Self {
        Self {
            cfg: cfg.clone(),
            origin: None,
            done: false,
            lean: Lean::default(),
        }
    }

    /// The controller's COM after the control step at `t`.
    pub fn com(&mut self, t: f64, com: [f64; 3]) {
        if self.done || t < self.cfg.from {
            return;
        }
        let o = *self.origin.get_or_insert([com[0], com[1]]);
        let shift = 1e3 * (com[0] - o[0]).hypot(com[1] - o[1]);
        self.lean.com_shift_mm = self.lean.com_shift_mm.max(shift);
        self.lean.until_s = t;
    }

    /// The smallest corner force of a supporting sole, `sole`, in the period after `t`.
    pub fn corner(&mut self, t: f64, sole: &str, force: f64) {
        if self.done || self.origin.is_none() || force >= self.cfg.corner_n {
            return;
        }
        self.done = true;
        self.lean.until_s = t;
        self.lean.limit = format!(
            "a corner of {sole} carried {force:.2} N < {} N",
            self.cfg.corner_n
        );
    }

    /// Whether a corner has unloaded since the lean started.
    pub fn reached(&self) -> bool {
        self.done
    }

    pub fn finish(mut self) -> Lean {
        if !self.done {
            self.lean.limit = if self.origin.is_some() {
                "the run ended".into()
            } else {
                format!("the run ended before t = {} s", self.cfg.from)
            };
        }
        self.lean
    }
}
