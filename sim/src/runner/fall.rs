//! The fall detector: a run that falls ends with a verdict saying when and why, and its
//! summary, rather than with an error and nothing written.
//!
//! A robot has fallen when, after a control period:
//! - its base is lower than `min_base_height` × its starting height (`q[2]`, the ground at
//!   z = 0);
//! - its base is tilted from the vertical by more than `max_tilt_deg` (the angle between the
//!   base's z axis and the world's, `acos(R₃₃)`, `R₃₃ = 1 − 2(qx² + qy²)`);
//! - no sensor has measured a normal force for `support_lost_s` (every support lost);
//! - or the simulator's step failed numerically (the implicit step's system matrix was not
//!   positive definite: the state had diverged).

use serde::{Deserialize, Serialize};

/// When a run counts as a fall (`metrics.fall` in a scenario file; every field optional).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FallConfig {
    /// The lowest base height, as a fraction of the starting one.
    pub min_base_height: f64,
    /// The largest tilt of the base from the vertical, degrees.
    pub max_tilt_deg: f64,
    /// How long every sensor may measure no normal force, s.
    pub support_lost_s: f64,
}

impl Default for FallConfig {
    fn default() -> Self {
        Self {
            min_base_height: 0.5,
            max_tilt_deg: 60.0,
            support_lost_s: 0.2,
        }
    }
}

impl FallConfig {
    /// Whether these are the defaults (a scenario file written back leaves them out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// What made a run a fall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FallKind {
    /// The base went below `min_base_height` of its starting height.
    BaseHeight,
    /// The base tilted beyond `max_tilt_deg`.
    Tilt,
    /// No sensor measured a normal force for `support_lost_s`.
    SupportLost,
    /// The simulator's step failed numerically.
    Numerical,
}

/// A fall: when, what, and the figures that said so.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fall {
    /// The sim time of the control period it was seen in, s.
    pub t: f64,
    /// What made it a fall.
    pub kind: FallKind,
    /// In words, with the figures.
    pub why: String,
}

/// Watches a run for a fall.
#[derive(Clone, Debug)]
pub(super) struct FallDetector {
    cfg: FallConfig,
    start_height: f64,
    /// Since when no sensor has measured a normal force.
    unsupported_since: Option<f64>,
}

impl FallDetector {
    /// A detector for a run whose base starts at `q0` (`q0[2]`: its height).
    pub fn new(cfg: &FallConfig, q0: &[f64]) -> Self {
        Self {
            cfg: cfg.clone(),
            start_height: q0[2],
            unsupported_since: None,
        }
    }

    /// The fall seen at `t` with the base at `q` and `supported` (some sensor measures a
    /// normal force), if any.
    pub fn check(&mut self, t: f64, q: &[f64], supported: bool) -> Option<Fall> {
        let fall = |kind, why| Some(Fall { t, kind, why });
        let height = q[2];
        let lowest = self.cfg.min_base_height * self.start_height;
        if height < lowest {
            return fall(
                FallKind::BaseHeight,
                format!(
                    "the base is at {height:.3} m, below {lowest:.3} m ({} of its starting \
                     {:.3} m)",
                    self.cfg.min_base_height, self.start_height
                ),
            );
        }
        let tilt = tilt_deg(q);
        if tilt > self.cfg.max_tilt_deg {
            return fall(
                FallKind::Tilt,
                format!(
                    "the base is tilted {tilt:.1}° from the vertical (at most {}°)",
                    self.cfg.max_tilt_deg
                ),
            );
        }
        let since = match (supported, self.unsupported_since) {
            (true, _) => {
                self.unsupported_since = None;
                return None;
            }
            (false, Some(since)) => since,
            (false, None) => *self.unsupported_since.insert(t),
        };
        (t - since >= self.cfg.support_lost_s).then(|| Fall {
            t,
            kind: FallKind::SupportLost,
            why: format!("no sensor has measured a normal force since t = {since:.3} s"),
        })
    }

    /// The fall of a failed simulator step at `t`.
    pub fn numerical(t: f64, error: &crate::error::SimError) -> Fall {
        Fall {
            t,
            kind: FallKind::Numerical,
            why: format!("the simulator's step failed: {error}"),
        }
    }
}

/// The base's tilt from the vertical, degrees: the angle between its z axis and the world's,
/// from the unit quaternion `q[3..7]` (x, y, z, w).
fn tilt_deg(q: &[f64]) -> f64 {
    let (x, y) = (q[3], q[4]);
    (1.0 - 2.0 * (x * x + y * y))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A base at `height`, rotated by `angle_deg` about the x axis.
    fn q(height: f64, angle_deg: f64) -> Vec<f64> {
        let h = 0.5 * angle_deg.to_radians();
        vec![0.0, 0.0, height, h.sin(), 0.0, 0.0, h.cos()]
    }

    #[test]
    fn the_tilt_is_the_rotation_angle_about_a_horizontal_axis() {
        for a in [0.0, 10.0, 45.0, 59.0, 90.0, 170.0] {
            assert!((tilt_deg(&q(0.5, a)) - a).abs() < 1e-9, "{a}");
        }
        // A rotation about the vertical does not tilt.
        let h = 0.5f64 * 1.0;
        assert!(tilt_deg(&[0.0, 0.0, 0.5, 0.0, 0.0, h.sin(), h.cos()]) < 1e-6);
    }

    #[test]
    fn each_kind_of_fall_is_seen_at_its_limit_and_not_before() {
        let cfg = FallConfig::default();
        let mut d = FallDetector::new(&cfg, &q(0.6, 0.0));
        assert_eq!(d.check(0.0, &q(0.31, 59.9), true), None);
        let f = d.check(0.1, &q(0.29, 0.0), true).unwrap();
        assert_eq!((f.t, f.kind), (0.1, FallKind::BaseHeight));
        let f = d.check(0.2, &q(0.6, 60.1), true).unwrap();
        assert_eq!(f.kind, FallKind::Tilt);
        // Support lost: only once it has lasted support_lost_s.
        assert_eq!(d.check(1.0, &q(0.6, 0.0), false), None);
        assert_eq!(d.check(1.19, &q(0.6, 0.0), false), None);
        assert_eq!(d.check(1.195, &q(0.6, 0.0), true), None);
        assert_eq!(d.check(1.3, &q(0.6, 0.0), false), None);
        let f = d.check(1.51, &q(0.6, 0.0), false).unwrap();
        assert_eq!((f.kind, f.t), (FallKind::SupportLost, 1.51));
        assert!(f.why.contains("since t = 1.300 s"), "{}", f.why);
    }
}
