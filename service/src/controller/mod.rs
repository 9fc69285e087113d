//! The controller: contacts, tasks, transitions and the control step of eq. (2).
//!
//! One concept per file:
//! - this file: the [`Controller`] type, its workspace, construction and accessors;
//! - [`validate`]: every check of a state, a stack, a setting or a target (the one place a
//!   state is validated; the node maps its [`ControlError`]);
//! - `apply`: run-time changes, as transactions that roll back when the base cannot be held;
//! - `transitions`: making and breaking contacts, handovers;
//! - `feedback`: the force feedback on the force-controlled rows;
//! - `step`: the control step (hierarchy, RNEA, handover blend, safety clip);
//! - `layout`: the row layout (`J_c`, `J_s`, `J_f`, `f_f*`) and the torque solve of eq. (2);
//! - `certify`: the certificate of the torque (residuals of eq. (2), contact margins);
//! - `view`: the configuration as status reports it.

mod apply;
mod certify;
mod feedback;
mod layout;
mod step;
mod transitions;
pub mod validate;
mod view;

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::linalg::Tolerance;
use pfc_dynamics::{com_from_kinematics, kinematics_for_control, update_com_jacobian, Data, Model};
use pfc_proto::config::{ControllerSettings, StackConfig};

use crate::certificate::{Certificate, ForcePredictor};
use crate::contact::Contact;
use crate::error::ControlError;
use crate::hierarchy::Hierarchy;
use crate::law::{SupportRow, TorqueSolver};
use crate::limits::MAX_CONTACT_ROWS;
use crate::support::RowForce;
use crate::task::Task;

pub use validate::{check_force_gains, check_limits_within, check_settings, check_state};

/// Most contacts a controller holds at once (the workspace is sized for them).
pub const MAX_CONTACTS: usize = 8;
/// Most motion tasks a controller holds at once.
pub const MAX_TASKS: usize = 16;
const MAX_ROWS: usize = 6 * MAX_CONTACTS;
/// Most limit rows on the supporting forces in one layout.
const MAX_SUPPORT_ROWS: usize = MAX_CONTACTS * MAX_CONTACT_ROWS;

/// The layout of one row of `J_c` in a step's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowInfo {
    /// Index of the contact in [`Controller::contacts`] at this step.
    pub contact: usize,
    /// Row within the contact (0..3 force, 3..6 moment).
    pub row: usize,
    /// Supporting (`J_s`) or force-controlled (`J_f`).
    pub supporting: bool,
    /// Row direction, world axes.
    pub direction: [f64; 3],
    /// The reference `f_ref` of a force-controlled row (what it should exert), else the
    /// predicted supporting force `f_s`.
    pub force: f64,
    /// A force-controlled row: the force feedback's correction, so that eq. (2) is given
    /// `f_f* = f_ref + correction` (0 with zero gains).
    pub correction: f64,
    /// The measured force along the row, when the contact's wrench was given.
    pub measured: Option<f64>,
    /// A force-controlled row whose target is held: its ramp has ended and its contact is
    /// not being made or broken (what the force RMSE is measured over).
    pub held: bool,
}

/// The result of one control step. Buffers are reused from step to step.
#[derive(Clone, Debug)]
pub struct ControlOutput {
    /// Joint torques τ* (n), N·m.
    pub tau: DVector<f64>,
    /// `q̈₁`, the acceleration the hierarchy asks (nv).
    pub qdd: DVector<f64>,
    /// Every row of `J_c`, contacts in order.
    pub rows: Vec<RowInfo>,
    /// The force-controlled rows' `f_f*` given to eq. (2) (the reference plus the force
    /// feedback's correction), in row order.
    pub f_f_star: Vec<f64>,
    /// The supporting rows' forces predicted by the rigid-contact model, in row order.
    pub f_s: Vec<f64>,
    /// Per task (in priority order): the norm of its position error.
    pub task_errors: Vec<f64>,
    /// Per task: DoFs it could use (rank of `J_i N_p(i)`).
    pub task_ranks: Vec<usize>,
    /// Joints whose torque was clipped to its limit in this step.
    pub clipped: usize,
    /// Which joints were clipped (indices in joint order, `clipped` of them).
    pub clipped_joints: Vec<usize>,
    /// Force-controlled rows with feedback gains whose measurement was missing or not finite
    /// in this step: they ran feed-forward, their integral held.
    pub feedback_missing: usize,
    /// How exactly τ realises eq. (2), and the supporting contacts' margins.
    pub certificate: Certificate,
}

/// A contact waiting to touch before it is added.
#[derive(Clone, Debug)]
struct Pending {
    contact: Contact,
    measured: Option<[f64; 6]>,
    targets: [Option<f64>; 6],
    duration: f64,
    release_task: Option<String>,
    immediate: bool,
}

