//! The seam between the runner and a controller: [`ControlLink`], what a step gives back
//! ([`StepReport`]), why it gave nothing ([`LinkError`], with [`Awaited`] and [`LinkFault`]),
//! and the in-process link ([`InProcess`]).

use std::time::Duration;

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_service::{ControlError, Controller};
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
    /// No answer came in time.
    #[error("timeout: no {what} within {:.1} s", .waited.as_secs_f64())]
    Timeout {
        /// What the link waited for.
        what: Awaited,
        /// How long it waited.
        waited: Duration,
    },
    /// The service answered the state `seq` with a hold (it could not control it).
    #[error("hold: the service held state seq {seq}: {reason}")]
    Hold {
        /// The state's seq.
        seq: u64,
        /// The service's reason.
        reason: String,
    },
    /// The controller in process refused the change or failed the step.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// Over the network: the service refused the change (or ignored the state), with its
    /// reason.
    #[error("controller: {reason}")]
    Refused {
        /// The service's reason, or the link's account of the refusal.
        reason: String,
    },
    /// The link to the controller is broken.
    #[error("disconnected: {source}")]
    Disconnected {
        /// What broke it.
        source: LinkFault,
    },
}

/// What a [`LinkError::Timeout`] waited for.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Awaited {
    /// The torque answering the state `seq`.
    Torque {
        /// The state's seq.
        seq: u64,
    },
    /// The reply to the configuration request `id`, queried on `key`.
    ConfigReply {
        /// The key queried.
        key: String,
        /// The request's id.
        id: u64,
    },
}

impl std::fmt::Display for Awaited {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Awaited::Torque { seq } => write!(f, "torque for state seq {seq}"),
            Awaited::ConfigReply { key, id } => {
                write!(f, "reply to configuration request {id} on {key}")
            }
        }
    }
}

/// What broke a link ([`LinkError::Disconnected`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinkFault {
    /// Zenoh could not publish the state `seq`.
    #[error("publishing state seq {seq}: {message}")]
    Publish {
        /// The state's seq.
        seq: u64,
        /// Zenoh's words.
        message: String,
    },
    /// A query got no usable answer: zenoh could not send it, or its reply did not decode.
    #[cfg(feature = "node")]
    #[error(transparent)]
    Query(#[from] pfc_net::QueryError),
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
        Ok(self.ctrl.apply(change, t)?)
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        self.ctrl.step(t, q, v, wrenches)?;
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

#[cfg(test)]
mod tests {
    use std::error::Error;

    use super::*;

    #[test]
    fn link_errors_say_what_happened() {
        let torque = LinkError::Timeout {
            what: Awaited::Torque { seq: 7 },
            waited: Duration::from_secs(2),
        };
        assert_eq!(
            torque.to_string(),
            "timeout: no torque for state seq 7 within 2.0 s"
        );
        let reply = LinkError::Timeout {
            what: Awaited::ConfigReply {
                key: "pfc/coman23/config".into(),
                id: 3,
            },
            waited: Duration::from_millis(500),
        };
        assert_eq!(
            reply.to_string(),
            "timeout: no reply to configuration request 3 on pfc/coman23/config within 0.5 s"
        );
        let hold = LinkError::Hold {
            seq: 5,
            reason: "invalid state: q[3] is not finite".into(),
        };
        assert_eq!(
            hold.to_string(),
            "hold: the service held state seq 5: invalid state: q[3] is not finite"
        );
        let control = LinkError::from(ControlError::UnknownTask("reach".into()));
        assert_eq!(control.to_string(), "controller: unknown task 'reach'");
        assert!(control
            .source()
            .and_then(|e| e.downcast_ref::<ControlError>())
            .is_some());
        let gone = LinkError::Disconnected {
            source: LinkFault::Publish {
                seq: 9,
                message: "session closed".into(),
            },
        };
        assert_eq!(
            gone.to_string(),
            "disconnected: publishing state seq 9: session closed"
        );
        assert!(matches!(
            gone.source().and_then(|e| e.downcast_ref::<LinkFault>()),
            Some(LinkFault::Publish { seq: 9, .. })
        ));
    }
}
