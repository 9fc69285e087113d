//! The seam between the runner and a controller: [`ControlLink`], what a step gives back
//! ([`StepReport`]), why it gave nothing ([`LinkError`]), and the in-process link
//! ([`InProcess`]).

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_service::Controller;
use serde::Serialize;

use super::summary::LinkSummary;
use crate::error::SimError;
use crate::scenario::Scenario;
use crate::simulator::Simulator;

/// Why a [`ControlLink`] gave no torque for a step, or did not apply a change. Each kind is
/// counted apart in the [`Summary`](super::Summary).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinkError {
    /// No answer came in time (a torque, a configuration reply).
    #[error("timeout: {0}")]
    Timeout(String),
    /// The service answered the state with a hold (it could not control it), with its reason.
    #[error("hold: {0}")]
    Hold(String),
    /// The controller refused the change or failed the step (in process: its
    /// `ControlError`; over the network: the service's reason).
    #[error("controller: {0}")]
    Control(String),
    /// The link to the controller is broken (a publication or a request failed, a reply
    /// could not be decoded).
    #[error("disconnected: {0}")]
    Disconnected(String),
}

/// One row of `J_c` as the runner sees it after a control step.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RowReport {
    /// The contact's name.
    pub contact: String,
    /// Row within the contact.
    pub row: usize,
    /// Supporting (else force-controlled).
    pub supporting: bool,
    /// The row's direction, world axes (the unit vector of a force row, the axis of a
    /// moment row).
    pub direction: [f64; 3],
    /// `f_f*` (during a ramp, the ramp's reference), or the predicted supporting force.
    pub force: f64,
    /// The measured force along the row.
    pub measured: Option<f64>,
    /// A force-controlled row holding its target after its ramp.
    pub held: bool,
}

/// What a control step gives the runner.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Joint torques (n), N·m.
    pub tau: Vec<f64>,
    /// The rows of `J_c`.
    pub rows: Vec<RowReport>,
    /// The COM as the controller sees it, m.
    pub com: [f64; 3],
    /// The COM task's position error (its axes), m.
    pub com_error: Option<f64>,
    /// Joints whose torque the controller clipped to its safety limits in this step (then
    /// τ is not eq. (2)'s).
    pub clipped: u32,
}

/// A controller the runner closes the loop with: the in-process [`InProcess`], or a service
/// reached over the network.
pub trait ControlLink {
    /// Applies a configuration change at time `t`; an error says why it was refused.
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError>;
    /// One control step for the state `(q, v)` and the measured wrenches.
    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError>;

    /// Called after each control step `k` of `n`, with the torque about to be applied over
    /// the next period (before the sim advances): a networked link publishes its trace here.
    fn observe(&mut self, _sim: &Simulator, _k: usize, _n: usize, _t: f64, _tau: &[f64]) {}

    /// What the link reports of the run, if it is networked.
    fn summary(&self) -> Option<LinkSummary> {
        None
    }
}

/// The controller in the same process.
pub struct InProcess {
    ctrl: Controller,
    com_task: Option<String>,
    report: StepReport,
}

impl InProcess {
    /// The scenario's controller at the state `(q, v)`.
    pub fn new(
        scenario: &Scenario,
        model: &pfc_dynamics::Model,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Result<Self, SimError> {
        let ctrl = Controller::new(model.clone(), &scenario.stack, q, v, 0.0)?;
        Ok(Self {
            ctrl,
            com_task: scenario.com_task().map(str::to_owned),
            report: StepReport {
                tau: vec![0.0; model.nv - 6],
                ..StepReport::default()
            },
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }
}

impl ControlLink for InProcess {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        self.ctrl
            .apply(change, t)
            .map_err(|e| LinkError::Control(e.to_string()))
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        self.ctrl
            .step(t, q, v, wrenches)
            .map_err(|e| LinkError::Control(e.to_string()))?;
        let (ctrl, r) = (&self.ctrl, &mut self.report);
        let out = ctrl.output();
        r.tau.copy_from_slice(out.tau.as_slice());
        r.clipped = u32::try_from(out.clipped).unwrap_or(u32::MAX);
        r.rows.resize_with(out.rows.len(), RowReport::default);
        for (dst, src) in r.rows.iter_mut().zip(&out.rows) {
            let name = &ctrl.contacts()[src.contact].name;
            if &dst.contact != name {
                dst.contact.clone_from(name);
            }
            dst.row = src.row;
            dst.supporting = src.supporting;
            dst.direction = src.direction;
            dst.force = src.force;
            dst.measured = src.measured;
            dst.held = src.held;
        }
        let com = ctrl.data().com;
        r.com = [com.x, com.y, com.z];
        r.com_error = self
            .com_task
            .as_ref()
            .and_then(|n| ctrl.tasks().iter().position(|t| &t.name == n))
            .map(|i| out.task_errors[i]);
        Ok(&self.report)
    }
}
