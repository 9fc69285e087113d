//! The task stack: the motion tasks in strict priority, highest first. Level `i` of the
//! hierarchy is task `i`, `Jᵢ q̈ = ẍᵢ* − J̇ᵢ q̇`, solved in the null space `N_p(i)` of the
//! contact constraints `J_c` and of the tasks above it.
//!
//! The changes of tasks are methods here, already checked (`validate.rs`); the hierarchy they
//! feed is filled by the [`Workspace`](super::workspace::Workspace).

use pfc_dynamics::spatial::rpy_to_matrix;
use pfc_dynamics::{Data, Model};
use pfc_proto::config::Axes;

use super::MAX_TASKS;
use crate::contact::Contact;
use crate::error::ControlError;
use crate::task::{Task, TaskSpec};

/// The motion tasks in priority order, highest first.
#[derive(Clone, Debug)]
pub struct TaskStack {
    pub(super) tasks: Vec<Task>,
}

impl TaskStack {
    /// No tasks, with room for [`MAX_TASKS`].
    pub(super) fn new() -> Self {
        Self {
            tasks: Vec::with_capacity(MAX_TASKS),
        }
    }

    /// The tasks, highest priority first.
    pub(super) fn as_slice(&self) -> &[Task] {
        &self.tasks
    }

    /// Gives back the room a step may use (a pose-holding task added), after a restore from a
    /// snapshot, so that a step never allocates.
    pub(super) fn reserve(&mut self) {
        self.tasks
            .reserve(MAX_TASKS.saturating_sub(self.tasks.len()));
    }

    /// Replaces every task (a new stack).
    pub(super) fn replace(&mut self, tasks: Vec<Task>) {
        self.tasks = tasks;
    }

    /// Inserts `task` at priority `at` (0: highest).
    pub(super) fn insert(&mut self, at: usize, task: Task) {
        self.tasks.insert(at, task);
    }

    /// Removes task `ti`.
    pub(super) fn remove(&mut self, ti: usize) {
        self.tasks.remove(ti);
    }

    /// The controlled axes of task `ti` if it is a COM task (else all three).
    pub(super) fn com_axes(&self, ti: usize) -> Axes {
        match &self.tasks[ti].spec {
            TaskSpec::Com { axes, .. } => *axes,
            _ => Axes::XYZ,
        }
    }

    /// COM task `ti` moves to `target` on its axes over `duration` from `t`.
    pub(super) fn set_com(
        &mut self,
        ti: usize,
        target: &[f64; 3],
        t: f64,
        duration: f64,
    ) -> Result<(), ControlError> {
        match &mut self.tasks[ti].spec {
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
            _ => Err(not_a(&self.tasks[ti], "not a COM task")),
        }
    }

    /// Frame task `ti` moves to `position` (and the orientation `rpy`, if given) over
    /// `duration` from `t`.
    pub(super) fn set_frame(
        &mut self,
        ti: usize,
        position: &[f64; 3],
        rpy: Option<&[f64; 3]>,
        t: f64,
        duration: f64,
    ) -> Result<(), ControlError> {
        match &mut self.tasks[ti].spec {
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
            _ => Err(not_a(&self.tasks[ti], "not a frame task")),
        }
    }

    /// Posture task `ti` moves to `target` (one value per joint) over `duration` from `t`.
    pub(super) fn set_posture(
        &mut self,
        ti: usize,
        target: &[f64],
        t: f64,
        duration: f64,
    ) -> Result<(), ControlError> {
        match &mut self.tasks[ti].spec {
            TaskSpec::Posture { joints, .. } => {
                for (r, x) in joints.iter_mut().zip(target) {
                    *r = r.retarget(t, *x, duration);
                }
                Ok(())
            }
            _ => Err(not_a(&self.tasks[ti], "not a posture task")),
        }
    }

    /// The gains of task `ti` move to `(kp, kd)` over `duration` from `t`.
    pub(super) fn set_gains(&mut self, ti: usize, (kp, kd): (f64, f64), t: f64, duration: f64) {
        let task = &mut self.tasks[ti];
        task.kp = task.kp.retarget(t, kp, duration);
        task.kd = task.kd.retarget(t, kd, duration);
    }

    /// Holds the pose of the frame of `contact`, just removed, with a task of the highest
    /// priority (named by the contact's `hold_task_name`), unless the stack is full or has
    /// a task of that name.
    pub(super) fn hold_pose_of(
        &mut self,
        mut contact: Contact,
        model: &Model,
        data: &Data,
        hold_kp: f64,
    ) {
        let name = std::mem::take(&mut contact.hold_task_name);
        if self.tasks.len() < MAX_TASKS && !self.tasks.iter().any(|t| t.name == name) {
            let orientation = contact.nrows() == 6;
            let hold = Task::hold_pose(name, model, data, contact.point, orientation, hold_kp);
            self.tasks.insert(0, hold);
        }
    }

    /// A contact is made: its pose-holding task `hold` and its approach task `release` go
    /// (compared in place: a step does not allocate).
    pub(super) fn remove_released(&mut self, hold: &str, release: Option<&String>) {
        self.tasks
            .retain(|task| task.name != hold && Some(&task.name) != release);
    }

    /// The reference of the first COM task at `t` (m), if there is one.
    pub(super) fn com_reference(&self, t: f64) -> Option<[f64; 3]> {
        self.tasks.iter().find_map(|task| match &task.spec {
            TaskSpec::Com { reference, .. } => Some(reference.sample(t).map(|s| s.x)),
            _ => None,
        })
    }
}

fn not_a(task: &Task, why: &str) -> ControlError {
    ControlError::Invalid {
        what: format!("task '{}'", task.name),
        why: why.into(),
    }
}
