//! Compliant contacts: spring-dampers with Coulomb friction between robot points and planes.
//!
//! Each contact point `p` (a frame point of the robot) against each plane `{x : n·(x − o) ≥ 0}`:
//!
//! - **Normal**: with penetration `δ = −n·(p − o) > 0`, `F_n = k·δ − d·(n·ṗ)`, clamped at zero
//!   (the ground never pulls).
//! - **Friction**: a tangential spring-damper anchored where the point touched down,
//!   `F_t = −k_t·s − d_t·ṗ_t` with `s` the tangential displacement from the anchor. While
//!   `|F_t| ≤ μ·F_n` the point sticks; beyond, it slides: `F_t` is scaled back onto the cone
//!   and the anchor is dragged so that `k_t·|s| = μ·F_n`.
//!
//! The stiff terms are integrated implicitly (see [`crate::Simulator::step`]), so the paper's
//! 2e5 N/m and 1e3 N·s/m stay stable at millisecond steps.

use nalgebra::{Matrix3, Vector3};
use pfc_dynamics::FramePoint;

/// Spring-damper parameters of the contacts (the paper's values by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Normal stiffness `k`, N/m.
    pub stiffness: f64,
    /// Normal damping `d`, N·s/m.
    pub damping: f64,
    /// Tangential stiffness `k_t`, N/m.
    pub tangential_stiffness: f64,
    /// Tangential damping `d_t`, N·s/m.
    pub tangential_damping: f64,
}

impl Default for ContactParams {
    /// The paper's 2e5 N/m and 1e3 N·s/m, the same in the tangential directions.
    fn default() -> Self {
        Self {
            stiffness: 2e5,
            damping: 1e3,
            tangential_stiffness: 2e5,
            tangential_damping: 1e3,
        }
    }
}

/// A plane of the environment: the half-space `n·(x − o) ≥ 0` is free.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    /// Name (`ground`, `wall`).
    pub name: String,
    /// A point `o` of the plane, m.
    pub point: Vector3<f64>,
    /// Unit normal `n`, pointing to the free side.
    pub normal: Vector3<f64>,
    /// Coulomb friction coefficient `μ`.
    pub friction: f64,
}

impl Plane {
    /// A plane through `point` with normal `normal` (normalised here).
    pub fn new(name: impl Into<String>, point: [f64; 3], normal: [f64; 3], friction: f64) -> Self {
        let n = Vector3::from(normal);
        Self {
            name: name.into(),
            point: Vector3::from(point),
            normal: n / n.norm(),
            friction,
        }
    }

    /// The horizontal ground `z = 0`.
    pub fn ground(friction: f64) -> Self {
        Self::new("ground", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], friction)
    }

    /// Signed distance of `p` from the plane (negative inside).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(&(p - self.point))
    }

    /// The projector onto the plane's tangent space, `E − n nᵀ`.
    pub fn tangent_projector(&self) -> Matrix3<f64> {
        Matrix3::identity() - self.normal * self.normal.transpose()
    }
}

/// A contact point of the robot, with the group (force/torque sensor) it belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPoint {
    /// Name (for traces).
    pub name: String,
    /// Where it is on the robot.
    pub point: FramePoint,
    /// Index of its sensor group.
    pub group: usize,
}

/// A force/torque sensor: the sum of its points' forces and their moment about a frame point.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorGroup {
    /// Name (the controller's contact name).
    pub name: String,
    /// The point moments are taken about (the contact frame origin).
    pub reference: FramePoint,
}

/// The state of one (point, plane) pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairState {
    /// Whether the point is within the plane (or reaches it within the step).
    pub touching: bool,
    /// Whether the pair exerts a force in this step (touching, and not pulling).
    pub active: bool,
    /// Whether it slides (on the friction cone).
    pub sliding: bool,
    /// Sliding direction (unit, tangent), while sliding.
    pub slide_dir: Vector3<f64>,
    /// Friction anchor on the plane, world.
    pub anchor: Vector3<f64>,
    /// The force on the robot at the end of the last step, world, N.
    pub force: Vector3<f64>,
}
