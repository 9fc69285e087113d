//! The controller: contacts, tasks, transitions and the control step of eq. (2).

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::linalg::Tolerance;
use pfc_dynamics::{
    com_from_kinematics, kinematics_for_control, rnea, update_com_jacobian, Data, Model,
};
use pfc_proto::config::{
    ConfigChange, ContactConfig, ControlMode, ControllerSettings, StackConfig, TaskConfig,
    TaskKind, TorqueLimit, TransitionMode,
};
use pfc_proto::ContactWrench;

use crate::certificate::{Certificate, ContactCertificate, ForcePredictor};
use crate::contact::{Contact, Phase, RowMode};
use crate::error::ControlError;
use crate::hierarchy::Hierarchy;
use crate::law::{SupportRow, TorqueSolver};
use crate::limits::MAX_CONTACT_ROWS;
use crate::support::RowForce;
use crate::task::{check_gains, Task, TaskSpec};
use crate::trajectory::MinJerk;

/// Most contacts a controller holds at once (the workspace is sized for them).
pub const MAX_CONTACTS: usize = 8;
/// Most motion tasks a controller holds at once.
pub const MAX_TASKS: usize = 16;
const MAX_ROWS: usize = 6 * MAX_CONTACTS;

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
    /// `f_f*` for a force-controlled row, else the predicted supporting force `f_s`.
    pub force: f64,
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
    /// The force-controlled rows' targets `f_f*`, in row order.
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
            torque: TorqueSolver::with_limits(nv, MAX_ROWS, MAX_CONTACTS * MAX_CONTACT_ROWS, tol),
            b: DVector::zeros(nv),
            b_rnea: DVector::zeros(nv),
            tau_old: DVector::zeros(n),
            f_s_old: Vec::with_capacity(MAX_ROWS),
            tau_limit: Vec::new(),
            support_rows: Vec::with_capacity(MAX_CONTACTS * MAX_CONTACT_ROWS),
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
                certificate: Certificate::with_capacity(MAX_CONTACTS),
            },
            model,
        };
        c.check_state(q, v)?;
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

    fn check_state(&self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), ControlError> {
        let m = &self.model;
        if q.len() != m.nq {
            return Err(ControlError::WrongDimension {
                what: "q".into(),
                expected: m.nq,
                got: q.len(),
            });
        }
        if v.len() != m.nv {
            return Err(ControlError::WrongDimension {
                what: "v".into(),
                expected: m.nv,
                got: v.len(),
            });
        }
        if !q.iter().chain(v.iter()).all(|x| x.is_finite()) {
            return Err(ControlError::NonFinite("the state".into()));
        }
        let norm = q.rows(3, 4).norm();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(ControlError::InvalidValue {
                what: "base quaternion norm".into(),
                value: norm,
                why: "must be 1".into(),
            });
        }
        Ok(())
    }

    fn update_kinematics(&mut self) {
        kinematics_for_control(&self.model, &mut self.data, &self.q, &self.v);
        update_com_jacobian(&self.model, &mut self.data);
        com_from_kinematics(&self.model, &mut self.data);
    }

    // ----------------------------------------------------------------------------------------
    // Configuration.

    /// Replaces the whole stack (validated as a whole; on error nothing changes).
    pub fn set_stack(&mut self, stack: &StackConfig) -> Result<(), ControlError> {
        let n = self.model.nv - 6;
        check_settings(&stack.settings, n)?;
        check_limits_within(&stack.settings, &self.ceiling, n)?;
        if stack.contacts.len() > MAX_CONTACTS {
            return Err(ControlError::Capacity {
                what: "contacts".into(),
                capacity: MAX_CONTACTS,
            });
        }
        if stack.tasks.len() > MAX_TASKS {
            return Err(ControlError::Capacity {
                what: "tasks".into(),
                capacity: MAX_TASKS,
            });
        }
        let mut contacts = Vec::with_capacity(MAX_CONTACTS);
        for c in &stack.contacts {
            if contacts.iter().any(|x: &Contact| x.name == c.name) {
                return Err(ControlError::DuplicateName(c.name.clone()));
            }
            self.check_force_targets(c)?;
            contacts.push(Contact::from_config(&self.model, c)?);
        }
        let mut tasks = Vec::with_capacity(MAX_TASKS);
        for t in &stack.tasks {
            if tasks.iter().any(|x: &Task| x.name == t.name) {
                return Err(ControlError::DuplicateName(t.name.clone()));
            }
            self.check_com_task(&stack.settings, t)?;
            tasks.push(Task::from_config(
                &self.model,
                &self.data,
                &self.q,
                t,
                stack.settings.max_kp,
            )?);
        }
        self.transaction(|c| {
            c.settings = stack.settings.clone();
            let effort = c.settings.clip_to_effort_limits;
            let max_torque = c.settings.max_torque.as_ref();
            c.tau_limit = c.model.joints[2..]
                .iter()
                .enumerate()
                .map(|(k, j)| {
                    let cap = max_torque.and_then(|m| m.joint(k)).unwrap_or(f64::INFINITY);
                    if effort {
                        j.limits.effort.min(cap)
                    } else {
                        cap
                    }
                })
                .collect();
            c.contacts = contacts;
            c.tasks = tasks;
            c.pending.clear();
            let tol = c.tolerance();
            c.hierarchy.set_tolerance(tol);
            c.torque.set_tolerance(tol);
            Ok(())
        })
    }

    /// Applies one run-time change at time `t`. On error the configuration is unchanged and
    /// the error says what was refused.
    pub fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), ControlError> {
        if !t.is_finite() {
            return Err(ControlError::NonFinite("the time of the change".into()));
        }
        match change {
            ConfigChange::SetStack { stack } => self.set_stack(stack),
            ConfigChange::SetForce {
                contact,
                row,
                target,
                duration,
            } => {
                let duration = check_duration(*duration)?;
                self.check_force("force target", *target)?;
                let (ci, k) = self.find_row(contact, *row)?;
                self.transaction(|c| {
                    let from = c.row_force_now(ci, k, t);
                    c.contacts[ci].rows[k] =
                        RowMode::Force(MinJerk::new(from, *target, t, duration));
                    Ok(())
                })
            }
            ConfigChange::SupportRow { contact, row } => {
                let (ci, k) = self.find_row(contact, *row)?;
                self.transaction(|c| {
                    c.contacts[ci].rows[k] = c.handover(ci, k, t);
                    Ok(())
                })
            }
            ConfigChange::SetCom {
                task,
                target,
                duration,
            } => {
                let duration = check_duration(*duration)?;
                finite(target, "the COM target")?;
                let ti = match task {
                    Some(name) => self.task_index(name)?,
                    None => self
                        .tasks
                        .iter()
                        .position(|x| matches!(x.spec, TaskSpec::Com { .. }))
                        .ok_or_else(|| ControlError::UnknownTask("(a COM task)".into()))?,
                };
                let axes = match &self.tasks[ti].spec {
                    TaskSpec::Com { axes, .. } => *axes,
                    _ => [true; 3],
                };
                self.check_com_target(&self.settings, &axes, target)?;
                self.transaction(|c| match &mut c.tasks[ti].spec {
                    TaskSpec::Com { axes, reference } => {
                        let mut goal = reference.target();
                        for k in 0..3 {
                            if axes[k] {
                                goal[k] = target[k];
                            }
                        }
                        *reference = reference.retarget(t, goal, duration);
                        Ok(())
                    }
                    _ => Err(ControlError::Invalid {
                        what: format!("task '{}'", c.tasks[ti].name),
                        why: "not a COM task".into(),
                    }),
                })
            }
            ConfigChange::SetFrame {
                task,
                position,
                rpy,
                duration,
            } => {
                let duration = check_duration(*duration)?;
                finite(position, "the frame target")?;
                if let Some(a) = rpy {
                    finite(a, "the frame orientation")?;
                }
                let ti = self.task_index(task)?;
                self.transaction(|c| match &mut c.tasks[ti].spec {
                    TaskSpec::Frame {
                        position: p,
                        rot_from,
                        rot_delta,
                        rot_ramp,
                        ..
                    } => {
                        *p = p.retarget(t, *position, duration);
                        if let Some(a) = rpy {
                            let s = rot_ramp.sample(t).x;
                            let now = *rot_from
                                * nalgebra::Rotation3::from_scaled_axis(*rot_delta * s).matrix();
                            let goal = pfc_dynamics::spatial::rpy_to_matrix(*a);
                            *rot_from = now;
                            *rot_delta =
                                nalgebra::Rotation3::from_matrix_unchecked(now.transpose() * goal)
                                    .scaled_axis();
                            *rot_ramp = MinJerk::new(0.0, 1.0, t, duration);
                        }
                        Ok(())
                    }
                    _ => Err(ControlError::Invalid {
                        what: format!("task '{}'", c.tasks[ti].name),
                        why: "not a frame task".into(),
                    }),
                })
            }
            ConfigChange::SetPosture {
                task,
                target,
                duration,
            } => {
                let duration = check_duration(*duration)?;
                let ti = self.task_index(task)?;
                let n = self.model.nv - 6;
                if target.len() != n {
                    return Err(ControlError::WrongDimension {
                        what: format!("posture target of '{task}'"),
                        expected: n,
                        got: target.len(),
                    });
                }
                if !target.iter().all(|x| x.is_finite()) {
                    return Err(ControlError::NonFinite("the posture target".into()));
                }
                self.transaction(|c| match &mut c.tasks[ti].spec {
                    TaskSpec::Posture { joints, .. } => {
                        for (r, x) in joints.iter_mut().zip(target) {
                            *r = r.retarget(t, *x, duration);
                        }
                        Ok(())
                    }
                    _ => Err(ControlError::Invalid {
                        what: format!("task '{}'", c.tasks[ti].name),
                        why: "not a posture task".into(),
                    }),
                })
            }
            ConfigChange::SetGains {
                task,
                kp,
                kd,
                duration,
            } => {
                let duration = check_duration(*duration)?;
                let ti = self.task_index(task)?;
                let (kp, kd) = check_gains(task, *kp, *kd, self.settings.max_kp)?;
                self.transaction(|c| {
                    let task = &mut c.tasks[ti];
                    task.kp = task.kp.retarget(t, kp, duration);
                    task.kd = task.kd.retarget(t, kd, duration);
                    Ok(())
                })
            }
            ConfigChange::AddContact {
                contact,
                duration,
                release_task,
                immediate,
            } => self.add_contact(
                contact,
                check_duration(*duration)?,
                release_task.clone(),
                *immediate,
                t,
            ),
            ConfigChange::RemoveContact { contact, duration } => {
                let duration = check_duration(*duration)?;
                let ci = self.contact_index(contact)?;
                self.transaction(|c| {
                    if c.settings.transitions == TransitionMode::Hard || duration == 0.0 {
                        c.remove_contact_now(ci);
                        return Ok(());
                    }
                    for k in 0..c.contacts[ci].nrows() {
                        let from = c.row_force_now(ci, k, t);
                        c.contacts[ci].rows[k] =
                            RowMode::Force(MinJerk::new(from, 0.0, t, duration));
                    }
                    c.contacts[ci].phase = Phase::Breaking { end: t + duration };
                    Ok(())
                })
            }
            ConfigChange::RemoveTask { task } => {
                let ti = self.task_index(task)?;
                self.transaction(|c| {
                    c.tasks.remove(ti);
                    Ok(())
                })
            }
            ConfigChange::AddTask { task, priority } => {
                if self.tasks.len() >= MAX_TASKS {
                    return Err(ControlError::Capacity {
                        what: "tasks".into(),
                        capacity: MAX_TASKS,
                    });
                }
                if self.tasks.iter().any(|x| x.name == task.name) {
                    return Err(ControlError::DuplicateName(task.name.clone()));
                }
                let at = priority.unwrap_or(self.tasks.len());
                if at > self.tasks.len() {
                    return Err(ControlError::WrongDimension {
                        what: "task priority".into(),
                        expected: self.tasks.len(),
                        got: at,
                    });
                }
                self.check_com_task(&self.settings, task)?;
                let new = Task::from_config(
                    &self.model,
                    &self.data,
                    &self.q,
                    task,
                    self.settings.max_kp,
                )?;
                self.transaction(|c| {
                    c.tasks.insert(at, new);
                    Ok(())
                })
            }
        }
    }

    fn add_contact(
        &mut self,
        cfg: &ContactConfig,
        duration: f64,
        release: Option<String>,
        immediate: bool,
        t: f64,
    ) -> Result<(), ControlError> {
        if self.contacts.len() + self.pending.len() >= MAX_CONTACTS {
            return Err(ControlError::Capacity {
                what: "contacts".into(),
                capacity: MAX_CONTACTS,
            });
        }
        if self.contacts.iter().any(|c| c.name == cfg.name)
            || self.pending.iter().any(|p| p.contact.name == cfg.name)
        {
            return Err(ControlError::DuplicateName(cfg.name.clone()));
        }
        if let Some(r) = &release {
            self.task_index(r)?;
        }
        self.check_force_targets(cfg)?;
        let contact = Contact::from_config(&self.model, cfg)?;
        let mut targets = [None; 6];
        for fr in &cfg.force_control {
            targets[fr.row] = Some(fr.target);
        }
        let pending = Pending {
            contact,
            measured: None,
            targets,
            duration,
            release_task: release,
            immediate,
        };
        self.transaction(|c| {
            c.pending.push(pending);
            // An immediate contact (or any contact in hard-switch mode) is made at once.
            if immediate || c.settings.transitions == TransitionMode::Hard {
                let idx = c.pending.len() - 1;
                c.make_contact(idx, t);
            }
            Ok(())
        })
    }

    /// Runs `f` on the controller and keeps the result only if the new configuration can
    /// hold the floating base at the current state; otherwise restores the previous one.
    fn transaction(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<(), ControlError>,
    ) -> Result<(), ControlError> {
        let saved = (
            self.settings.clone(),
            self.contacts.clone(),
            self.pending.clone(),
            self.tasks.clone(),
            self.tau_limit.clone(),
        );
        let result = f(self).and_then(|()| self.check_support());
        if result.is_err() {
            (
                self.settings,
                self.contacts,
                self.pending,
                self.tasks,
                self.tau_limit,
            ) = saved;
            let tol = self.tolerance();
            self.hierarchy.set_tolerance(tol);
            self.torque.set_tolerance(tol);
            // The clones are only as large as their contents: give back the room a step may
            // use (a contact made, a pose-holding task added), so that it never allocates.
            self.contacts
                .reserve(MAX_CONTACTS.saturating_sub(self.contacts.len()));
            self.pending
                .reserve(MAX_CONTACTS.saturating_sub(self.pending.len()));
            self.tasks
                .reserve(MAX_TASKS.saturating_sub(self.tasks.len()));
        }
        result
    }

    /// Whether the supporting rows can hold the base at the current state.
    fn check_support(&mut self) -> Result<(), ControlError> {
        if self.settings.mode == ControlMode::Righetti {
            // Every row supports.
            let ks = self.fill_constraints();
            let rank = self.torque.base_rank(&self.j_c.rows(0, ks))?;
            return if rank < 6 {
                Err(ControlError::CannotHoldBase { rank })
            } else {
                Ok(())
            };
        }
        self.fill_constraints();
        let mut r = 0;
        for ci in 0..self.contacts.len() {
            for k in 0..self.contacts[ci].nrows() {
                let row = self.row_base(ci) + k;
                if self.contacts[ci].rows[k] == RowMode::Supporting {
                    for c in 0..self.model.nv {
                        self.j_s[(r, c)] = self.j_c[(row, c)];
                    }
                    r += 1;
                }
            }
        }
        let rank = self.torque.base_rank(&self.j_s.rows(0, r))?;
        if rank < 6 {
            return Err(ControlError::CannotHoldBase { rank });
        }
        Ok(())
    }

    fn row_base(&self, ci: usize) -> usize {
        self.contacts[..ci].iter().map(|c| c.nrows()).sum()
    }

    fn check_force(&self, what: &str, x: f64) -> Result<(), ControlError> {
        if !x.is_finite() {
            return Err(ControlError::NonFinite(what.to_string()));
        }
        if x.abs() > self.settings.max_force {
            return Err(ControlError::AboveLimit {
                what: format!("{what} (N)"),
                value: x,
                limit: self.settings.max_force,
                setting: "max_force",
            });
        }
        Ok(())
    }

    /// Checks a COM target on `axes` against `settings`: within `max_com_step` of the COM now
    /// and inside `com_bounds`.
    fn check_com_target(
        &self,
        settings: &ControllerSettings,
        axes: &[bool; 3],
        target: &[f64; 3],
    ) -> Result<(), ControlError> {
        finite(target, "the COM target")?;
        let com = self.data.com;
        let step = (0..3)
            .filter(|&k| axes[k])
            .map(|k| (target[k] - com[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if step > settings.max_com_step {
            return Err(ControlError::AboveLimit {
                what: "COM target distance from the COM (m)".into(),
                value: step,
                limit: settings.max_com_step,
                setting: "max_com_step",
            });
        }
        if let Some(b) = &settings.com_bounds {
            for k in (0..3).filter(|&k| axes[k]) {
                let axis = ["x", "y", "z"][k];
                if target[k] < b.min[k] {
                    return Err(ControlError::AboveLimit {
                        what: format!("COM target {axis} (m), below the box's min"),
                        value: target[k],
                        limit: b.min[k],
                        setting: "com_bounds",
                    });
                }
                if target[k] > b.max[k] {
                    return Err(ControlError::AboveLimit {
                        what: format!("COM target {axis} (m), above the box's max"),
                        value: target[k],
                        limit: b.max[k],
                        setting: "com_bounds",
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks the explicit target of a COM task (none: the COM where it is).
    fn check_com_task(
        &self,
        settings: &ControllerSettings,
        t: &TaskConfig,
    ) -> Result<(), ControlError> {
        if let TaskKind::Com {
            axes,
            target: Some(target),
        } = &t.kind
        {
            let mut on = [false; 3];
            for (k, a) in ['x', 'y', 'z'].iter().enumerate() {
                on[k] = axes.contains(*a);
            }
            self.check_com_target(settings, &on, target)?;
        }
        Ok(())
    }

    fn check_force_targets(&self, c: &ContactConfig) -> Result<(), ControlError> {
        for fr in &c.force_control {
            self.check_force(
                &format!("force target of '{}' row {}", c.name, fr.row),
                fr.target,
            )?;
        }
        Ok(())
    }

    fn find_row(&self, contact: &str, row: usize) -> Result<(usize, usize), ControlError> {
        let ci = self.contact_index(contact)?;
        let n = self.contacts[ci].nrows();
        if row >= n {
            return Err(ControlError::WrongDimension {
                what: format!("row index of contact '{contact}'"),
                expected: n,
                got: row,
            });
        }
        Ok((ci, row))
    }

    fn contact_index(&self, name: &str) -> Result<usize, ControlError> {
        self.contacts
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| ControlError::UnknownContact(name.to_string()))
    }

    fn task_index(&self, name: &str) -> Result<usize, ControlError> {
        self.tasks
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| ControlError::UnknownTask(name.to_string()))
    }

    /// The force on row `k` of contact `ci` now: measured if a wrench came with the last
    /// state, else the target (force-controlled) or the last predicted support force.
    fn row_force_now(&self, ci: usize, k: usize, t: f64) -> f64 {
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
    /// unless transitions are hard.
    fn handover(&self, ci: usize, k: usize, t: f64) -> RowMode {
        let duration = self.settings.handover_time;
        match self.contacts[ci].rows[k] {
            RowMode::Force(r)
                if self.settings.transitions == TransitionMode::Smooth && duration > 0.0 =>
            {
                RowMode::Handover {
                    force: r.sample(t).x,
                    t0: t,
                    duration,
                }
            }
            _ => RowMode::Supporting,
        }
    }

    /// Removes contact `ci` at once and holds its frame's pose with a task.
    fn remove_contact_now(&mut self, ci: usize) {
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
    fn make_contact(&mut self, idx: usize, t: f64) {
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
                (Some(x), false) => {
                    contact.rows[k] = RowMode::Force(MinJerk::new(from, x, t, p.duration))
                }
                (Some(x), true) => contact.rows[k] = RowMode::Force(MinJerk::hold(x)),
                (None, false) => {
                    support[k] = true;
                    contact.rows[k] = RowMode::Force(MinJerk::new(from, 0.0, t, p.duration));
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

    // ----------------------------------------------------------------------------------------
    // The control step.

    /// One control step at time `t` for the state `(q, v)` with the measured contact wrenches
    /// (by contact name; missing ones are taken as unknown).
    ///
    /// Advances the transitions (contacts made when touching, broken contacts removed once
    /// their force reached zero), runs the hierarchy from `J_c` down to the last task, and
    /// computes `τ* = (N_sᵀSᵀ)⁺ N_sᵀ (RNEA(q, v, q̈₁) − J_fᵀ f_f*)`. Allocates nothing.
    pub fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&ControlOutput, ControlError> {
        if !t.is_finite() {
            return Err(ControlError::NonFinite("the time".into()));
        }
        self.check_state(q, v)?;
        for w in wrenches {
            if !w.force.iter().chain(w.moment.iter()).all(|x| x.is_finite()) {
                return Err(ControlError::NonFinite(format!(
                    "the measured wrench of '{}'",
                    w.name
                )));
            }
        }
        self.q.copy_from(q);
        self.v.copy_from(v);
        self.time = t;
        self.update_kinematics();
        for ci in 0..self.contacts.len() {
            let name = &self.contacts[ci].name;
            self.measured[ci] = wrenches
                .iter()
                .find(|w| &w.name == name)
                .map(ContactWrench::as_array);
        }
        for p in &mut self.pending {
            p.measured = wrenches
                .iter()
                .find(|w| w.name == p.contact.name)
                .map(ContactWrench::as_array);
        }
        self.advance_transitions(t);

        // The hierarchy: constraints first, then the tasks in priority order.
        let kc = self.fill_constraints();
        self.hierarchy.reset(&mut self.out.qdd);
        let num = |e: pfc_dynamics::linalg::LinalgError| ControlError::Numerical(e.to_string());
        self.hierarchy
            .push(&self.j_c.rows(0, kc), &self.c_rhs, &mut self.out.qdd)
            .map_err(num)?;
        self.out.task_errors.clear();
        self.out.task_ranks.clear();
        for ti in 0..self.tasks.len() {
            let dim = self.tasks[ti].dim(&self.model);
            let err = self.tasks[ti].fill(
                t,
                &self.model,
                &self.data,
                &self.q,
                &self.v,
                &mut self.jac,
                &mut self.j_task,
                &mut self.t_rhs,
            );
            let identity = matches!(
                self.tasks[ti].spec,
                TaskSpec::Posture {
                    joints_only: false,
                    ..
                }
            );
            let report = if identity {
                self.hierarchy.push_identity(&self.t_rhs, &mut self.out.qdd)
            } else {
                self.hierarchy
                    .push(&self.j_task.rows(0, dim), &self.t_rhs, &mut self.out.qdd)
                    .map_err(num)?
            };
            self.out.task_errors.push(err);
            self.out.task_ranks.push(report.rank);
        }

        // b = M q̈₁ + h − J_fᵀ f_f* by one RNEA call.
        let tau_full = rnea(&self.model, &mut self.data, &self.q, &self.v, &self.out.qdd);
        self.b_rnea.copy_from(tau_full);
        // Rows handed over from force control to support blend the two torques: both give
        // q̈₁ under rigid contacts, so the blend only moves the force smoothly between them.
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
        let ks = self.solve_layout(t, false)?;
        self.out.certificate.base_rank = self.torque.last_base_rank();
        self.out.certificate.qp = self.torque.qp_info();
        if blend < 1.0 {
            let ks_old = self.solve_layout(t, true)?;
            self.out.tau.scale_mut(blend);
            self.out.tau.axpy(1.0 - blend, &self.tau_old, 1.0);
            // Predicted forces of the handed-over rows: the same blend.
            let (mut a, mut b) = (0, 0);
            for info in self.out.rows.iter_mut() {
                let c = &self.contacts[info.contact];
                let handover = matches!(c.rows[info.row], RowMode::Handover { .. });
                if info.supporting {
                    let old = if handover {
                        c.rows[info.row].held_force()
                    } else {
                        self.f_s_old[b]
                    };
                    info.force = blend * self.out.f_s[a] + (1.0 - blend) * old;
                    a += 1;
                    if !handover {
                        b += 1;
                    }
                }
            }
            debug_assert_eq!((a, b), (ks, ks_old));
        }
        // Safety: clip to the limits, never return a non-finite torque.
        self.out.clipped = 0;
        self.out.clipped_joints.clear();
        for (k, tau) in self.out.tau.iter_mut().enumerate() {
            if !tau.is_finite() {
                return Err(ControlError::Numerical(format!(
                    "non-finite torque on joint {k}"
                )));
            }
            let limit = self.tau_limit[k];
            if tau.abs() > limit {
                *tau = tau.clamp(-limit, limit);
                self.out.clipped += 1;
                self.out.clipped_joints.push(k);
            }
        }
        self.certify(kc);
        Ok(&self.out)
    }

    /// The certificate of the torque in `out` (see `certificate.rs`): residuals of eq. (2),
    /// the predicted force error when they are above round-off, each supporting contact's
    /// margins.
    fn certify(&mut self, kc: usize) {
        let n = self.model.nv - 6;
        // r_d = M q̈₁ + h − J_cᵀ f̂ − Sᵀτ, f̂ the forces each row is taken to carry.
        for (r, info) in self.out.rows.iter().enumerate() {
            self.row_buf[r] = info.force;
        }
        self.residual.copy_from(&self.b_rnea);
        self.residual
            .gemv_tr(-1.0, &self.j_c.rows(0, kc), &self.row_buf.rows(0, kc), 1.0);
        let mut joints = self.residual.rows_mut(6, n);
        joints -= &self.out.tau;
        let r_d = self.residual.norm();
        // r_c = J_c q̈₁ − (−J̇_c q̇ − K_d J_c q̇).
        let mut rc = self.row_buf.rows_mut(0, kc);
        rc.gemv(1.0, &self.j_c.rows(0, kc), &self.out.qdd, 0.0);
        for (r, x) in rc.iter_mut().enumerate() {
            *x -= self.c_rhs[r];
        }
        let r_c = rc.norm();
        let cert = &mut self.out.certificate;
        cert.dynamics_residual = r_d;
        cert.constraint_residual = r_c;
        let scale_d = 1.0 + self.b_rnea.amax();
        let scale_c = 1.0 + self.c_rhs[..kc].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        cert.force_error = if r_d <= 1e-9 * scale_d && r_c <= 1e-9 * scale_c {
            Some(0.0)
        } else {
            let (r_c_buf, df) = self.df.split_at_mut(kc);
            r_c_buf.copy_from_slice(&self.row_buf.as_slice()[..kc]);
            let j = self.j_c.rows(0, kc);
            let ok =
                self.predictor
                    .force_change(&self.model, &self.q, &j, &self.residual, r_c_buf, df);
            // The force-controlled rows' share of δf (df[kc..] holds δf for every row).
            ok.map(|()| {
                self.out
                    .rows
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| !i.supporting)
                    .map(|(r, _)| self.df[kc + r].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
        };
        // Margins of every contact with a supporting row, from the forces of its rows.
        let cert = &mut self.out.certificate;
        cert.contacts.clear();
        for (ci, contact) in self.contacts.iter().enumerate() {
            let mut any = false;
            let (mut f, mut m) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
            for info in self.out.rows.iter().filter(|i| i.contact == ci) {
                any |= info.supporting;
                let d = nalgebra::Vector3::from(info.direction);
                if info.row < 3 {
                    f += d * info.force;
                } else {
                    m += d * info.force;
                }
            }
            if any {
                let frame = contact.point.placement(&self.model, &self.data).rotation;
                cert.contacts.push(ContactCertificate {
                    contact: ci,
                    margins: contact.limits.margins(&frame, &f, &m),
                });
            }
        }
    }

    /// Gathers `J_s`, `J_f` and `f_f*` for one row layout and solves the torques: the current
    /// layout into `out` (rows reported), or with the rows being handed over still
    /// force-controlled (`old`) into the `_old` buffers. Returns the number of supporting rows.
    fn solve_layout(&mut self, t: f64, old: bool) -> Result<usize, ControlError> {
        let righetti = self.settings.mode == ControlMode::Righetti;
        self.b.copy_from(&self.b_rnea);
        if !old {
            self.out.rows.clear();
            self.out.f_f_star.clear();
        }
        let mut ks = 0;
        let mut row = 0;
        let constrained = self.settings.internal_forces.constrained;
        self.support_rows.clear();
        for ci in 0..self.contacts.len() {
            let contact = &self.contacts[ci];
            for k in 0..contact.nrows() {
                let mode = contact.rows[k];
                let force = match (mode, righetti, old) {
                    (_, true, _) => None,
                    (RowMode::Force(target), _, _) => Some(target.sample(t).x),
                    (RowMode::Handover { .. }, _, true) => Some(mode.held_force()),
                    _ => None,
                };
                match force {
                    Some(f) => {
                        for c in 0..self.model.nv {
                            self.b[c] -= f * self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = RowForce::Fixed(f);
                    }
                    None => {
                        for c in 0..self.model.nv {
                            self.j_s[(ks, c)] = self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = RowForce::Support(ks);
                        ks += 1;
                    }
                }
                if !old {
                    let held = match mode {
                        RowMode::Force(target) => target.done(t) && contact.phase == Phase::Active,
                        _ => false,
                    };
                    if let Some(f) = force {
                        self.out.f_f_star.push(f);
                    }
                    self.out.rows.push(RowInfo {
                        contact: ci,
                        row: k,
                        supporting: force.is_none(),
                        direction: contact.direction(k).into(),
                        force: force.unwrap_or(0.0),
                        measured: self.measured[ci].map(|w| contact.row_of_wrench(k, &w)),
                        held: held && !righetti,
                    });
                }
                row += 1;
            }
            if constrained {
                let frame = contact.point.placement(&self.model, &self.data).rotation;
                crate::support::push_rows(
                    contact,
                    &frame,
                    &self.row_forces[ci],
                    &mut self.support_rows,
                );
            }
        }
        let tau_max: &[f64] = if self.settings.internal_forces.torque_limits {
            &self.tau_limit
        } else {
            &[]
        };
        let limits = constrained.then_some((&self.support_rows[..], tau_max, usize::from(old)));
        if old {
            self.f_s_old.clear();
            self.f_s_old.resize(ks, 0.0);
            self.torque.solve_constrained(
                &self.j_s.rows(0, ks),
                &self.b,
                limits,
                &mut self.tau_old,
                &mut self.f_s_old,
            )?;
        } else {
            self.out.f_s.clear();
            self.out.f_s.resize(ks, 0.0);
            self.torque.solve_constrained(
                &self.j_s.rows(0, ks),
                &self.b,
                limits,
                &mut self.out.tau,
                &mut self.out.f_s,
            )?;
            for (info, f) in self
                .out
                .rows
                .iter_mut()
                .filter(|r| r.supporting)
                .zip(&self.out.f_s)
            {
                info.force = *f;
            }
        }
        Ok(ks)
    }

    /// Makes the pending contacts that touch, ends finished ramps, removes broken contacts.
    fn advance_transitions(&mut self, t: f64) {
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
                        if support[k] {
                            c.rows[k] = match c.rows[k] {
                                RowMode::Force(r) if handover > 0.0 => RowMode::Handover {
                                    force: r.sample(t).x,
                                    t0: t,
                                    duration: handover,
                                },
                                _ => RowMode::Supporting,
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

    /// Fills `j_c` and `c_rhs` (`−J̇_c q̇ − K_d J_c q̇`) for every contact row; returns the
    /// number of rows.
    fn fill_constraints(&mut self) -> usize {
        let mut r0 = 0;
        let kd = self.settings.constraint_damping;
        for ci in 0..self.contacts.len() {
            let contact = &self.contacts[ci];
            contact
                .point
                .jacobian(&self.model, &self.data, &mut self.jac);
            contact.fill_jacobian(&self.jac, &mut self.j_c, r0);
            contact.fill_drift(&self.model, &self.data, &mut self.c_rhs, r0);
            for k in 0..contact.nrows() {
                let jv = self.j_c.row(r0 + k).tr_dot(&self.v);
                self.c_rhs[r0 + k] = -self.c_rhs[r0 + k] - kd * jv;
            }
            r0 += contact.nrows();
        }
        r0
    }
}

/// Checks settings on their own: positive tolerances and limits, `max_torque` with one
/// positive value per joint (`n` of them) or one for all, `com_bounds` finite with
/// `min ≤ max`.
pub fn check_settings(s: &ControllerSettings, n: usize) -> Result<(), ControlError> {
    let positive = [
        ("pinv_rtol", s.pinv_rtol),
        ("contact_threshold", s.contact_threshold),
        ("max_force", s.max_force),
        ("max_kp", s.max_kp),
        ("max_com_step", s.max_com_step),
        ("hold_kp", s.hold_kp),
    ];
    for (what, x) in positive {
        if !x.is_finite() {
            return Err(ControlError::NonFinite(format!("setting '{what}'")));
        }
        if x <= 0.0 {
            return Err(ControlError::InvalidValue {
                what: what.into(),
                value: x,
                why: "must be positive".into(),
            });
        }
    }
    for (what, x) in [
        ("constraint_damping", s.constraint_damping),
        ("handover_time", s.handover_time),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(ControlError::InvalidValue {
                what: what.into(),
                value: x,
                why: "must be finite and not negative".into(),
            });
        }
    }
    match &s.max_torque {
        None => {}
        Some(TorqueLimit::All(m)) => check_torque_bound("max_torque", *m)?,
        Some(TorqueLimit::PerJoint(v)) => {
            if v.len() != n {
                return Err(ControlError::WrongDimension {
                    what: "settings.max_torque (one bound per joint, in joint order)".into(),
                    expected: n,
                    got: v.len(),
                });
            }
            for (k, m) in v.iter().enumerate() {
                check_torque_bound(&format!("max_torque[{k}]"), *m)?;
            }
        }
    }
    if let Some(b) = &s.com_bounds {
        for k in 0..3 {
            if !(b.min[k].is_finite() && b.max[k].is_finite()) {
                return Err(ControlError::NonFinite("setting 'com_bounds'".into()));
            }
            if b.min[k] > b.max[k] {
                return Err(ControlError::InvalidValue {
                    what: format!("com_bounds.min[{k}]"),
                    value: b.min[k],
                    why: format!("must not be above com_bounds.max[{k}] = {}", b.max[k]),
                });
            }
        }
    }
    if s.pinv_rtol >= 1e-2 {
        return Err(ControlError::InvalidValue {
            what: "pinv_rtol".into(),
            value: s.pinv_rtol,
            why: "must be below 1e-2".into(),
        });
    }
    Ok(())
}

fn check_torque_bound(what: &str, m: f64) -> Result<(), ControlError> {
    if !m.is_finite() {
        return Err(ControlError::NonFinite(format!("setting '{what}'")));
    }
    if m <= 0.0 {
        return Err(ControlError::InvalidValue {
            what: what.into(),
            value: m,
            why: "must be positive".into(),
        });
    }
    Ok(())
}

/// Checks that the safety limits of `new` are not looser than those of `ceiling` (the
/// settings a controller was built with), for a robot of `n` joints: `max_force`, `max_kp`,
/// `max_com_step` not above, `max_torque` not above on any joint nor removed,
/// `clip_to_effort_limits` not switched off, `com_bounds` not larger nor removed. Both must
/// have passed [`check_settings`].
pub fn check_limits_within(
    new: &ControllerSettings,
    ceiling: &ControllerSettings,
    n: usize,
) -> Result<(), ControlError> {
    let above = |setting: &'static str, value: f64, limit: f64| {
        if value > limit {
            Err(ControlError::LimitLoosened {
                setting,
                why: format!("{value} is above the starting limit {limit}"),
            })
        } else {
            Ok(())
        }
    };
    above("max_force", new.max_force, ceiling.max_force)?;
    above("max_kp", new.max_kp, ceiling.max_kp)?;
    above("max_com_step", new.max_com_step, ceiling.max_com_step)?;
    if ceiling.clip_to_effort_limits && !new.clip_to_effort_limits {
        return Err(ControlError::LimitLoosened {
            setting: "clip_to_effort_limits",
            why: "false, while the controller started clipping to the URDF's effort limits".into(),
        });
    }
    if let Some(limit) = &ceiling.max_torque {
        let Some(asked) = &new.max_torque else {
            return Err(ControlError::LimitLoosened {
                setting: "max_torque",
                why: "removed, while the controller started with a torque bound".into(),
            });
        };
        for k in 0..n {
            let (a, l) = (asked.joint(k), limit.joint(k));
            if let (Some(a), Some(l)) = (a, l) {
                if a > l {
                    return Err(ControlError::LimitLoosened {
                        setting: "max_torque",
                        why: format!("{a} N·m on joint {k} is above the starting limit {l} N·m"),
                    });
                }
            }
        }
    }
    if let Some(limit) = &ceiling.com_bounds {
        let Some(asked) = &new.com_bounds else {
            return Err(ControlError::LimitLoosened {
                setting: "com_bounds",
                why: "removed, while the controller started with a COM box".into(),
            });
        };
        for k in 0..3 {
            if asked.min[k] < limit.min[k] || asked.max[k] > limit.max[k] {
                return Err(ControlError::LimitLoosened {
                    setting: "com_bounds",
                    why: format!(
                        "[{}, {}] on axis {} is not inside the starting box [{}, {}]",
                        asked.min[k],
                        asked.max[k],
                        ["x", "y", "z"][k],
                        limit.min[k],
                        limit.max[k]
                    ),
                });
            }
        }
    }
    Ok(())
}

fn check_duration(d: f64) -> Result<f64, ControlError> {
    if !d.is_finite() {
        return Err(ControlError::NonFinite("the duration".into()));
    }
    if d < 0.0 {
        return Err(ControlError::InvalidValue {
            what: "duration".into(),
            value: d,
            why: "must not be negative".into(),
        });
    }
    Ok(d)
}

fn finite(x: &[f64; 3], what: &str) -> Result<(), ControlError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite(what.to_string()))
    }
}
