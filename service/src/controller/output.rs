//! What a control step returns: the torques τ* of eq. (2), the acceleration `q̈₁` of the
//! hierarchy, the layout of the rows of `J_c` (supporting in `J_s` or force-controlled with
//! their `f_f*`), the tasks' errors and the certificate of the torque.

use nalgebra::DVector;

use crate::certificate::TorqueCertificate;

/// The layout of one row of `J_c` in a step's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowInfo {
    /// Index of the contact in [`Controller::contacts`](super::Controller::contacts) at this step.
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
    pub certificate: TorqueCertificate,
}
