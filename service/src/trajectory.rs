//! Minimum-jerk ramps: the smooth reference of every target a client changes.
//!
//! A ramp from `x₀` to `x₁` over `T` seconds starting at `t₀` follows
//! `x(t) = x₀ + (x₁ − x₀)·s(τ)`, `τ = (t − t₀)/T ∈ [0, 1]`, `s = 10τ³ − 15τ⁴ + 6τ⁵`, whose
//! velocity and acceleration are zero at both ends. A ramp retargeted midway starts from the
//! reference's position, velocity and acceleration `(x₀, v₀, a₀)` and is the quintic with those
//! at `t₀` and `(x₁, 0, 0)` at `t₀ + T`, so a new target never makes the reference (or its
//! derivatives fed forward) jump. `T = 0` is a step.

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
    /// Velocity at the start (per second), from the ramp it replaced.
    pub v0: f64,
    /// Acceleration at the start (per second²), from the ramp it replaced.
    pub a0: f64,
}

impl MinJerk {
    /// A reference that holds `x` forever.
    pub fn hold(x: f64) -> Self {
        Self {
            from: x,
            to: x,
            t0: 0.0,
            duration: 0.0,
            v0: 0.0,
            a0: 0.0,
        }
    }

    /// A ramp from `from` at `t0` to `to` at `t0 + duration`.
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

    /// A new ramp to `to` over `duration` from this one's value, velocity and acceleration at
    /// `t` (continuous to the second derivative; a step when `duration` is 0).
    pub fn retarget(&self, t: f64, to: f64, duration: f64) -> Self {
        let now = self.sample(t);
        let mut r = Self::new(now.x, to, t, duration);
        if r.duration > 0.0 {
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
        if t <= self.t0 {
            return Sample {
                x: self.from,
                dx: if t == self.t0 { self.v0 } else { 0.0 },
                ddx: if t == self.t0 { self.a0 } else { 0.0 },
            };
        }
        let d = self.to - self.from;
        let tt = self.duration;
        if self.v0 != 0.0 || self.a0 != 0.0 {
            // x = x₀ + v₀τ + a₀τ²/2 + c₃τ³ + c₄τ⁴ + c₅τ⁵ (τ in s) with x(T) = x₁, ẋ(T) = ẍ(T) = 0.
            let (v0, a0) = (self.v0, self.a0);
            let c3 = (20.0 * d - 12.0 * v0 * tt - 3.0 * a0 * tt * tt) / (2.0 * tt.powi(3));
            let c4 = (-30.0 * d + 16.0 * v0 * tt + 3.0 * a0 * tt * tt) / (2.0 * tt.powi(4));
            let c5 = (12.0 * d - 6.0 * v0 * tt - a0 * tt * tt) / (2.0 * tt.powi(5));
            let u = t - self.t0;
            return Sample {
                x: self.from + u * (v0 + u * (a0 / 2.0 + u * (c3 + u * (c4 + u * c5)))),
                dx: v0 + u * (a0 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5))),
                ddx: a0 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5)),
            };
        }
        let s = (t - self.t0) / tt;
        let (s2, s3) = (s * s, s * s * s);
        let pos = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
        let vel = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / tt;
        let acc = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (tt * tt);
        Sample {
            x: self.from + d * pos,
            dx: d * vel,
            ddx: d * acc,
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
    fn retargeting_keeps_the_value_continuous() {
        let r = MinJerk::new(0.0, 10.0, 0.0, 1.0);
        let x = r.sample(0.4).x;
        let r2 = r.retarget(0.4, -3.0, 0.5);
        assert_eq!(r2.sample(0.4).x, x);
        assert_eq!(r2.sample(0.9).x, -3.0);
        assert_eq!(MinJerk::new(1.0, 4.0, 2.0, 0.0).sample(2.0).x, 4.0);
    }

    #[test]
    fn retargeting_midway_keeps_velocity_and_acceleration_and_ends_at_rest() {
        let r = MinJerk::new(0.0, 10.0, 0.0, 1.0);
        for (t, to, d) in [(0.3, -3.0, 0.5), (0.5, 20.0, 2.0), (0.8, 10.0, 0.1)] {
            let (a, r2) = (r.sample(t), r.retarget(t, to, d));
            let b = r2.sample(t);
            assert!((a.x - b.x).abs() < 1e-12, "{a:?} {b:?}");
            assert!((a.dx - b.dx).abs() < 1e-12, "{a:?} {b:?}");
            assert!((a.ddx - b.ddx).abs() < 1e-9, "{a:?} {b:?}");
            let end = r2.sample(t + d - 1e-12);
            assert!((end.x - to).abs() < 1e-6 && end.dx.abs() < 1e-6, "{end:?}");
            assert!(end.ddx.abs() < 1e-3 * (1.0 + a.ddx.abs()), "{end:?}");
            assert_eq!(r2.sample(t + d).x, to);
            // The derivatives are those of the value.
            let h = 1e-6;
            for u in [t + 0.1 * d, t + 0.5 * d, t + 0.9 * d] {
                let (p, m) = (r2.sample(u + h), r2.sample(u - h));
                assert!(((p.x - m.x) / (2.0 * h) - r2.sample(u).dx).abs() < 1e-5);
                assert!(((p.dx - m.dx) / (2.0 * h) - r2.sample(u).ddx).abs() < 1e-3);
            }
        }
    }
}
