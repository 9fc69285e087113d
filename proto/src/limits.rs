//! What a contact can transmit (friction, minimum normal force, sole) and how the supporting
//! forces between contacts are chosen: part of the [`StackConfig`](crate::config::StackConfig).

use serde::{Deserialize, Serialize};

/// What a contact can transmit: a friction cone, a minimum normal force and, for a surface
/// contact, the sole its centre of pressure must stay in. The supporting forces are chosen
/// inside these limits when `settings.internal_forces.constrained` (the default).
///
/// The contact normal is the contact's `normal` when given, else the z axis of its frame (a
/// sole frame's z points out of the ground into the foot). The force on the robot is kept in
/// the cone `‖f_t‖ ≤ μ f_n`, linearised by an inscribed pyramid of `friction_faces` faces.
///
/// ```json
/// {"friction": 0.8, "min_normal_force": 5.0, "sole": {"x": [-0.07, 0.13], "y": [-0.05, 0.05]}}
/// {"friction": 0.5, "sole": {"polygon": [[0.1, 0.05], [-0.05, 0.05], [-0.05, -0.05], [0.1, -0.05]]}}
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactLimits {
    /// Friction coefficient μ (default 0.8, the scenarios' planes).
    pub friction: f64,
    /// Faces of the inscribed friction pyramid, 3 to 16 (default 4, as TSID's).
    pub friction_faces: usize,
    /// Smallest normal force, N (default 0: unilateral).
    pub min_normal_force: f64,
    /// The sole (surface contacts): the region of the contact frame's x-y plane, about the
    /// contact point, where the centre of pressure must stay. Default: none (no CoP limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sole: Option<Sole>,
}

impl Default for ContactLimits {
    fn default() -> Self {
        Self {
            friction: 0.8,
            friction_faces: 4,
            min_normal_force: 0.0,
            sole: None,
        }
    }
}

impl ContactLimits {
    /// Whether these are the defaults (left out when serialising).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// A sole in the contact frame's x-y plane (m): a rectangle, or a convex polygon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a sole: {\"x\": [min, max], \"y\": [min, max]} or {\"polygon\": [[x, y], ...]}"
)]
pub enum Sole {
    /// `x[0] ≤ x ≤ x[1]`, `y[0] ≤ y ≤ y[1]`.
    Rectangle(SoleRectangle),
    /// A convex polygon, vertices in order (either orientation), 3 to 8 of them.
    Polygon(SolePolygon),
}

/// A rectangular sole, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoleRectangle {
    /// `[min, max]` along the frame's x axis.
    pub x: [f64; 2],
    /// `[min, max]` along the frame's y axis.
    pub y: [f64; 2],
}

/// A polygonal sole, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolePolygon {
    /// Vertices `[x, y]` in order around the polygon.
    pub polygon: Vec<[f64; 2]>,
}

impl Sole {
    /// The vertices, counter-clockwise for a rectangle; as given for a polygon.
    pub fn vertices(&self) -> Vec<[f64; 2]> {
        match self {
            Sole::Rectangle(r) => vec![
                [r.x[0], r.y[0]],
                [r.x[1], r.y[0]],
                [r.x[1], r.y[1]],
                [r.x[0], r.y[1]],
            ],
            Sole::Polygon(p) => p.polygon.clone(),
        }
    }
}

/// How the supporting forces between contacts (the free part `y` of eq. (2)'s solutions) are
/// chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InternalForces {
    /// Choose them by a QP, least torque norm subject to every contact's [`ContactLimits`]
    /// (and the torque limits); false: the least-norm torque of the pseudo-inverse, blind to
    /// the limits (the paper's law as written).
    pub constrained: bool,
    /// Also keep the torques within `max_torque` and the effort limits in the QP (else they are
    /// only clipped afterwards, which breaks eq. (2)).
    pub torque_limits: bool,
}

impl Default for InternalForces {
    fn default() -> Self {
        Self {
            constrained: true,
            torque_limits: true,
        }
    }
}
