//! The configuration: exactly what a run-time change may alter — the settings in force (and
//! the joint torque bounds they give), the contact set (contacts, row modes, transitions,
//! force feedback, measured wrenches, pending contacts) and the task stack. It is the one
//! unit of rollback: a change, or a request of several, runs on the configuration after a
//! snapshot of it, and the snapshot is put back when any change is refused or the supporting
//! rows `J_s` can no longer hold the base.

use pfc_proto::config::{ConfigChange, StackConfig};

use super::contact_set::ContactSet;
use super::settings::Settings;
use super::task_stack::TaskStack;
use super::Controller;
use crate::error::ControlError;

/// What a change may alter; cloned as the snapshot of a transaction. (The settings' ceiling
/// rides along: no change alters it.)
#[derive(Clone, Debug)]
pub struct Configuration {
    /// The settings in force, their ceiling and the torque bounds.
    pub(super) settings: Settings,
    /// The contacts, those waiting to touch and their measured wrenches.
    pub(super) contacts: ContactSet,
    /// The motion tasks in priority order.
    pub(super) tasks: TaskStack,
}

impl Controller {
    /// Applies one run-time change at time `t`. On error the configuration is unchanged and
    /// the error says what was refused.
    pub fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), ControlError> {
        self.apply_all(std::slice::from_ref(change), t)
            .map_err(|(_, e)| e)
    }

    /// Applies `changes` in order at time `t`, all or none: each change is checked on the
    /// configuration the ones before it left, and must leave supporting rows that can hold
    /// the base. On the first refusal the configuration is put back as it was before the
    /// first change, and the error comes with the index of the change refused.
    pub fn apply_all(
        &mut self,
        changes: &[ConfigChange],
        t: f64,
    ) -> Result<(), (usize, ControlError)> {
        self.transaction(|c| {
            for (i, change) in changes.iter().enumerate() {
                c.change(change, t)
                    .and_then(|()| c.check_support())
                    .map_err(|e| (i, e))?;
            }
            Ok(())
        })
    }

    /// Replaces the whole stack (validated as a whole; on error nothing changes).
    pub fn set_stack(&mut self, stack: &StackConfig) -> Result<(), ControlError> {
        self.transaction(|c| c.replace_stack(stack).and_then(|()| c.check_support()))
    }

    /// Runs `f` after a snapshot of the configuration, and puts the snapshot back if `f`
    /// fails.
    fn transaction<E>(&mut self, f: impl FnOnce(&mut Self) -> Result<(), E>) -> Result<(), E> {
        let snapshot = self.config.clone();
        let result = f(self);
        if result.is_err() {
            self.restore(snapshot);
        }
        result
    }

    /// Puts back a snapshot of the configuration.
    fn restore(&mut self, snapshot: Configuration) {
        self.config = snapshot;
        self.ws.set_tolerance(self.config.settings.tolerance());
        // The clones are only as large as their contents: give back the room a step may use
        // (a contact made, a pose-holding task added), so that it never allocates.
        self.config.contacts.reserve();
        self.config.tasks.reserve();
    }

    /// Whether the supporting rows can hold the base at the current state.
    fn check_support(&mut self) -> Result<(), ControlError> {
        let Configuration {
            settings, contacts, ..
        } = &self.config;
        self.ws
            .check_support(contacts, settings, &self.model, &self.data, &self.v)
    }
}
