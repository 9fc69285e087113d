//! Run-time changes: one handler per kind of [`ConfigChange`]. Each checks the change
//! (`validate.rs`) and hands it to the part it concerns; the transaction around it, the
//! check of the support and the rollback are in `configuration.rs`.

use pfc_proto::config::{
    ConfigChange, ContactConfig, ForceGains, StackConfig, TaskConfig, TransitionMode,
};

use super::configuration::Configuration;
use super::contact_set::Pending;
use super::validate::{
    check_com_target, check_com_task, check_duration, check_force_gains, check_limits_within,
    check_posture_target, check_settings, check_stack_sizes, check_unique, finite,
};
use super::{Controller, MAX_CONTACTS, MAX_TASKS};
use crate::contact::Contact;
use crate::error::ControlError;
use crate::task::{check_gains, Task};

impl Controller {
    /// Checks and makes one change at `t`, without the check of the support nor a rollback.
    pub(super) fn change(&mut self, change: &ConfigChange, t: f64) -> Result<(), ControlError> {
        if !t.is_finite() {
            return Err(ControlError::NonFinite("the time of the change".into()));
        }
        match change {
            ConfigChange::SetStack { stack } => self.replace_stack(stack),
            ConfigChange::SetForce {
                contact,
                row,
                target,
                duration,
            } => self.set_force(contact, *row, *target, *duration, t),
            ConfigChange::SetForceGains { contact, gains } => self.set_force_gains(contact, gains),
            ConfigChange::SupportRow { contact, row } => self.support_row(contact, *row, t),
            ConfigChange::SetCom {
                task,
                target,
                duration,
            } => self.set_com(task.as_deref(), target, *duration, t),
            ConfigChange::SetFrame {
                task,
                position,
                rpy,
                duration,
            } => self.set_frame(task, position, rpy.as_ref(), *duration, t),
            ConfigChange::SetPosture {
                task,
                target,
                duration,
            } => self.set_posture(task, target, *duration, t),
            ConfigChange::SetGains {
                task,
                kp,
                kd,
                duration,
            } => self.set_gains(task, *kp, *kd, *duration, t),
            ConfigChange::AddContact {
                contact,
                duration,
                release_task,
                immediate,
            } => {
                let duration = check_duration(*duration)?;
                self.add_contact(contact, duration, release_task.clone(), *immediate, t)
            }
            ConfigChange::RemoveContact { contact, duration } => {
                self.remove_contact(contact, *duration, t)
            }
            ConfigChange::RemoveTask { task } => {
                let ti = self.config.tasks.index(task)?;
                self.config.tasks.remove(ti);
                Ok(())
            }
            ConfigChange::AddTask { task, priority } => self.add_task(task, *priority),
        }
    }

    /// A whole new stack, checked as a whole.
    pub(super) fn replace_stack(&mut self, stack: &StackConfig) -> Result<(), ControlError> {
        let n = self.model.nv - 6;
        check_settings(&stack.settings, n)?;
        check_limits_within(&stack.settings, &self.config.settings.ceiling, n)?;
        check_stack_sizes(stack)?;
        let mut contacts = Vec::with_capacity(MAX_CONTACTS);
        for c in &stack.contacts {
            check_unique(contacts.iter().map(|x: &Contact| x.name.as_str()), &c.name)?;
            self.config
                .settings
                .check_force_targets(c, &stack.settings)?;
            contacts.push(Contact::from_config(&self.model, c)?);
        }
        let mut tasks = Vec::with_capacity(MAX_TASKS);
        for t in &stack.tasks {
            check_unique(tasks.iter().map(|x: &Task| x.name.as_str()), &t.name)?;
            check_com_task(&self.data.com, &stack.settings, t)?;
            tasks.push(Task::from_config(
                &self.model,
                &self.data,
                &self.q,
                t,
                stack.settings.max_kp,
            )?);
        }
        let config = &mut self.config;
        config.settings.replace(&stack.settings, &self.model);
        config.contacts.replace(contacts);
        config.tasks.replace(tasks);
        self.ws.set_tolerance(config.settings.tolerance());
        Ok(())
    }

