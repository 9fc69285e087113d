//! The settings part of the controller: the [`ControllerSettings`] in force, the ceiling their
//! safety limits may not exceed (the settings the controller was built with), and the torque
//! bound of each joint that the step's safety clip and the QP's torque rows use.

use pfc_dynamics::linalg::Tolerance;
use pfc_dynamics::Model;
use pfc_proto::config::ControllerSettings;

/// The settings in force, their ceiling and the joint torque bounds they give.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The settings in force.
    pub(super) current: ControllerSettings,
    /// The settings the controller was built with: their safety limits are the loosest a
    /// later stack may ask (never changed after construction).
    pub(super) ceiling: ControllerSettings,
    /// The torque bound of each joint in force (N·m, joint order; infinite when unbounded).
    pub(super) torque_bounds: Vec<f64>,
}

impl Settings {
    /// The settings `initial`, which are also the ceiling; no torque bounds until
    /// [`Settings::replace`].
    pub(super) fn new(initial: &ControllerSettings) -> Self {
        Self {
            current: initial.clone(),
            ceiling: initial.clone(),
            torque_bounds: Vec::new(),
        }
    }

    /// Puts `settings` in force (already checked) and computes the torque bounds of `model`'s
    /// joints: the lower of `max_torque` and, with `clip_to_effort_limits`, the URDF's effort
    /// limit.
    pub(super) fn replace(&mut self, settings: &ControllerSettings, model: &Model) {
        self.current = settings.clone();
        let effort = self.current.clip_to_effort_limits;
        let max_torque = self.current.max_torque.as_ref();
        self.torque_bounds = model.joints[2..]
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
    }

    /// The pseudo-inverse tolerance of the settings in force.
    pub(super) fn tolerance(&self) -> Tolerance {
        Tolerance::new(self.current.pinv_rtol, 1e-12)
    }
}
