//! Contact transitions: a contact is made when it touches (its rows ramp from the measured
//! force to their targets, then the supporting ones are handed over), broken by ramping
//! every row to zero and removed at the end (its frame's pose then held by a task).

use pfc_proto::config::TransitionMode;

use super::{Controller, MAX_TASKS};
use crate::contact::{Phase, RowMode};
use crate::task::Task;
use crate::trajectory::MinJerk;

impl Controller {
    /// The force on row `k` of contact `ci` now: measured if a wrench came with the last
    /// state, else the target (force-controlled) or the last predicted support force.
    pub(super) fn row_force_now(&self, ci: usize, k: usize, t: f64) -> f64 {
        let c = &self.contacts[ci];
        if let Some(w) = &self.measured[ci] {
            return c.row_of_wrench(k, w);
        }
        match c.rows[k] {
            RowMode::Force(r) => r.sample(t).x,
            RowMode::Supporting | RowMode::Handover { .. } => self
                .out
                .rows
                .iter()
                .find(|x| x.contact == ci && x.row == k)
                .map_or(0.0, |x| x.force),
        }
    }

    /// The mode of row `k` of contact `ci` when it starts to support at `t`: a force-controlled
    /// row is handed over (its torque blended into the supporting one over `handover_time`),
    /// unless transitions are hard. The handover starts from the reference plus the force
    /// feedback's last correction: the `f_f*` that made the row exert the measured force, not
    /// the model's prediction of it, so a wrong model makes no jump at the switch.
    pub(super) fn handover(&self, ci: usize, k: usize, t: f64) -> RowMode {
        let duration = self.settings.handover_time;
        let c = &self.contacts[ci];
        match c.rows[k] {
            RowMode::Force(r)
                if self.settings.transitions == TransitionMode::Smooth && duration > 0.0 =>
            {
                RowMode::Handover {
                    force: r.sample(t).x + c.feedback[k].correction,
                    t0: t,
                    duration,
                }
            }
            _ => RowMode::Supporting,
        }
    }

    /// Removes contact `ci` at once and holds its frame's pose with a task.
    pub(super) fn remove_contact_now(&mut self, ci: usize) {
        let mut contact = self.contacts.remove(ci);
        self.measured.remove(ci);
        self.measured.push(None);
        let name = std::mem::take(&mut contact.hold_task_name);
        if self.tasks.len() < MAX_TASKS && !self.tasks.iter().any(|t| t.name == name) {
            let orientation = contact.nrows() == 6;
            let hold = Task::hold_pose(
                name,
                &self.model,
                &self.data,
                contact.point,
                orientation,
                self.settings.hold_kp,
            );
            self.tasks.insert(0, hold);
        }
    }

    /// Adds pending contact `idx` with its rows force-controlled from the measured force.
    pub(super) fn make_contact(&mut self, idx: usize, t: f64) {
        let p = self.pending.remove(idx);
        let ci = self.contacts.len();
        let hard = self.settings.transitions == TransitionMode::Hard;
        let mut contact = p.contact;
        let measured = p.measured;
        let mut support = [false; 6];
        for k in 0..contact.nrows() {
            let from = measured
                .map(|w| contact.row_of_wrench(k, &w))
                .unwrap_or(0.0);
            match (p.targets[k], hard) {
                (Some(x), false) => contact.start_force(k, MinJerk::new(from, x, t, p.duration)),
                (Some(x), true) => contact.start_force(k, MinJerk::hold(x)),
                (None, false) => {
                    support[k] = true;
                    contact.start_force(k, MinJerk::new(from, 0.0, t, p.duration));
                }
                (None, true) => contact.rows[k] = RowMode::Supporting,
            }
        }
        contact.phase = if hard {
            Phase::Active
        } else {
            Phase::Making {
                end: t + p.duration,
                support,
            }
        };
        // The approach and pose-holding tasks go (compared in place: a step does not allocate).
        self.tasks.retain(|task| {
            task.name != contact.hold_task_name && Some(&task.name) != p.release_task.as_ref()
        });
        self.measured[ci] = measured;
        self.contacts.push(contact);
    }

    /// Makes the pending contacts that touch, ends finished ramps, removes broken contacts.
    pub(super) fn advance_transitions(&mut self, t: f64) {
        let mut i = 0;
        while i < self.pending.len() {
            let p = &self.pending[i];
            let touching = p.immediate
                || p.measured.is_some_and(|w| {
                    let force = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
                    force >= self.settings.contact_threshold
                });
            if touching {
                self.make_contact(i, t);
            } else {
                i += 1;
            }
        }
        let mut ci = 0;
        while ci < self.contacts.len() {
            match self.contacts[ci].phase {
                Phase::Breaking { end } if t >= end => {
                    self.remove_contact_now(ci);
                    continue;
                }
                Phase::Making { end, support } if t >= end => {
                    let handover = if self.settings.transitions == TransitionMode::Hard {
                        0.0
                    } else {
                        self.settings.handover_time
                    };
                    let c = &mut self.contacts[ci];
                    for k in 0..c.nrows() {
                        // A row already handed over or supporting (by a `support_row` during
                        // the making) keeps its mode: cutting its handover short would jump.
                        if support[k] {
                            c.rows[k] = match c.rows[k] {
                                RowMode::Force(r) if handover > 0.0 => RowMode::Handover {
                                    force: r.sample(t).x + c.feedback[k].correction,
                                    t0: t,
                                    duration: handover,
                                },
                                RowMode::Force(_) => RowMode::Supporting,
                                other => other,
                            };
                        }
                    }
                    c.phase = Phase::Active;
                }
                _ => {}
            }
            ci += 1;
        }
    }
}
