//! Run-time changes: a whole stack, or one [`ConfigChange`] at a time, each applied as a
//! transaction that is rolled back when the new configuration cannot hold the base.

use pfc_dynamics::spatial::rpy_to_matrix;
use pfc_proto::config::{
    Axes, ConfigChange, ContactConfig, ControlMode, StackConfig, TransitionMode,
};

use super::validate::{
    check_duration, check_force_gains, check_limits_within, check_settings, finite,
};
use super::{Controller, Pending, MAX_CONTACTS, MAX_TASKS};
use crate::contact::{Contact, Phase, RowMode};
use crate::error::ControlError;
use crate::task::{check_gains, Task, TaskSpec};
use crate::trajectory::MinJerk;

impl Controller {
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
            self.check_force_targets(c, &stack.settings)?;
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
                self.check_not_breaking(ci, "set_force")?;
                self.transaction(|c| {
                    // A force-controlled row continues its reference (value, rate and its
                    // derivative: no jump in f_f*); any other starts from the force it has now.
                    // Its feedback carries on; a row that starts to be force-controlled
                    // starts its feedback afresh.
                    let from = c.row_force_now(ci, k, t);
                    let contact = &mut c.contacts[ci];
                    match contact.rows[k] {
                        RowMode::Force(r) => {
                            contact.rows[k] = RowMode::Force(r.retarget(t, *target, duration))
                        }
                        _ => contact.start_force(k, MinJerk::new(from, *target, t, duration)),
                    }
                    // While the contact is made, a row asked for a force stays force-controlled
                    // when the making ends (it is not handed over to the supports).
                    if let Phase::Making { support, .. } = &mut contact.phase {
                        support[k] = false;
                    }
                    Ok(())
                })
            }
            ConfigChange::SetForceGains { contact, gains } => {
                let ci = self.contact_index(contact)?;
                check_force_gains(&format!("contact '{contact}'"), gains, &self.settings)?;
                self.transaction(|c| {
                    c.contacts[ci].gains = Some(*gains);
                    Ok(())
                })
            }
            ConfigChange::SupportRow { contact, row } => {
                let (ci, k) = self.find_row(contact, *row)?;
                self.check_not_breaking(ci, "support_row")?;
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
                    _ => Axes::XYZ,
                };
                self.check_com_target(&self.settings, axes, target)?;
                self.transaction(|c| match &mut c.tasks[ti].spec {
                    TaskSpec::Com { axes, reference } => {
                        let on = axes.mask();
                        let mut goal = reference.target();
                        for k in 0..3 {
                            if on[k] {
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
                        orientation,
                        ..
                    } => {
                        *p = p.retarget(t, *position, duration);
                        if let Some(a) = rpy {
                            *orientation = orientation.retarget(t, rpy_to_matrix(*a), duration);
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
                finite(target, "the posture target")?;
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
                        let ramp = MinJerk::new(c.row_force_now(ci, k, t), 0.0, t, duration);
                        // A force-controlled row keeps its feedback (the bias it learnt).
                        let contact = &mut c.contacts[ci];
                        match contact.rows[k] {
                            RowMode::Force(_) => contact.rows[k] = RowMode::Force(ramp),
                            _ => contact.start_force(k, ramp),
                        }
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

    /// Refuses a change of a row of contact `ci` while it breaks: its rows ramp to zero and it
    /// is removed at the end of the ramp, so a new force target or a handover would end in a
    /// jump to no contact at all.
    fn check_not_breaking(&self, ci: usize, change: &str) -> Result<(), ControlError> {
        match self.contacts[ci].phase {
            Phase::Breaking { end } => Err(ControlError::Invalid {
                what: format!("{change} on contact '{}'", self.contacts[ci].name),
                why: format!(
                    "the contact is breaking (removed at t = {end:.3} s): a change of its rows \
                     would end in a jump when it is removed; add the contact again to control it"
                ),
            }),
            _ => Ok(()),
        }
    }

    pub(super) fn add_contact(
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
        self.check_force_targets(cfg, &self.settings)?;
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
            // An immediate contact is made at once; any other when it touches (in hard-switch
            // mode too, where it then switches in one step).
            if immediate {
                let idx = c.pending.len() - 1;
                c.make_contact(idx, t);
            }
            Ok(())
        })
    }

    /// Runs `f` on the controller and keeps the result only if the new configuration can
    /// hold the floating base at the current state; otherwise restores the previous one.
    pub(super) fn transaction(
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
    pub(super) fn check_support(&mut self) -> Result<(), ControlError> {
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

    pub(super) fn row_base(&self, ci: usize) -> usize {
        self.contacts[..ci].iter().map(|c| c.nrows()).sum()
    }
}