    fn set_force(
        &mut self,
        contact: &str,
        row: usize,
        target: f64,
        duration: f64,
        t: f64,
    ) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        self.config.settings.check_force("force target", target)?;
        let at = self.config.contacts.find_row(contact, row)?;
        self.config.contacts.check_not_breaking(at.0, "set_force")?;
        let rows = &self.ws.out.rows;
        self.config
            .contacts
            .set_force(at, target, duration, t, rows);
        Ok(())
    }

    fn set_force_gains(&mut self, contact: &str, gains: &ForceGains) -> Result<(), ControlError> {
        let ci = self.config.contacts.index(contact)?;
        let what = format!("contact '{contact}'");
        check_force_gains(&what, gains, &self.config.settings.current)?;
        self.config.contacts.set_gains(ci, *gains);
        Ok(())
    }

    fn support_row(&mut self, contact: &str, row: usize, t: f64) -> Result<(), ControlError> {
        let Configuration {
            settings, contacts, ..
        } = &mut self.config;
        let at = contacts.find_row(contact, row)?;
        contacts.check_not_breaking(at.0, "support_row")?;
        contacts.support_row(at, t, &settings.current);
        Ok(())
    }

    fn set_com(
        &mut self,
        task: Option<&str>,
        target: &[f64; 3],
        duration: f64,
        t: f64,
    ) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        finite(target, "the COM target")?;
        let ti = self.config.tasks.com_index(task)?;
        let axes = self.config.tasks.com_axes(ti);
        check_com_target(&self.data.com, &self.config.settings.current, axes, target)?;
        self.config.tasks.set_com(ti, target, t, duration)
    }

    fn set_frame(
        &mut self,
        task: &str,
        position: &[f64; 3],
        rpy: Option<&[f64; 3]>,
        duration: f64,
        t: f64,
    ) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        finite(position, "the frame target")?;
        if let Some(a) = rpy {
            finite(a, "the frame orientation")?;
        }
        let ti = self.config.tasks.index(task)?;
        self.config.tasks.set_frame(ti, position, rpy, t, duration)
    }

    fn set_posture(
        &mut self,
        task: &str,
        target: &[f64],
        duration: f64,
        t: f64,
    ) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        let ti = self.config.tasks.index(task)?;
        check_posture_target(task, target, self.model.nv - 6)?;
        self.config.tasks.set_posture(ti, target, t, duration)
    }

    fn set_gains(
        &mut self,
        task: &str,
        kp: f64,
        kd: Option<f64>,
        duration: f64,
        t: f64,
    ) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        let ti = self.config.tasks.index(task)?;
        let gains = check_gains(task, kp, kd, self.config.settings.current.max_kp)?;
        self.config.tasks.set_gains(ti, gains, t, duration);
        Ok(())
    }

    fn add_contact(
        &mut self,
        cfg: &ContactConfig,
        duration: f64,
        release: Option<String>,
        immediate: bool,
        t: f64,
    ) -> Result<(), ControlError> {
        self.config.contacts.check_new(&cfg.name)?;
        if let Some(r) = &release {
            self.config.tasks.index(r)?;
        }
        let settings = &self.config.settings;
        settings.check_force_targets(cfg, &settings.current)?;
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
        let Configuration {
            settings,
            contacts,
            tasks,
        } = &mut self.config;
        contacts.add_pending(pending, t, &settings.current, tasks);
        Ok(())
    }

    fn remove_contact(&mut self, contact: &str, duration: f64, t: f64) -> Result<(), ControlError> {
        let duration = check_duration(duration)?;
        let Configuration {
            settings,
            contacts,
            tasks,
        } = &mut self.config;
        let ci = contacts.index(contact)?;
        if settings.current.transitions == TransitionMode::Hard || duration == 0.0 {
            contacts.remove_now(ci, &settings.current, tasks, &self.model, &self.data);
        } else {
            contacts.start_break(ci, duration, t, &self.ws.out.rows);
        }
        Ok(())
    }

    fn add_task(&mut self, task: &TaskConfig, priority: Option<usize>) -> Result<(), ControlError> {
        let at = self.config.tasks.check_new(task, priority)?;
        let settings = &self.config.settings.current;
        check_com_task(&self.data.com, settings, task)?;
        let new = Task::from_config(&self.model, &self.data, &self.q, task, settings.max_kp)?;
        self.config.tasks.insert(at, new);
        Ok(())
    }
}
