//! Minimum-jerk ramps: the smooth reference of every target a client changes.
//!
//! A ramp from `x₀` to `x₁` over `T` seconds starting at `t₀` follows
//! `x(t) = x₀ + (x₁ − x₀)·s(τ)`, `τ = (t − t₀)/T ∈ [0, 1]`, `s = 10τ³ − 15τ⁴ + 6τ⁵`, whose
//! velocity and acceleration are zero at both ends, so a new target never makes the reference
//! (or its derivatives fed forward) jump. `T = 0` is a step.
//!
//! A ramp retargeted midway starts where the old one is, in value, velocity and acceleration:
//! the quintic `x(t₀ + τ) = x₀ + v₀τ + ½a₀τ² + c₃τ³ + c₄τ⁴ + c₅τ⁵` with
//!
//! ```text
//! c₃ = (20h − 12v₀T − 3a₀T²) / (2T³)
//! c₄ = (−30h + 16v₀T + 3a₀T²) / (2T⁴)        h = x₁ − x₀
//! c₅ = (12h − 6v₀T − a₀T²) / (2T⁵)
//! ```
//!
//! which ends at `(x₁, 0, 0)` and is the minimum-jerk ramp above when `v₀ = a₀ = 0` (the
//! boundary-value quintic of Flash and Hogan's minimum-jerk model).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Position, velocity and acceleration of a reference at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Value.
    pub x: f64,
    /// First time derivative.
    pub dx: f64,
    /// Second time derivative.
    pub ddx: f64,
}

/// A scalar minimum-jerk ramp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinJerk {
    /// Start value.
    pub from: f64,
    /// End value.
    pub to: f64,
    /// Start time, s.
    pub t0: f64,
    /// Duration, s (0: a step).
    pub duration: f64,
    /// Velocity at the start (0 unless retargeted midway), per s.
    pub v0: f64,
    /// Acceleration at the start (0 unless retargeted midway), per s².
    pub a0: f64,
}

impl MinJerk {
    /// A reference that holds `x` forever.
    pub fn hold(x: f64) -> Self {
        Self::new(x, x, 0.0, 0.0)
    }

    /// A ramp from `from` at `t0` to `to` at `t0 + duration`, at rest at both ends.
    pub fn new(from: f64, to: f64, t0: f64, duration: f64) -> Self {
        Self {
            from,
            to,
            t0,
            duration: duration.max(0.0),
            v0: 0.0,
            a0: 0.0,
        }
    }

    /// A new ramp from this one's value, velocity and acceleration at `t` to `to`, at rest, at
    /// `t + duration` (the quintic of the module documentation). `duration = 0` is a step.
    ///
    /// The velocity and acceleration are carried only while the quintic's terms stay finite
    /// (`4·(|v₀T| + |a₀T²| + |x₀| + |x₁|)` is), so that no sample is ever NaN: a ramp of
    /// absurd size or speed (a 1e300 target over a nanosecond) restarts at rest instead.
    pub fn retarget(&self, t: f64, to: f64, duration: f64) -> Self {
        let now = self.sample(t);
        let mut r = Self::new(now.x, to, t, duration);
        let (v, a) = (now.dx * r.duration, now.ddx * r.duration * r.duration);
        if r.duration > 0.0 && (4.0 * (v.abs() + a.abs() + now.x.abs() + to.abs())).is_finite() {
            r.v0 = now.dx;
            r.a0 = now.ddx;
        }
        r
    }

