//! The contact set: the contacts in row order (each with its row modes — supporting rows in
//! `J_s`, force-controlled rows in `J_f` with their reference `f_ref` and force feedback, so
//! that eq. (2) is given `f_f* = f_ref + correction` — and its transition phase), the contacts
//! waiting to touch, and the wrenches measured with the last state.
//!
//! The changes of contacts are methods here, already checked (`validate.rs`); the making and
//! breaking of contacts is in `transitions.rs`, the feedback pass in [`crate::force_feedback`].

use pfc_proto::config::{ControllerSettings, ForceGains, TransitionMode};
use pfc_proto::ContactWrench;

use super::task_stack::TaskStack;
use super::{RowInfo, MAX_CONTACTS};
use crate::contact::{Contact, Phase, RowMode};
use crate::trajectory::MinJerk;

/// A contact waiting to touch before it is added.
#[derive(Clone, Debug)]
pub(super) struct Pending {
    pub(super) contact: Contact,
    pub(super) measured: Option<[f64; 6]>,
    pub(super) targets: [Option<f64>; 6],
    pub(super) duration: f64,
    pub(super) release_task: Option<String>,
    pub(super) immediate: bool,
}

/// The contacts of the controller, those waiting to touch, and their measured wrenches.
#[derive(Clone, Debug)]
pub struct ContactSet {
    /// The contacts, in row order.
    pub(super) contacts: Vec<Contact>,
    /// The contacts waiting to touch.
    pub(super) pending: Vec<Pending>,
    /// The wrench measured on each contact with the last state (`MAX_CONTACTS` slots, in
    /// contact order; `None` when missing or not finite).
    pub(super) measured: Vec<Option<[f64; 6]>>,
}

impl ContactSet {
    /// No contacts, with room for [`MAX_CONTACTS`].
    pub(super) fn new() -> Self {
        Self {
            contacts: Vec::with_capacity(MAX_CONTACTS),
            pending: Vec::with_capacity(MAX_CONTACTS),
            measured: vec![None; MAX_CONTACTS],
        }
    }

    /// The contacts, in row order.
    pub(super) fn as_slice(&self) -> &[Contact] {
        &self.contacts
    }

    /// Names of the contacts waiting to touch.
    pub(super) fn pending_names(&self) -> impl Iterator<Item = &str> {
        self.pending.iter().map(|p| p.contact.name.as_str())
    }

    /// Gives back the room a step may use (a contact made), after a restore from a snapshot
    /// (a clone is only as large as its contents), so that a step never allocates.
    pub(super) fn reserve(&mut self) {
        self.contacts
            .reserve(MAX_CONTACTS.saturating_sub(self.contacts.len()));
        self.pending
            .reserve(MAX_CONTACTS.saturating_sub(self.pending.len()));
    }

    /// The wrenches of the last state, by contact name. A wrench that is not finite is no
    /// measurement: its contact runs feed-forward.
    pub(super) fn read_measurements(&mut self, wrenches: &[ContactWrench]) {
        let measured = |name: &str| {
            wrenches
                .iter()
                .find(|w| w.name == name)
                .map(ContactWrench::as_array)
                .filter(|w| w.iter().all(|x| x.is_finite()))
        };
        for ci in 0..self.contacts.len() {
            self.measured[ci] = measured(&self.contacts[ci].name);
        }
        for p in &mut self.pending {
            p.measured = measured(&p.contact.name);
        }
    }

    /// The first row of contact `ci` in `J_c`.
    pub(super) fn row_base(&self, ci: usize) -> usize {
        self.contacts[..ci].iter().map(|c| c.nrows()).sum()
    }

