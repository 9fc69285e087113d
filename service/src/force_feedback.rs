//! Force feedback on the force-controlled rows, with eq. (2) as the feed-forward:
//!
//! ```text
//! f_f* = f_ref + K_p (f_ref − f_meas) + K_i ∫(f_ref − f_meas) dt
//! ```
//!
//! Eq. (2) gives the torque that makes the contacts exert `f_f*` when the model is exact. On a
//! real robot the masses and inertias are off, and the force the rows exert differs from
//! `f_f*` by a bias that changes slowly with the posture. The integral term learns that bias
//! from the measured wrench (mapped onto the row like the row itself: its direction, the moment
//! about the contact point); the proportional term speeds up the response.
//!
//! - The integral is kept as a force (`K_i ∫e`), so a gain change makes no jump, and a row
//!   retargeted while force-controlled carries it over. A row that starts to be
//!   force-controlled (a make, a break, a `set_force` on a supporting row) starts with none.
//! - Anti-windup: the correction `|f_f* − f_ref|` is bounded by `max_force_correction`, and
//!   the integral stops growing there; `f_f*` stays within `±max_force`.
//! - A row without a finite measurement keeps its integral as it was and drops the
//!   proportional term (feed-forward plus the bias learnt so far); the step reports it.
//! - With zero gains `f_f* = f_ref`: the paper's law, bit for bit.
//!
//! [`update_rows`] is the feedback pass of a step: it runs before the row layout puts
//! `f_f* = f_ref + correction` into eq. (2).

use pfc_proto::config::{ControllerSettings, ForceGains};

use crate::contact::{Contact, Phase, RowMode};

/// Longest time step the integral takes (s): after a gap in the states (a lost link), the
/// integral does not jump by what a long `dt` would give.
const MAX_FEEDBACK_DT: f64 = 0.02;

/// The feedback state of one force-controlled row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowFeedback {
    /// The integral term `K_i ∫(f_ref − f_meas) dt`, N (N·m for moment rows).
    pub integral: f64,
    /// The last correction `f_f* − f_ref` put into eq. (2), N.
    pub correction: f64,
}

/// What one update of a row's feedback did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Update {
    /// No gains: `f_f* = f_ref`.
    FeedForward,
    /// The measurement was used.
    Measured,
    /// The gains are on but the row had no finite measurement: feed-forward plus the integral
    /// held.
    Missing,
}

/// The bounds of a feedback update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bounds {
    /// Largest `|f_f* − f_ref|`, N.
    pub correction: f64,
    /// Largest `|f_f*|`, N (the force limit of the safety settings).
    pub force: f64,
}

impl RowFeedback {
    /// A row that starts to be force-controlled: no integral, no correction.
    pub fn start() -> Self {
        Self::default()
    }

    /// Updates the row for the reference `f_ref`, the measured force `measured` and the time
    /// `dt` since the last step; returns `f_f*` and what was done.
    ///
    /// `e = f_ref − f_meas`; the integral grows by `K_i·e·dt` unless the correction is at its
    /// bound and the error pushes it further (conditional integration).
    pub(crate) fn update(
        &mut self,
        gains: ForceGains,
        f_ref: f64,
        measured: Option<f64>,
        dt: f64,
        bounds: Bounds,
    ) -> (f64, Update) {
        if gains.kp == 0.0 && gains.ki == 0.0 && self.integral == 0.0 {
            self.correction = 0.0;
            return (f_ref, Update::FeedForward);
        }
        let c = bounds.correction;
        let (p, how) = match measured.filter(|m| m.is_finite()) {
            Some(m) => {
                let e = f_ref - m;
                let grown = self.integral + gains.ki * e * dt;
                // Towards zero always; away from it up to the bound only.
                self.integral = if grown.abs() < self.integral.abs() {
                    grown
                } else {
                    grown.clamp(-c, c)
                };
                (gains.kp * e, Update::Measured)
            }
            None => (0.0, Update::Missing),
        };
        let correction = (p + self.integral).clamp(-c, c);
        let f = (f_ref + correction).clamp(-bounds.force, bounds.force);
        self.correction = f - f_ref;
        (f, how)
    }
}

