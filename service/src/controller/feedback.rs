//! The force feedback pass of a step: each force-controlled row's correction from its measured
//! force ([`crate::force_feedback`]), before the row layout puts `f_f* = f_ref + correction`
//! into eq. (2).

use pfc_proto::config::ForceGains;

use super::Controller;
use crate::contact::{Phase, RowMode};
use crate::force_feedback::{Bounds, Update};

/// Longest time step the integral takes (s): after a gap in the states (a lost link), the
/// integral does not jump by what a long `dt` would give.
const MAX_FEEDBACK_DT: f64 = 0.02;

impl Controller {
    /// Updates the feedback of every force-controlled row at `t`, `dt` after the last step;
    /// counts the rows whose gains are on but whose measurement is missing or not finite.
    pub(super) fn update_feedback(&mut self, t: f64, dt: f64) {
        let dt = dt.clamp(0.0, MAX_FEEDBACK_DT);
        let defaults = ForceGains {
            kp: self.settings.force_kp,
            ki: self.settings.force_ki,
        };
        let bounds = Bounds {
            correction: self.settings.max_force_correction,
            force: self.settings.max_force,
        };
        self.out.feedback_missing = 0;
        for ci in 0..self.contacts.len() {
            let measured = self.measured[ci];
            let c = &mut self.contacts[ci];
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
                        self.out.feedback_missing += 1;
                    }
                }
            }
        }
    }
}