    /// The reference at time `t`.
    pub fn sample(&self, t: f64) -> Sample {
        if self.duration <= 0.0 || t >= self.t0 + self.duration {
            return Sample {
                x: if t >= self.t0 { self.to } else { self.from },
                dx: 0.0,
                ddx: 0.0,
            };
        }
        if t < self.t0 {
            return Sample {
                x: self.from,
                dx: 0.0,
                ddx: 0.0,
            };
        }
        let d = self.to - self.from;
        let tt = self.duration;
        let s = (t - self.t0) / tt;
        let (s2, s3) = (s * s, s * s * s);
        let pos = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
        let vel = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / tt;
        let acc = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (tt * tt);
        let rest = Sample {
            x: self.from + d * pos,
            dx: d * vel,
            ddx: d * acc,
        };
        if self.v0 == 0.0 && self.a0 == 0.0 {
            return rest;
        }
        // The start's velocity and acceleration, carried to rest at the end: the quintic's
        // part in v₀ and a₀ (zero in value, velocity and acceleration at both ends but the
        // start, where it is (0, v₀, a₀)).
        let (v, a) = (self.v0 * tt, self.a0 * tt * tt);
        let (s4, s5) = (s2 * s2, s3 * s2);
        let x = v * (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5)
            + a * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5);
        let dx = v * (1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4)
            + a * (s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4);
        let ddx =
            v * (-36.0 * s + 96.0 * s2 - 60.0 * s3) + a * (1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3);
        Sample {
            x: rest.x + x,
            dx: rest.dx + dx / tt,
            ddx: rest.ddx + ddx / (tt * tt),
        }
    }

    /// Whether the ramp has reached its end at `t`.
    pub fn done(&self, t: f64) -> bool {
        t >= self.t0 + self.duration
    }
}

/// A 3-vector minimum-jerk ramp (a COM or a frame position target).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinJerk3 {
    /// One ramp per axis, sharing start time and duration.
    pub axes: [MinJerk; 3],
}

impl MinJerk3 {
    /// A reference that holds `x` forever.
    pub fn hold(x: [f64; 3]) -> Self {
        Self {
            axes: x.map(MinJerk::hold),
        }
    }

    /// A new ramp from this one's value at `t` to `to` over `duration`.
    pub fn retarget(&self, t: f64, to: [f64; 3], duration: f64) -> Self {
        Self {
            axes: [0, 1, 2].map(|k| self.axes[k].retarget(t, to[k], duration)),
        }
    }

    /// The reference at `t`, per axis.
    pub fn sample(&self, t: f64) -> [Sample; 3] {
        self.axes.map(|a| a.sample(t))
    }

    /// The final value.
    pub fn target(&self) -> [f64; 3] {
        self.axes.map(|a| a.to)
    }
}

/// An orientation reference: `R(t) = R_from · exp(s(t)·δ)` with `δ = log₃(R_fromᵀ R_to)` and
/// `s` a minimum-jerk ramp from 0 to 1, so `ω_ref = R_from δ ṡ` and `ω̇_ref = R_from δ s̈`
/// (world axes) start and end at zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationRamp {
    /// Orientation at the start of the ramp.
    pub from: Matrix3<f64>,
    /// `log₃(R_fromᵀ·R_to)`: the rotation still to go, in the start frame.
    pub delta: Vector3<f64>,
    /// Progress `s(t)`, from 0 to 1.
    pub progress: MinJerk,
}

impl RotationRamp {
    /// A reference that holds `r` forever.
    pub fn hold(r: Matrix3<f64>) -> Self {
        Self {
            from: r,
            delta: Vector3::zeros(),
            progress: MinJerk::hold(1.0),
        }
    }

    /// A new ramp from this one's orientation at `t` to `goal` over `duration`.
    ///
    /// Continuous in orientation only: the progress is a fresh minimum-jerk ramp about the new
    /// axis, so `ω_ref` and `ω̇_ref` restart from zero (unlike [`MinJerk::retarget`]). Carrying
    /// an angular velocity that is not along the new axis needs a vector ramp in the tangent
    /// space, with the exponential map's Jacobian: not done.
    pub fn retarget(&self, t: f64, goal: Matrix3<f64>, duration: f64) -> Self {
        let s = self.progress.sample(t).x;
        let now = self.from * Rotation3::from_scaled_axis(self.delta * s).matrix();
        Self {
            from: now,
            delta: Rotation3::from_matrix_unchecked(now.transpose() * goal).scaled_axis(),
            progress: MinJerk::new(0.0, 1.0, t, duration),
        }
    }

