//! How a networked run paces its steps ([`Pacing`]: lock-step or on the wall clock), and the
//! real-time settings ([`RealTime`]). The Zenoh link ([`node`](crate::node)) runs it; the
//! run's summary names it ([`LinkSummary::mode`](crate::runner::LinkSummary::mode)), so it
//! lives outside the `node` feature.

use std::fmt;

use serde::{Serialize, Serializer};

/// How the sim paces its steps.
///
/// It is written (`--json`) as its name alone, `"lock_step"` or `"real_time"`
/// ([`Pacing::name`]): the summary's `link.mode`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Pacing {
    /// Wait for each state's torque: deterministic.
    #[default]
    LockStep,
    /// On the wall clock.
    RealTime(RealTime),
}

impl Pacing {
    /// Its name in a summary: `lock_step` or `real_time`.
    pub fn name(&self) -> &'static str {
        match self {
            Pacing::LockStep => "lock_step",
            Pacing::RealTime(_) => "real_time",
        }
    }

    /// Whether the steps are paced on the wall clock.
    pub fn is_real_time(&self) -> bool {
        matches!(self, Pacing::RealTime(_))
    }
}

/// `lock-step` or `real-time`, as a person reads it.
impl fmt::Display for Pacing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Pacing::LockStep => "lock-step",
            Pacing::RealTime(_) => "real-time",
        })
    }
}

/// The name alone ([`Pacing::name`]): a summary records how the run was paced, and the
/// settings it was paced with are the command line's.
impl Serialize for Pacing {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let index = match self {
            Pacing::LockStep => 0,
            Pacing::RealTime(_) => 1,
        };
        serializer.serialize_unit_variant("Pacing", index, self.name())
    }
}

/// Real-time settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealTime {
    /// A torque must answer its state within this fraction of the control period of the
    /// state's publication.
    pub deadline: f64,
    /// The latest valid torque may stand in for a late one if it answers a state at most
    /// this many periods older; a longer gap means the service is gone (the fallback).
    pub max_age: u64,
    /// The fallback's joint damping `D`, N·m·s/rad, capped per joint by
    /// [`fallback_damping`](crate::fallback::fallback_damping) so that the held damping
    /// torque is stable on light joints.
    pub damping: f64,
    /// The latest torque is blended out into the fallback over this many steps, and the
    /// service's torque back in after it over as many, so that the torque changes by at
    /// most `|τ_service − τ_fallback| / blend_steps` a step on top of its own change.
    pub blend_steps: usize,
    /// Keep the CPUs awake while the run lasts (`pfc_realtime::keep_awake::KeepAwake`:
    /// idle-class pollers and a PM QoS request), so that no message of the loop waits for an
    /// idle CPU to wake.
    pub keep_awake: bool,
}

impl Default for RealTime {
    fn default() -> Self {
        Self {
            deadline: 0.8,
            max_age: 20,
            damping: 5.0,
            blend_steps: 100,
            keep_awake: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pacing_is_written_as_its_name() {
        let json = |p: Pacing| serde_json::to_string(&p).unwrap();
        assert_eq!(json(Pacing::LockStep), r#""lock_step""#);
        assert_eq!(
            json(Pacing::RealTime(RealTime::default())),
            r#""real_time""#
        );
        assert_eq!(
            Pacing::RealTime(RealTime::default()).to_string(),
            "real-time"
        );
        assert_eq!(Pacing::default(), Pacing::LockStep);
    }
}
