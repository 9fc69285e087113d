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
//!
//! Inside the algorithms, a revolute or prismatic joint about one of its frame's axes (most
//! joints of a humanoid) skips the arithmetic its zeros make useless: `M_J(q)` touches two
//! columns of a rotation, `S` and `Sᵀ` pick one component (Pinocchio's `JointModelRX/RY/RZ`).

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{quaternion_to_matrix, ArticulatedInertia, Force, Motion, Se3};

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

    /// `placement · M_J(q)`: the joint frame in its parent's frame, from the joint's placement
    /// `λ_m_j` at `q = 0` and its configuration slice (`nq` values).
    ///
    /// The same as `placement.compose(&self.transform(q))`, without the arithmetic that an
    /// axis-aligned joint does not need: a revolute joint about the `k`-th axis changes two
    /// columns of the rotation (`R·Rₖ(θ)`), a prismatic one moves the origin along a column of
    /// `R` (Pinocchio's `JointModelRX/RY/RZ`, `PX/PY/PZ`).
    #[inline]
    pub(crate) fn placed(&self, placement: &Se3, q: &[f64]) -> Se3 {
        let r = &placement.rotation;
        match *self {
            JointModel::FreeFlyer => placement.compose(&self.transform(q)),
            JointModel::Revolute { axis } => {
                let (s, c) = q[0].sin_cos();
                let rotation = match Axis::of(&axis) {
                    Axis::X => {
                        let (c1, c2) = (r.column(1), r.column(2));
                        Matrix3::from_columns(&[
                            r.column(0).into(),
                            c1 * c + c2 * s,
                            c2 * c - c1 * s,
                        ])
                    }
                    Axis::Y => {
                        let (c0, c2) = (r.column(0), r.column(2));
                        Matrix3::from_columns(&[
                            c0 * c - c2 * s,
                            r.column(1).into(),
                            c0 * s + c2 * c,
                        ])
                    }
                    Axis::Z => {
                        let (c0, c1) = (r.column(0), r.column(1));
                        Matrix3::from_columns(&[
                            c0 * c + c1 * s,
                            c1 * c - c0 * s,
                            r.column(2).into(),
                        ])
                    }
                    Axis::Unaligned(u) => r * rodrigues(&u, s, c),
                };
                Se3::new(rotation, placement.translation)
            }
            JointModel::Prismatic { axis } => {
                let along = match Axis::of(&axis) {
                    Axis::X => r.column(0) * q[0],
                    Axis::Y => r.column(1) * q[0],
                    Axis::Z => r.column(2) * q[0],
                    Axis::Unaligned(u) => r * (u * q[0]),
                };
                Se3::new(*r, placement.translation + along)
            }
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

    /// `Sᵀ·f` of a 1-DoF joint (the power of `f` on a unit joint rate): `u·n` for a revolute
    /// joint, `u·f` for a prismatic one, a single component when `u` is a frame axis.
    #[inline]
    pub(crate) fn s_dot(&self, f: &Force) -> f64 {
        let (axis, part) = match self {
            JointModel::FreeFlyer => unreachable!("Sᵀ·f of a free-flyer is a 6-vector"),
            JointModel::Revolute { axis } => (axis, &f.angular),
            JointModel::Prismatic { axis } => (axis, &f.linear),
        };
        match Axis::of(axis) {
            Axis::X => part.x,
            Axis::Y => part.y,
            Axis::Z => part.z,
            Axis::Unaligned(u) => u.dot(part),
        }
    }

    /// `Y·S` of a 1-DoF joint for a spatial inertia `Y = [A, B; Bᵀ, C]` (the `U = IA·S` of the
    /// ABA): for a revolute joint about the `k`-th axis the `k`-th columns of `B` and `C`, for a
    /// prismatic one those of `A` and `Bᵀ`.
    #[inline]
    pub(crate) fn mul_s(&self, y: &ArticulatedInertia) -> Force {
        let k = match self {
            JointModel::FreeFlyer => unreachable!("the free-flyer has six axes"),
            JointModel::Revolute { axis } | JointModel::Prismatic { axis } => {
                match Axis::of(axis) {
                    Axis::X => 0,
                    Axis::Y => 1,
                    Axis::Z => 2,
                    Axis::Unaligned(_) => {
                        return y.mul_motion(&self.axis_motion().expect("1-DoF joint"));
                    }
                }
            }
        };
        match self {
            JointModel::Revolute { .. } => Force::new(y.b.column(k).into(), y.c.column(k).into()),
            _ => Force::new(y.a.column(k).into(), y.b.row(k).transpose()),
        }
    }

    /// `o_m_i · S` of a 1-DoF joint: its unit motion expressed in the world (taken at the world
    /// origin), the joint's column of the world-frame Jacobian. For a revolute joint
    /// `ω = R·u`, `v = t × ω`; for a prismatic one `v = R·u`, `ω = 0`.
    #[inline]
    pub(crate) fn world_axis(&self, o_m_i: &Se3) -> Motion {
        let (axis, revolute) = match self {
            JointModel::FreeFlyer => unreachable!("the free-flyer has six axes"),
            JointModel::Revolute { axis } => (axis, true),
            JointModel::Prismatic { axis } => (axis, false),
        };
        let r = &o_m_i.rotation;
        let dir: Vector3<f64> = match Axis::of(axis) {
            Axis::X => r.column(0).into(),
            Axis::Y => r.column(1).into(),
            Axis::Z => r.column(2).into(),
            Axis::Unaligned(u) => r * u,
        };
        if revolute {
            Motion::new(o_m_i.translation.cross(&dir), dir)
        } else {
            Motion::new(dir, Vector3::zeros())
        }
    }
}

/// The axis of a 1-DoF joint as the algorithms see it: one of the joint frame's own axes, for
/// which `M_J(q)` and `S` need almost no arithmetic, or any other unit vector (Pinocchio's
/// `RevoluteUnaligned`). Decided from the model's axis at each use (three comparisons), so the
/// model stays the only description of the joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Axis {
    /// `u = [1, 0, 0]`.
    X,
    /// `u = [0, 1, 0]`.
    Y,
    /// `u = [0, 0, 1]`.
    Z,
    /// Any other unit axis.
    Unaligned(Vector3<f64>),
}

