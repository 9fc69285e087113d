//! Measured contact wrenches, as a force/torque sensor gives them.

use serde::{Deserialize, Serialize};

/// The wrench the environment applies on the robot at a contact: the sum of the contact's
/// point forces, and their moment about the contact frame's origin, both in world axes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactWrench {
    /// The contact's name (as in the controller's stack).
    pub name: String,
    /// Force on the robot, N (world axes).
    pub force: [f64; 3],
    /// Moment about the contact point, N·m (world axes).
    pub moment: [f64; 3],
}

impl ContactWrench {
    /// `[force; moment]`.
    pub fn as_array(&self) -> [f64; 6] {
        let (f, m) = (self.force, self.moment);
        [f[0], f[1], f[2], m[0], m[1], m[2]]
    }
}