/// The partial force controller of eq. (2) for one robot.
///
/// Build it with [`Controller::new`] from a model, a [`StackConfig`] and the current state;
/// call [`Controller::step`] at the control rate and [`Controller::apply`] for run-time
/// changes. A refused change leaves the configuration as it was; a failed step returns an
/// error and no torque.
#[derive(Clone, Debug)]
pub struct Controller {
    model: Model,
    data: Data,
    settings: ControllerSettings,
    /// The settings the controller was built with: their safety limits are the loosest a
    /// later stack may ask.
    ceiling: ControllerSettings,
    contacts: Vec<Contact>,
    pending: Vec<Pending>,
    tasks: Vec<Task>,
    measured: Vec<Option<[f64; 6]>>,
    q: DVector<f64>,
    v: DVector<f64>,
    time: f64,
    // Workspace.
    jac: DMatrix<f64>,
    j_c: DMatrix<f64>,
    c_rhs: Vec<f64>,
    j_s: DMatrix<f64>,
    j_task: DMatrix<f64>,
    t_rhs: Vec<f64>,
    hierarchy: Hierarchy,
    torque: TorqueSolver,
    b: DVector<f64>,
    b_rnea: DVector<f64>,
    tau_old: DVector<f64>,
    f_s_old: Vec<f64>,
    tau_limit: Vec<f64>,
    // The constrained choice of the internal forces and the certificate.
    support_rows: Vec<SupportRow>,
    row_forces: [[RowForce; 6]; MAX_CONTACTS],
    predictor: ForcePredictor,
    residual: DVector<f64>,
    row_buf: DVector<f64>,
    df: Vec<f64>,
    out: ControlOutput,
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
        let nv = model.nv;
        let n = nv - 6;
        let tol = Tolerance::new(stack.settings.pinv_rtol, 1e-12);
        let data = Data::new(&model);
        let mut c = Self {
            data,
            settings: stack.settings.clone(),
            ceiling: stack.settings.clone(),
            contacts: Vec::with_capacity(MAX_CONTACTS),
            pending: Vec::with_capacity(MAX_CONTACTS),
            tasks: Vec::with_capacity(MAX_TASKS),
            measured: vec![None; MAX_CONTACTS],
            q: q.clone(),
            v: v.clone(),
            time: t,
            jac: DMatrix::zeros(6, nv),
            j_c: DMatrix::zeros(MAX_ROWS, nv),
            c_rhs: vec![0.0; MAX_ROWS],
            j_s: DMatrix::zeros(MAX_ROWS, nv),
            j_task: DMatrix::zeros(nv.max(6), nv),
            t_rhs: vec![0.0; nv.max(6)],
            hierarchy: Hierarchy::new(nv, MAX_ROWS, tol),
            torque: TorqueSolver::with_limits(nv, MAX_ROWS, MAX_SUPPORT_ROWS, tol),
            b: DVector::zeros(nv),
            b_rnea: DVector::zeros(nv),
            tau_old: DVector::zeros(n),
            f_s_old: Vec::with_capacity(MAX_ROWS),
            tau_limit: Vec::new(),
            support_rows: Vec::with_capacity(MAX_SUPPORT_ROWS),
            row_forces: [[RowForce::Fixed(0.0); 6]; MAX_CONTACTS],
            predictor: ForcePredictor::new(&model, MAX_ROWS),
            residual: DVector::zeros(nv),
            row_buf: DVector::zeros(MAX_ROWS),
            df: vec![0.0; 2 * MAX_ROWS],
            out: ControlOutput {
                tau: DVector::zeros(n),
                qdd: DVector::zeros(nv),
                rows: Vec::with_capacity(MAX_ROWS),
                f_f_star: Vec::with_capacity(MAX_ROWS),
                f_s: Vec::with_capacity(MAX_ROWS),
                task_errors: Vec::with_capacity(MAX_TASKS),
                task_ranks: Vec::with_capacity(MAX_TASKS),
                clipped: 0,
                clipped_joints: Vec::with_capacity(n),
                feedback_missing: 0,
                certificate: Certificate::with_capacity(MAX_CONTACTS),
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
        &self.settings
    }

    /// The settings the controller was built with: a later stack may tighten their safety
    /// limits, not loosen them.
    pub fn ceiling(&self) -> &ControllerSettings {
        &self.ceiling
    }

    /// The torque bound of each joint in force (N·m, joint order; infinite when unbounded):
    /// the lower of `max_torque` and, with `clip_to_effort_limits`, the URDF's effort limit.
    pub fn torque_limits(&self) -> &[f64] {
        &self.tau_limit
    }

    /// The contacts, in row order.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The tasks, highest priority first.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    /// Names of the contacts waiting to touch.
    pub fn pending_contacts(&self) -> impl Iterator<Item = &str> {
        self.pending.iter().map(|p| p.contact.name.as_str())
    }

    /// The output of the last successful step.
    pub fn output(&self) -> &ControlOutput {
        &self.out
    }

    /// The dynamics workspace after the last step (kinematics of the last state).
    pub fn data(&self) -> &Data {
        &self.data
    }

    fn tolerance(&self) -> Tolerance {
        Tolerance::new(self.settings.pinv_rtol, 1e-12)
    }

    fn update_kinematics(&mut self) {
        kinematics_for_control(&self.model, &mut self.data, &self.q, &self.v);
        update_com_jacobian(&self.model, &mut self.data);
        com_from_kinematics(&self.model, &mut self.data);
    }
}
