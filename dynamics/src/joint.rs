//! Joint models: a closed set, dispatched by `match`.
//!
//! | joint | `nq` | `nv` | configuration | motion subspace `S` (in the joint frame) |
//! |---|---|---|---|---|
//! | free-flyer | 7 | 6 | `[p (3), quaternion x y z w (4)]` | identity (base twist in the local frame) |
//! | revolute, continuous | 1 | 1 | angle θ (rad) | `[0; u]` |
//! | prismatic | 1 | 1 | displacement (m) | `[u; 0]` |
//!
//! A continuous joint is a revolute joint without limits; **it takes one angle in `q`**, not
//! Pinocchio's `(cos θ, sin θ)` pair. Fixed joints do not exist in a [`crate::Model`]: the
//! URDF loader merges them into their parent body.

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{quaternion_to_matrix, skew, Motion, Se3};

/// What kind of joint this is, as named in a URDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// A 6-DoF floating base.
    FreeFlyer,
    /// A revolute joint with limits.
    Revolute,
    /// A revolute joint without limits (one angle in `q`).
    Continuous,
    /// A prismatic joint.
    Prismatic,
}

/// The motion of a joint, with its unit axis (in the joint frame) for 1-DoF joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointModel {
    /// The floating base.
    FreeFlyer,
    /// Rotation about a unit axis.
    Revolute {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Translation along a unit axis.
    Prismatic {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
}

impl JointModel {
    /// Size of this joint's configuration.
    #[inline]
    pub fn nq(&self) -> usize {
        match self {
            JointModel::FreeFlyer => 7,
            _ => 1,
        }
    }

    /// Size of this joint's velocity.
    #[inline]
    pub fn nv(&self) -> usize {
        match self {
            JointModel::FreeFlyer => 6,
            _ => 1,
        }
    }

    /// The joint transform `M_J(q)` from its configuration slice (`nq` values).
    #[inline]
    pub fn transform(&self, q: &[f64]) -> Se3 {
        match self {
            JointModel::FreeFlyer => Se3::new(
                quaternion_to_matrix([q[3], q[4], q[5], q[6]]),
                Vector3::new(q[0], q[1], q[2]),
            ),
            JointModel::Revolute { axis } => Se3::new(axis_angle(axis, q[0]), Vector3::zeros()),
            JointModel::Prismatic { axis } => Se3::new(Matrix3::identity(), axis * q[0]),
        }
    }

    /// The motion subspace of a 1-DoF joint, `S` (a single motion); `None` for the free-flyer,
    /// whose `S` is the identity.
    #[inline]
    pub fn axis_motion(&self) -> Option<Motion> {
        match self {
            JointModel::FreeFlyer => None,
            JointModel::Revolute { axis } => Some(Motion::new(Vector3::zeros(), *axis)),
            JointModel::Prismatic { axis } => Some(Motion::new(*axis, Vector3::zeros())),
        }
    }

    /// `S·x` for this joint's velocity (or acceleration) slice (`nv` values).
    #[inline]
    pub fn motion(&self, x: &[f64]) -> Motion {
        match self {
            JointModel::FreeFlyer => Motion::new(
                Vector3::new(x[0], x[1], x[2]),
                Vector3::new(x[3], x[4], x[5]),
            ),
            JointModel::Revolute { axis } => Motion::new(Vector3::zeros(), axis * x[0]),
            JointModel::Prismatic { axis } => Motion::new(axis * x[0], Vector3::zeros()),
        }
    }
}

/// Rodrigues' formula: the rotation by `angle` about the unit `axis`,
/// `R = E + sin θ·[u]× + (1 − cos θ)·[u]×²`.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// Position, velocity and effort limits of a 1-DoF joint (infinite when absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest position (rad or m).
    pub lower: f64,
    /// Highest position (rad or m).
    pub upper: f64,
    /// Largest speed magnitude (rad/s or m/s).
    pub velocity: f64,
    /// Largest effort magnitude (N·m or N).
    pub effort: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_is_a_rotation_about_its_axis() {
        let u = Vector3::new(0.6, 0.0, 0.8);
        let r = axis_angle(&u, 0.7);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r * u - u).norm() < 1e-15);
        assert!((r.trace() - (1.0 + 2.0 * 0.7f64.cos())).abs() < 1e-15);
    }
}