/// Updates the feedback of every force-controlled row of `contacts` at `t`, `dt` after the
/// last step, from the wrench measured on each contact (`measured`, in contact order); the
/// default gains and the bounds are those of `settings`. Returns the rows whose gains are on
/// but whose measurement is missing or not finite.
pub(crate) fn update_rows(
    contacts: &mut [Contact],
    measured: &[Option<[f64; 6]>],
    settings: &ControllerSettings,
    t: f64,
    dt: f64,
) -> usize {
    let dt = dt.clamp(0.0, MAX_FEEDBACK_DT);
    let defaults = ForceGains {
        kp: settings.force_kp,
        ki: settings.force_ki,
    };
    let bounds = Bounds {
        correction: settings.max_force_correction,
        force: settings.max_force,
    };
    let mut missing = 0;
    for (c, measured) in contacts.iter_mut().zip(measured) {
        // While a contact is made, the rows that will support run their ramp to zero
        // feed-forward: the handover that follows is smooth whatever force they exert.
        let ramping_to_support = match c.phase {
            Phase::Making { support, .. } => support,
            _ => [false; 6],
        };
        let gains = c.gains.unwrap_or(defaults);
        for k in 0..c.kind.rows() {
            if ramping_to_support[k] {
                continue;
            }
            if let RowMode::Force(r) = c.rows[k] {
                let m = measured.map(|w| c.row_of_wrench(k, &w));
                let (_, how) = c.feedback[k].update(gains, r.sample(t).x, m, dt, bounds);
                if how == Update::Missing {
                    missing += 1;
                }
            }
        }
    }
    missing
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: Bounds = Bounds {
        correction: 5.0,
        force: 100.0,
    };

    #[test]
    fn zero_gains_give_the_reference_bit_for_bit() {
        let mut r = RowFeedback::start();
        let (f, how) = r.update(ForceGains::default(), 20.123456789, Some(17.0), 1e-3, B);
        assert_eq!(f.to_bits(), 20.123456789f64.to_bits());
        assert_eq!(how, Update::FeedForward);
        assert_eq!(r.integral, 0.0);
    }

    #[test]
    fn the_integral_removes_a_constant_bias() {
        // A plant that exerts the command minus 2 N, measured one step late.
        let gains = ForceGains { kp: 0.2, ki: 100.0 };
        let mut r = RowFeedback::start();
        let mut measured = 18.0;
        for _ in 0..2000 {
            let (f, _) = r.update(gains, 20.0, Some(measured), 1e-3, B);
            measured = f - 2.0;
        }
        assert!((measured - 20.0).abs() < 1e-9, "{measured}");
        assert!((r.integral - 2.0).abs() < 1e-9, "{}", r.integral);
    }

    #[test]
    fn the_integral_stops_at_its_bound_and_comes_back_at_once() {
        let gains = ForceGains { kp: 0.0, ki: 100.0 };
        let mut r = RowFeedback::start();
        // A row that cannot reach its target: the integral winds up to the bound, no further.
        for _ in 0..5000 {
            r.update(gains, 20.0, Some(0.0), 1e-3, B);
        }
        assert_eq!(r.integral, 5.0);
        assert_eq!(r.correction, 5.0);
        // The error reverses: the integral unwinds from the bound, not from far beyond it.
        r.update(gains, 20.0, Some(30.0), 1e-3, B);
        assert!((r.integral - 4.0).abs() < 1e-12, "{}", r.integral);
    }

    #[test]
    fn the_command_stays_within_the_force_limit() {
        let gains = ForceGains { kp: 0.5, ki: 0.0 };
        let mut r = RowFeedback::start();
        let (f, _) = r.update(gains, 99.0, Some(90.0), 1e-3, B);
        assert_eq!(f, 100.0);
    }

    #[test]
    fn a_missing_or_non_finite_measurement_holds_the_integral() {
        let gains = ForceGains { kp: 0.3, ki: 100.0 };
        let mut r = RowFeedback::start();
        r.update(gains, 20.0, Some(19.0), 1e-3, B);
        let held = r.integral;
        for m in [None, Some(f64::NAN), Some(f64::INFINITY)] {
            let (f, how) = r.update(gains, 20.0, m, 1e-3, B);
            assert_eq!(how, Update::Missing);
            assert_eq!(r.integral, held);
            assert_eq!(f, 20.0 + held);
        }
    }
}
