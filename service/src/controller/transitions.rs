//! Contact transitions: a contact is made when it touches (its rows ramp from the measured
//! force to their targets, then the supporting ones are handed over from `J_f` to `J_s`),
//! broken by ramping every row to zero and removed at the end (its frame's pose then held by
//! a task of the [`TaskStack`]).

use pfc_dynamics::{Data, Model};
use pfc_proto::config::{ControllerSettings, TransitionMode};

use super::contact_set::ContactSet;
use super::task_stack::TaskStack;
use crate::contact::{Phase, RowMode};
use crate::trajectory::MinJerk;

impl ContactSet {
    /// Removes contact `ci` at once and holds its frame's pose with a task.
    pub(super) fn remove_now(
        &mut self,
        ci: usize,
        settings: &ControllerSettings,
        tasks: &mut TaskStack,
        model: &Model,
        data: &Data,
    ) {
        let contact = self.contacts.remove(ci);
        self.measured.remove(ci);
        self.measured.push(None);
        tasks.hold_pose_of(contact, model, data, settings.hold_kp);
    }

    /// Adds pending contact `idx` with its rows force-controlled from the measured force; the
    /// approach and pose-holding tasks of the contact leave `tasks`.
    pub(super) fn make_contact(
        &mut self,
        idx: usize,
        t: f64,
        settings: &ControllerSettings,
        tasks: &mut TaskStack,
    ) {
        let p = self.pending.remove(idx);
        let ci = self.contacts.len();
        let hard = settings.transitions == TransitionMode::Hard;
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
        tasks.remove_released(&contact.hold_task_name, p.release_task.as_ref());
        self.measured[ci] = measured;
        self.contacts.push(contact);
    }

    /// Makes the pending contacts that touch, ends finished ramps, removes broken contacts.
    pub(super) fn advance_transitions(
        &mut self,
        t: f64,
        settings: &ControllerSettings,
        tasks: &mut TaskStack,
        model: &Model,
        data: &Data,
    ) {
        let mut i = 0;
        while i < self.pending.len() {
            let p = &self.pending[i];
            let touching = p.immediate
                || p.measured.is_some_and(|w| {
                    let force = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
                    force >= settings.contact_threshold
                });
            if touching {
                self.make_contact(i, t, settings, tasks);
            } else {
                i += 1;
            }
        }
        let mut ci = 0;
        while ci < self.contacts.len() {
            match self.contacts[ci].phase {
                Phase::Breaking { end } if t >= end => {
                    self.remove_now(ci, settings, tasks, model, data);
                    continue;
                }
                Phase::Making { end, support } if t >= end => {
                    self.end_making(ci, support, t, settings);
                }
                _ => {}
            }
            ci += 1;
        }
    }

    /// The making of contact `ci` ends at `t`: the rows marked in `support` are handed over.
    fn end_making(&mut self, ci: usize, support: [bool; 6], t: f64, settings: &ControllerSettings) {
        let handover = if settings.transitions == TransitionMode::Hard {
            0.0
        } else {
            settings.handover_time
        };
        let c = &mut self.contacts[ci];
        for k in 0..c.nrows() {
            // A row already handed over or supporting (by a `support_row` during the making)
            // keeps its mode: cutting its handover short would jump.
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
}