    /// The orientation, angular velocity and angular acceleration (world axes) at `t`.
    pub fn sample(&self, t: f64) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
        let s = self.progress.sample(t);
        let r = self.from
            * UnitQuaternion::from_scaled_axis(self.delta * s.x)
                .to_rotation_matrix()
                .matrix();
        (
            r,
            self.from * self.delta * s.dx,
            self.from * self.delta * s.ddx,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_starts_and_ends_at_rest_and_derivatives_are_consistent() {
        let r = MinJerk::new(2.0, 5.0, 1.0, 2.0);
        assert_eq!(
            r.sample(0.5),
            Sample {
                x: 2.0,
                dx: 0.0,
                ddx: 0.0
            }
        );
        assert_eq!(
            r.sample(3.5),
            Sample {
                x: 5.0,
                dx: 0.0,
                ddx: 0.0
            }
        );
        let mid = r.sample(2.0);
        assert!((mid.x - 3.5).abs() < 1e-12);
        // Peak velocity of a minimum-jerk ramp: 1.875·Δx/T.
        assert!((mid.dx - 1.875 * 3.0 / 2.0).abs() < 1e-12);
        let h = 1e-6;
        for t in [1.3, 1.9, 2.6] {
            let (a, b) = (r.sample(t - h), r.sample(t + h));
            assert!(((b.x - a.x) / (2.0 * h) - r.sample(t).dx).abs() < 1e-6);
            assert!(((b.dx - a.dx) / (2.0 * h) - r.sample(t).ddx).abs() < 1e-5);
        }
    }

    #[test]
    fn retargeting_continues_the_value_velocity_and_acceleration() {
        let r = MinJerk::new(0.0, 10.0, 0.0, 1.0);
        let before = r.sample(0.3);
        assert!(before.dx > 1.0 && before.ddx.abs() > 1.0, "{before:?}");
        for (to, duration) in [(-3.0, 0.5), (10.0, 2.0), (4.0, 0.05)] {
            let r2 = r.retarget(0.3, to, duration);
            // The same (x, ẋ, ẍ) at the retarget, to round-off.
            let at = r2.sample(0.3);
            assert_eq!(at.x, before.x);
            assert!((at.dx - before.dx).abs() < 1e-12, "{at:?} {before:?}");
            assert!((at.ddx - before.ddx).abs() < 1e-9, "{at:?} {before:?}");
            // At rest on the new target at the end, and on either side of it.
            for t in [0.3 + duration, 0.3 + duration + 1e-3] {
                let end = r2.sample(t);
                assert!((end.x - to).abs() < 1e-12, "{end:?}");
                assert!(end.dx.abs() < 1e-9 && end.ddx.abs() < 1e-6, "{end:?}");
            }
            let just_before = r2.sample(0.3 + duration - 1e-9);
            assert!((just_before.x - to).abs() < 1e-6, "{just_before:?}");
            // Velocity and acceleration are the derivatives of the value and the velocity.
            let h = 1e-6;
            for s in [0.1, 0.5, 0.9] {
                let t = 0.3 + s * duration;
                let (a, b) = (r2.sample(t - h), r2.sample(t + h));
                let scale = 1.0 + before.dx.abs() + (to - before.x).abs() / duration;
                assert!(((b.x - a.x) / (2.0 * h) - r2.sample(t).dx).abs() < 1e-5 * scale);
                assert!(
                    ((b.dx - a.dx) / (2.0 * h) - r2.sample(t).ddx).abs() < 1e-4 * scale / duration
                );
            }
        }
        // A retarget from rest is the plain minimum-jerk ramp.
        let done = r.retarget(1.5, -2.0, 0.5);
        assert_eq!(done, MinJerk::new(10.0, -2.0, 1.5, 0.5));
        // A zero duration is a step.
        assert_eq!(r.retarget(0.3, 4.0, 0.0).sample(0.3).x, 4.0);
        assert_eq!(MinJerk::new(1.0, 4.0, 2.0, 0.0).sample(2.0).x, 4.0);
    }
}