impl Axis {
    /// The kind of the unit axis `u` (exact comparisons: only a frame axis given as such is
    /// specialised, so results do not change by a rounding).
    #[inline]
    pub(crate) fn of(u: &Vector3<f64>) -> Axis {
        if *u == Vector3::x() {
            Axis::X
        } else if *u == Vector3::y() {
            Axis::Y
        } else if *u == Vector3::z() {
            Axis::Z
        } else {
            Axis::Unaligned(*u)
        }
    }
}

/// Rodrigues' formula: the rotation by `angle` about the unit `axis`,
/// `R = E + sin θ·[u]× + (1 − cos θ)·[u]×² = cos θ·E + sin θ·[u]× + (1 − cos θ)·u·uᵀ`.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rodrigues(axis, s, c)
}

/// `cos θ·E + sin θ·[u]× + (1 − cos θ)·u·uᵀ` from `sin θ` and `cos θ`.
#[inline]
fn rodrigues(u: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let k = 1.0 - c;
    let (x, y, z) = (u.x, u.y, u.z);
    let (kxy, kxz, kyz) = (k * x * y, k * x * z, k * y * z);
    Matrix3::new(
        c + k * x * x,
        kxy - s * z,
        kxz + s * y,
        kxy + s * z,
        c + k * y * y,
        kyz - s * x,
        kxz - s * y,
        kyz + s * x,
        c + k * z * z,
    )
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

    /// Every axis kind: the three frame axes, an unaligned one and a negative frame axis.
    fn axes() -> [Vector3<f64>; 5] {
        [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(0.48, 0.6, 0.64),
            -Vector3::z(),
        ]
    }

    #[test]
    fn specialised_joint_operations_match_the_general_ones() {
        let placement = Se3::new(
            crate::spatial::rpy_to_matrix([0.3, -0.7, 1.9]),
            Vector3::new(0.1, -0.2, 0.3),
        );
        let f = Force::new(Vector3::new(1.0, -2.0, 3.0), Vector3::new(-0.4, 0.5, 0.6));
        let inertia = crate::spatial::Inertia::new(
            1.5,
            Vector3::new(0.02, -0.03, 0.1),
            Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.025),
        );
        let y = ArticulatedInertia::from_rigid(&inertia);
        for axis in axes() {
            for jm in [
                JointModel::Revolute { axis },
                JointModel::Prismatic { axis },
            ] {
                let q = [0.83];
                let general = placement.compose(&jm.transform(&q));
                let fast = jm.placed(&placement, &q);
                assert!((general.rotation - fast.rotation).norm() < 1e-15, "{jm:?}");
                assert!(
                    (general.translation - fast.translation).norm() < 1e-15,
                    "{jm:?}"
                );
                let s = jm.axis_motion().unwrap();
                assert!((jm.s_dot(&f) - s.dot(&f)).abs() < 1e-15, "{jm:?}");
                let u = jm.mul_s(&y).to_vector();
                assert!(
                    (u - inertia.matrix() * s.to_vector()).norm() < 1e-15,
                    "{jm:?}"
                );
                let world = jm.world_axis(&general).to_vector();
                assert!((world - general.act_motion(&s).to_vector()).norm() < 1e-15);
            }
        }
    }

    #[test]
    fn rodrigues_is_a_rotation_about_its_axis() {
        let u = Vector3::new(0.6, 0.0, 0.8);
        let r = axis_angle(&u, 0.7);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r * u - u).norm() < 1e-15);
        assert!((r.trace() - (1.0 + 2.0 * 0.7f64.cos())).abs() < 1e-15);
    }
}
