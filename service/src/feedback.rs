//! Force feedback on the force-controlled rows, with eq. (2) as the feed-forward:
//!
//! ```text
//! f_f* = f_ref + K_p e + K_i I,    e = f_ref − f_meas,    I = Σ e·Δt   (per row)
//! ```
//!
//! Why this loop is sound: under rigid contacts eq. (2) maps `f_f*` onto the contact force
//! with unit gain within the step, so with a model error `d` and the force measured one
//! control period `T` later the row obeys `f(k+1) = f_f*(k) + d`. With `g = K_i T` the error
//! then follows `z² + (K_p − 1 + g) z − K_p = 0`, stable (Jury) for `0 ≤ K_p < 1` and
//! `0 < g < 2(1 − K_p)`, and the integral removes the steady error `d` that feed-forward
//! leaves. `settings.max_force_kp` and `settings.max_force_ki` bound the gains a stack may ask.
//!
//! - **Anti-windup**: the integral term `K_i I` is bounded by `max_force`, and the integral
//!   does not grow while `f_f*` is clipped to `±max_force` in the direction of the error
//!   (conditional integration).
//! - **Transitions**: a retarget carries the integral over; a row that becomes
//!   force-controlled from support (a break, a `set_force` on a supporting row) ramps from the
//!   measured force with the integral set so that `f_f*` starts at the force the torque
//!   already produced (bumpless); a row made anew starts with `I = 0`; a row handed over to
//!   support holds its last `f_f*` and drops the integral.
//! - **No measurement** (missing, or not finite): the row falls back to feed-forward, `f_f* =
//!   f_ref + K_i I` with `I` frozen, and is reported ([`Feedback::FeedForward`]).
//! - With `K_p = K_i = 0` the target is `f_ref` exactly: the paper's law.

/// How a force-controlled row's target was made in a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Feedback {
    /// Zero gains, or a Righetti or supporting row: `f_f* = f_ref`, the paper's law.
    #[default]
    Off,
    /// Closed on the measured force.
    Closed,
    /// Gains set, but the row's measurement was missing or not finite: feed-forward.
    FeedForward,
}

/// The force-feedback gains of one contact's rows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gains {
    /// `K_p` (dimensionless).
    pub kp: f64,
    /// `K_i` (1/s).
    pub ki: f64,
}

impl Gains {
    /// Whether both gains are zero (the paper's law).
    pub fn is_zero(&self) -> bool {
        self.kp == 0.0 && self.ki == 0.0
    }
}

/// The feedback state of one row: its integral `I = Σ e·Δt` (N·s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowFeedback {
    /// `∫(f_ref − f_meas) dt`, N·s (N·m·s for moment rows).
    pub integral: f64,
}

impl RowFeedback {
    /// The target `f_f*` of one step of `dt` seconds for the reference `f_ref` and the
    /// measurement `meas` (`None`: missing or not finite), bounded by `±max_force`; updates
    /// the integral.
    pub fn target(
        &mut self,
        gains: Gains,
        f_ref: f64,
        meas: Option<f64>,
        dt: f64,
        max_force: f64,
    ) -> (f64, Feedback) {
        if gains.is_zero() {
            return (f_ref, Feedback::Off);
        }
        let Some(m) = meas.filter(|m| m.is_finite()) else {
            let f = (f_ref + gains.ki * self.integral).clamp(-max_force, max_force);
            return (f, Feedback::FeedForward);
        };
        let e = f_ref - m;
        let before = self.integral;
        self.integral += e * dt;
        if gains.ki > 0.0 {
            let bound = max_force / gains.ki;
            self.integral = self.integral.clamp(-bound, bound);
        }
        let f = f_ref + gains.kp * e + gains.ki * self.integral;
        let clipped = f.clamp(-max_force, max_force);
        if clipped != f && (f - clipped) * e > 0.0 {
            // Saturated in the direction the error pushes: do not wind up.
            self.integral = before;
        }
        (clipped, Feedback::Closed)
    }

    /// The integral that makes the first target of a row starting at the measured force `meas`
    /// equal `now` (the force the current torque produces on it): bumpless transfer. Zero when
    /// `K_i` is zero or there is no measurement.
    pub fn bumpless(gains: Gains, now: f64, meas: Option<f64>) -> Self {
        match meas {
            Some(m) if gains.ki > 0.0 && m.is_finite() && now.is_finite() => Self {
                integral: (now - m) / gains.ki,
            },
            _ => Self::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_gains_are_the_feed_forward_law_exactly() {
        let mut r = RowFeedback::default();
        for meas in [None, Some(3.0), Some(f64::NAN)] {
            assert_eq!(
                r.target(Gains::default(), 20.0, meas, 1e-3, 500.0),
                (20.0, Feedback::Off)
            );
        }
        assert_eq!(r.integral, 0.0);
    }

    #[test]
    fn the_loop_removes_a_model_error_and_stays_bounded() {
        // f(k+1) = f_f*(k) + d: the plant of one row under rigid contacts with a model error.
        for (kp, ki) in [(0.0, 200.0), (0.3, 300.0), (0.5, 50.0)] {
            let g = Gains { kp, ki };
            let (mut r, mut f, d, dt) = (RowFeedback::default(), 0.0, -2.5, 1e-3);
            for _ in 0..2000 {
                let (u, mode) = r.target(g, 20.0, Some(f), dt, 500.0);
                assert_eq!(mode, Feedback::Closed);
                f = u + d;
            }
            assert!((f - 20.0).abs() < 1e-6, "{kp} {ki}: {f}");
        }
    }

    #[test]
    fn anti_windup_and_fallback() {
        let g = Gains { kp: 0.2, ki: 500.0 };
        let mut r = RowFeedback::default();
        // An unreachable force: the target saturates and the integral stops growing.
        for _ in 0..10_000 {
            let (u, _) = r.target(g, 100.0, Some(0.0), 1e-3, 150.0);
            assert!(u <= 150.0);
        }
        assert!(g.ki * r.integral <= 150.0 + 1e-9, "{}", r.integral);
        // No measurement: feed-forward with the integral frozen.
        let i = r.integral;
        let (u, mode) = r.target(g, 10.0, None, 1e-3, 150.0);
        assert_eq!(mode, Feedback::FeedForward);
        assert_eq!(u, (10.0 + g.ki * i).min(150.0));
        assert_eq!(r.integral, i);
        let (_, mode) = r.target(g, 10.0, Some(f64::INFINITY), 1e-3, 150.0);
        assert_eq!(mode, Feedback::FeedForward);
        // Bumpless: the first target is the force the torque already produced.
        let mut b = RowFeedback::bumpless(g, 42.0, Some(40.0));
        let (u, _) = b.target(g, 40.0, Some(40.0), 0.0, 500.0);
        assert!((u - 42.0).abs() < 1e-12);
    }
}
