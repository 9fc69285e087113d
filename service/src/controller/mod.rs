//! The controller: model, data and state, and the parts it owns, as TSID separates tasks and
//! contacts.
//!
//! - [`Configuration`](configuration::Configuration): what a run-time change may alter, and
//!   the one unit of rollback (`configuration.rs`), made of
//!   - the settings in force, their ceiling and the torque bounds (`settings.rs`);
//!   - the contact set: contacts, row modes, transitions, force feedback, measured wrenches
//!     (`contact_set.rs`, `transitions.rs`, [`crate::force_feedback`]);
//!   - the task stack, the motion tasks in priority order (`task_stack.rs`);
//! - the workspace, every buffer of a step and its output (`workspace.rs`, with the row
//!   layout of eq. (2) in `layout.rs` and the certificate in `certify.rs`).
//!
//! Run-time changes are in `apply.rs` (one handler per kind of change), every check in
//! [`validate`], the step in `step.rs`, the status view in `view.rs`.

mod apply;
mod certify;
mod configuration;
mod contact_set;
mod layout;
mod output;
mod settings;
mod step;
mod task_stack;
mod transitions;
pub mod validate;
mod view;
mod workspace;

use nalgebra::DVector;
use pfc_dynamics::{com_from_kinematics, kinematics_for_control, update_com_jacobian, Data, Model};
use pfc_proto::config::{ControllerSettings, StackConfig};

use crate::contact::Contact;
use crate::error::ControlError;
use crate::limits::MAX_CONTACT_ROWS;
use crate::task::Task;
use configuration::Configuration;
use contact_set::ContactSet;
use settings::Settings;
use task_stack::TaskStack;
use workspace::Workspace;

pub use output::{ControlOutput, RowInfo};
pub use validate::{check_force_gains, check_limits_within, check_settings, check_state};

/// Most contacts a controller holds at once (the workspace is sized for them).
pub const MAX_CONTACTS: usize = 8;
/// Most motion tasks a controller holds at once.
pub const MAX_TASKS: usize = 16;
const MAX_ROWS: usize = 6 * MAX_CONTACTS;
/// Most limit rows on the supporting forces in one layout.
const MAX_SUPPORT_ROWS: usize = MAX_CONTACTS * MAX_CONTACT_ROWS;

/// The partial force controller of eq. (2) for one robot.
///
/// Build it with [`Controller::new`] from a model, a [`StackConfig`] and the current state;
/// call [`Controller::step`] at the control rate and [`Controller::apply`] (or
/// [`Controller::apply_all`]) for run-time changes. A refused change leaves the configuration
/// as it was; a failed step returns an error and no torque.
#[derive(Clone, Debug)]
pub struct Controller {
    model: Model,
    data: Data,
    q: DVector<f64>,
    v: DVector<f64>,
    time: f64,
    /// Settings, contacts and tasks: what a change may alter.
    config: Configuration,
    /// Every buffer of a step.
    ws: Workspace,
}

impl Controller {
    /// A controller for `model` with the stack `stack`, at the state `(q, v)` and time `t`
    /// (targets the stack leaves out are taken from this state).
    pub fn new(
        model: Model,
        stack: &StackConfig,
        q: &DVector<f64>,
        v: &DVector<f64>,
        t: f64,
    ) -> Result<Self, ControlError> {
        if !model.has_free_flyer() {
            return Err(ControlError::Invalid {
                what: "model".into(),
                why: "the controller needs a free-flyer root".into(),
            });
        }
        let settings = Settings::new(&stack.settings);
        let mut c = Self {
            data: Data::new(&model),
            q: q.clone(),
            v: v.clone(),
            time: t,
            ws: Workspace::new(&model, settings.tolerance()),
            config: Configuration {
                settings,
                contacts: ContactSet::new(),
                tasks: TaskStack::new(),
            },
            model,
        };
        check_state(&c.model, t, q.as_slice(), v.as_slice())?;
        c.update_kinematics();
        c.set_stack(stack)?;
        Ok(c)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The current settings.
    pub fn settings(&self) -> &ControllerSettings {
        &self.config.settings.current
    }

    /// The settings the controller was built with: a later stack may tighten their safety
    /// limits, not loosen them.
    pub fn ceiling(&self) -> &ControllerSettings {
        &self.config.settings.ceiling
    }

    /// The torque bound of each joint in force (N·m, joint order; infinite when unbounded):
    /// the lower of `max_torque` and, with `clip_to_effort_limits`, the URDF's effort limit.
    pub fn torque_limits(&self) -> &[f64] {
        &self.config.settings.torque_bounds
    }

    /// The contacts, in row order.
    pub fn contacts(&self) -> &[Contact] {
        self.config.contacts.as_slice()
    }

    /// The tasks, highest priority first.
    pub fn tasks(&self) -> &[Task] {
        self.config.tasks.as_slice()
    }

    /// Names of the contacts waiting to touch.
    pub fn pending_contacts(&self) -> impl Iterator<Item = &str> {
        self.config.contacts.pending_names()
    }

    /// The output of the last successful step.
    pub fn output(&self) -> &ControlOutput {
        &self.ws.out
    }

    /// The dynamics workspace after the last step (kinematics of the last state).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// The reference of the first COM task at `t` (m), if there is one.
    pub fn com_reference(&self, t: f64) -> Option<[f64; 3]> {
        self.config.tasks.com_reference(t)
    }

    fn update_kinematics(&mut self) {
        kinematics_for_control(&self.model, &mut self.data, &self.q, &self.v);
        update_com_jacobian(&self.model, &mut self.data);
        com_from_kinematics(&self.model, &mut self.data);
    }
}
