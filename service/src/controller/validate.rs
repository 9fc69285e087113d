//! Every check the controller makes: of a state, of settings and safety limits, of targets
//! and names. A state is checked here and nowhere else; the node checks only what is its own
//! (the sequence, the time, the sizes of its buffers, with [`check_sizes`]) and reports the
//! [`ControlError`] of the rest.

use nalgebra::{DVector, Vector3};
use pfc_dynamics::{non_unit_base_quaternion, Model};
use pfc_proto::config::{
    Axes, ContactConfig, ControllerSettings, ForceGains, StackConfig, TaskConfig, TaskKind,
    TorqueLimit,
};

use super::contact_set::ContactSet;
use super::settings::Settings;
use super::task_stack::TaskStack;
use super::{Controller, MAX_CONTACTS, MAX_TASKS};
use crate::contact::Phase;
use crate::error::ControlError;
use crate::task::TaskSpec;

/// Checks the sizes of a state for `model`: `nq` values of `q`, `nv` of `v`.
pub fn check_sizes(model: &Model, q: usize, v: usize) -> Result<(), ControlError> {
    if q != model.nq {
        return Err(ControlError::InvalidState(format!(
            "q: expected {} values, got {q}",
            model.nq
        )));
    }
    if v != model.nv {
        return Err(ControlError::InvalidState(format!(
            "v: expected {} values, got {v}",
            model.nv
        )));
    }
    Ok(())
}

/// Checks a state `(t, q, v)` for `model`: the sizes, every number finite, the base
/// quaternion `q[3..7]` of norm 1 (within [`pfc_dynamics::UNIT_QUATERNION_TOLERANCE`]) when
/// the model has a free flyer. Every failure
/// is a [`ControlError::InvalidState`] saying what is wrong. The measured wrenches are not
/// refused: one that is not finite counts as missing (its rows run feed-forward, and the step
/// reports them in [`ControlOutput::feedback_missing`](super::ControlOutput)).
pub fn check_state(model: &Model, t: f64, q: &[f64], v: &[f64]) -> Result<(), ControlError> {
    if !t.is_finite() {
        return Err(ControlError::InvalidState("t is not finite".into()));
    }
    check_sizes(model, q.len(), v.len())?;
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(ControlError::InvalidState(format!("q[{i}] is not finite")));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ControlError::InvalidState(format!("v[{i}] is not finite")));
    }
    if let Some(norm) = non_unit_base_quaternion(model, q) {
        return Err(ControlError::InvalidState(format!(
            "the base quaternion q[3..7] has norm {norm}, not 1"
        )));
    }
    Ok(())
}

/// Refuses a stack that can never work with this model (unknown frames or tasks, bad
/// settings), by building a controller at the model's neutral configuration. A stack refused
/// only because the base cannot be held at that pose is let through: the real first state
/// decides.
pub fn check_stack(model: &Model, stack: &StackConfig) -> Result<(), ControlError> {
    let mut q = model.neutral();
    if model.has_free_flyer() {
        q[2] = 1.0;
    }
    let v = DVector::zeros(model.nv);
    match Controller::new(model.clone(), stack, &q, &v, 0.0) {
        Ok(_) => Ok(()),
        Err(ControlError::CannotHoldBase { .. }) | Err(ControlError::Numerical(_)) => Ok(()),
        Err(e) => Err(e),
    }
}

impl Settings {
    /// Checks a force `x` (named `what`): finite, within `max_force` of the settings in force.
    pub(super) fn check_force(&self, what: &str, x: f64) -> Result<(), ControlError> {
        if !x.is_finite() {
            return Err(ControlError::NonFinite(what.to_string()));
        }
        if x.abs() > self.current.max_force {
            return Err(ControlError::AboveLimit {
                what: format!("{what} (N)"),
                value: x,
                limit: self.current.max_force,
                setting: "max_force",
            });
        }
        Ok(())
    }

    /// Checks a contact's force targets against the settings in force, and its force gains
    /// against `settings` (those of the stack it comes with).
    pub(super) fn check_force_targets(
        &self,
        c: &ContactConfig,
        settings: &ControllerSettings,
    ) -> Result<(), ControlError> {
        for fr in &c.force_control {
            self.check_force(
                &format!("force target of '{}' row {}", c.name, fr.row),
                fr.target,
            )?;
        }
        if let Some(g) = &c.force_gains {
            check_force_gains(&format!("contact '{}'", c.name), g, settings)?;
        }
        Ok(())
    }
}