    /// The force on row `k` of contact `ci` now: measured if a wrench came with the last
    /// state, else the target (force-controlled) or the last predicted support force (from
    /// the last step's `rows`).
    pub(super) fn row_force_now(&self, ci: usize, k: usize, t: f64, rows: &[RowInfo]) -> f64 {
        let c = &self.contacts[ci];
        if let Some(w) = &self.measured[ci] {
            return c.row_of_wrench(k, w);
        }
        match c.rows[k] {
            RowMode::Force(r) => r.sample(t).x,
            RowMode::Supporting | RowMode::Handover { .. } => rows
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
    pub(super) fn handover(
        &self,
        ci: usize,
        k: usize,
        t: f64,
        settings: &ControllerSettings,
    ) -> RowMode {
        let duration = settings.handover_time;
        let c = &self.contacts[ci];
        match c.rows[k] {
            RowMode::Force(r)
                if settings.transitions == TransitionMode::Smooth && duration > 0.0 =>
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

    /// Replaces every contact (a new stack): none is pending any more.
    pub(super) fn replace(&mut self, contacts: Vec<Contact>) {
        self.contacts = contacts;
        self.pending.clear();
    }

    /// Row `k` of contact `ci` follows a new force target from `t` (`rows`: the last step's).
    pub(super) fn set_force(
        &mut self,
        (ci, k): (usize, usize),
        target: f64,
        duration: f64,
        t: f64,
        rows: &[RowInfo],
    ) {
        // A force-controlled row continues its reference (value, rate and its derivative: no
        // jump in f_f*); any other starts from the force it has now. Its feedback carries on;
        // a row that starts to be force-controlled starts its feedback afresh.
        let from = self.row_force_now(ci, k, t, rows);
        let contact = &mut self.contacts[ci];
        match contact.rows[k] {
            RowMode::Force(r) => contact.rows[k] = RowMode::Force(r.retarget(t, target, duration)),
            _ => contact.start_force(k, MinJerk::new(from, target, t, duration)),
        }
        // While the contact is made, a row asked for a force stays force-controlled when the
        // making ends (it is not handed over to the supports).
        if let Phase::Making { support, .. } = &mut contact.phase {
            support[k] = false;
        }
    }

    /// The force-feedback gains of contact `ci`.
    pub(super) fn set_gains(&mut self, ci: usize, gains: ForceGains) {
        self.contacts[ci].gains = Some(gains);
    }

    /// Row `k` of contact `ci` starts to support at `t` (handed over when smooth).
    pub(super) fn support_row(
        &mut self,
        (ci, k): (usize, usize),
        t: f64,
        settings: &ControllerSettings,
    ) {
        self.contacts[ci].rows[k] = self.handover(ci, k, t, settings);
    }

    /// Contact `ci` starts to break at `t`: every row ramps from the force it has now to zero
    /// over `duration` (`rows`: the last step's), and it is removed at the end of the ramp.
    pub(super) fn start_break(&mut self, ci: usize, duration: f64, t: f64, rows: &[RowInfo]) {
        for k in 0..self.contacts[ci].nrows() {
            let ramp = MinJerk::new(self.row_force_now(ci, k, t, rows), 0.0, t, duration);
            // A force-controlled row keeps its feedback (the bias it learnt).
            let contact = &mut self.contacts[ci];
            match contact.rows[k] {
                RowMode::Force(_) => contact.rows[k] = RowMode::Force(ramp),
                _ => contact.start_force(k, ramp),
            }
        }
        self.contacts[ci].phase = Phase::Breaking { end: t + duration };
    }

    /// Adds a contact waiting to touch. An immediate contact is made at once; any other when
    /// it touches (in hard-switch mode too, where it then switches in one step).
    pub(super) fn add_pending(
        &mut self,
        pending: Pending,
        t: f64,
        settings: &ControllerSettings,
        tasks: &mut TaskStack,
    ) {
        let immediate = pending.immediate;
        self.pending.push(pending);
        if immediate {
            let idx = self.pending.len() - 1;
            self.make_contact(idx, t, settings, tasks);
        }
    }

    /// Ends the handovers that are over at `t` (their rows now supporting); returns the blend
    /// weight of the torques of the others, the smallest minimum-jerk weight `s ∈ [0, 1)` (1
    /// when no row is handed over).
    ///
    /// Rows handed over from force control to support blend the two torques: both give `q̈₁`
    /// under rigid contacts, so the blend only moves the force smoothly between them.
    pub(super) fn advance_handovers(&mut self, t: f64) -> f64 {
        let mut blend = 1.0f64;
        for c in &mut self.contacts {
            for k in 0..c.kind.rows() {
                if let RowMode::Handover { t0, duration, .. } = c.rows[k] {
                    let s = MinJerk::new(0.0, 1.0, t0, duration).sample(t).x;
                    if s >= 1.0 {
                        c.rows[k] = RowMode::Supporting;
                    } else {
                        blend = blend.min(s);
                    }
                }
            }
        }
        blend
    }

    /// Updates the force feedback of every force-controlled row at `t`, `dt` after the last
    /// step (see [`crate::force_feedback::update_rows`]); returns the rows whose gains are on
    /// but whose measurement is missing or not finite.
    pub(super) fn update_feedback(
        &mut self,
        settings: &ControllerSettings,
        t: f64,
        dt: f64,
    ) -> usize {
        crate::force_feedback::update_rows(&mut self.contacts, &self.measured, settings, t, dt)
    }
}