/// Checks a COM target on `axes` against `settings`: within `max_com_step` of the COM now
/// (`com`) and inside `com_bounds`.
pub(super) fn check_com_target(
    com: &Vector3<f64>,
    settings: &ControllerSettings,
    axes: Axes,
    target: &[f64; 3],
) -> Result<(), ControlError> {
    finite(target, "the COM target")?;
    let axes = axes.mask();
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

/// Checks the explicit target of a COM task (none: the COM where it is) against `settings`,
/// the COM now being `com`.
pub(super) fn check_com_task(
    com: &Vector3<f64>,
    settings: &ControllerSettings,
    t: &TaskConfig,
) -> Result<(), ControlError> {
    if let TaskKind::Com {
        axes,
        target: Some(target),
    } = &t.kind
    {
        check_com_target(com, settings, *axes, target)?;
    }
    Ok(())
}

impl ContactSet {
    /// The index of the contact `name`.
    pub(super) fn index(&self, name: &str) -> Result<usize, ControlError> {
        self.contacts
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| ControlError::UnknownContact(name.to_string()))
    }

    /// The contact `contact` and its row `row`, as indices.
    pub(super) fn find_row(
        &self,
        contact: &str,
        row: usize,
    ) -> Result<(usize, usize), ControlError> {
        let ci = self.index(contact)?;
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

    /// Refuses a change of a row of contact `ci` while it breaks: its rows ramp to zero and it
    /// is removed at the end of the ramp, so a new force target or a handover would end in a
    /// jump to no contact at all.
    pub(super) fn check_not_breaking(&self, ci: usize, change: &str) -> Result<(), ControlError> {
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

    /// Checks that a contact `name` can be added: room for it (made and pending contacts
    /// together), and no contact of that name.
    pub(super) fn check_new(&self, name: &str) -> Result<(), ControlError> {
        if self.contacts.len() + self.pending.len() >= MAX_CONTACTS {
            return Err(ControlError::Capacity {
                what: "contacts".into(),
                capacity: MAX_CONTACTS,
            });
        }
        if self.contacts.iter().any(|c| c.name == name)
            || self.pending.iter().any(|p| p.contact.name == name)
        {
            return Err(ControlError::DuplicateName(name.to_string()));
        }
        Ok(())
    }
}

impl TaskStack {
    /// The index of the task `name`.
    pub(super) fn index(&self, name: &str) -> Result<usize, ControlError> {
        self.tasks
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| ControlError::UnknownTask(name.to_string()))
    }

    /// The index of the task `name`, or of the first COM task when no name is given.
    pub(super) fn com_index(&self, name: Option<&str>) -> Result<usize, ControlError> {
        match name {
            Some(name) => self.index(name),
            None => self
                .tasks
                .iter()
                .position(|x| matches!(x.spec, TaskSpec::Com { .. }))
                .ok_or_else(|| ControlError::UnknownTask("(a COM task)".into())),
        }
    }

    /// Checks that `task` can be added at `priority` (none: the lowest): room for it, no task
    /// of its name, a priority within the stack. Returns the index it goes to.
    pub(super) fn check_new(
        &self,
        task: &TaskConfig,
        priority: Option<usize>,
    ) -> Result<usize, ControlError> {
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
        Ok(at)
    }
}

/// Checks a posture target of task `task` for `n` joints: one finite value per joint.
pub(super) fn check_posture_target(
    task: &str,
    target: &[f64],
    n: usize,
) -> Result<(), ControlError> {
    if target.len() != n {
        return Err(ControlError::WrongDimension {
            what: format!("posture target of '{task}'"),
            expected: n,
            got: target.len(),
        });
    }
    finite(target, "the posture target")
}

/// Checks the sizes of a stack: at most [`MAX_CONTACTS`] contacts and [`MAX_TASKS`] tasks.
pub(super) fn check_stack_sizes(stack: &StackConfig) -> Result<(), ControlError> {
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
    Ok(())
}

/// Refuses a second contact or task of the same name in a stack (`names` those before it).
pub(super) fn check_unique<'a>(
    mut names: impl Iterator<Item = &'a str>,
    name: &str,
) -> Result<(), ControlError> {
    if names.any(|x| x == name) {
        return Err(ControlError::DuplicateName(name.to_string()));
    }
    Ok(())
}

/// Checks force-feedback gains: finite, not negative, `kp` within `max_force_kp` and `ki`
/// within `max_force_ki` (beyond them the loop through the measured force oscillates).
pub fn check_force_gains(
    what: &str,
    gains: &ForceGains,
    settings: &ControllerSettings,
) -> Result<(), ControlError> {
    check_gain(
        format!("force kp of {what}"),
        gains.kp,
        settings.max_force_kp,
        "max_force_kp",
    )?;
    check_gain(
        format!("force ki of {what}"),
        gains.ki,
        settings.max_force_ki,
        "max_force_ki",
    )
}

/// Checks one gain `what`: finite, not negative, at most `limit` (the value of
/// `settings.<setting>`).
pub fn check_gain(
    what: String,
    value: f64,
    limit: f64,
    setting: &'static str,
) -> Result<(), ControlError> {
    if !value.is_finite() {
        return Err(ControlError::NonFinite(what));
    }
    if value < 0.0 {
        return Err(ControlError::InvalidValue {
            what,
            value,
            why: "gains must not be negative".into(),
        });
    }
    if value > limit {
        return Err(ControlError::AboveLimit {
            what,
            value,
            limit,
            setting,
        });
    }
    Ok(())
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
        ("max_force_correction", s.max_force_correction),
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
        ("max_force_kp", s.max_force_kp),
        ("max_force_ki", s.max_force_ki),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(ControlError::InvalidValue {
                what: what.into(),
                value: x,
                why: "must be finite and not negative".into(),
            });
        }
    }
    let defaults = ForceGains {
        kp: s.force_kp,
        ki: s.force_ki,
    };
    check_force_gains("the settings (force_kp, force_ki)", &defaults, s)?;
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
/// `max_com_step`, `max_force_kp`, `max_force_ki`, `max_force_correction` not above, `max_torque` not above on any joint nor removed,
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
    above("max_force_kp", new.max_force_kp, ceiling.max_force_kp)?;
    above("max_force_ki", new.max_force_ki, ceiling.max_force_ki)?;
    above(
        "max_force_correction",
        new.max_force_correction,
        ceiling.max_force_correction,
    )?;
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

pub(super) fn check_duration(d: f64) -> Result<f64, ControlError> {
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

/// Checks that every number of `what` is finite: [`ControlError::NonFinite`] naming it.
pub(crate) fn finite(x: &[f64], what: &str) -> Result<(), ControlError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite(what.to_string()))
    }
}
