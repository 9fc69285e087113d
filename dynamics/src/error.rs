//! Errors of model construction and URDF loading.

/// Why a model could not be built.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF text could not be parsed.
    #[error("URDF parse error: {0}")]
    Parse(String),
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {why}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        why: String,
    },
    /// The robot has no links.
    #[error("the robot has no links")]
    NoLinks,
    /// The robot has no joint that moves (not even a floating base).
    #[error("the robot has no joints")]
    NoJoints,
    /// A joint names a link that does not exist.
    #[error("joint '{joint}' names link '{link}', which does not exist")]
    MissingLink {
        /// Joint name.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link '{0}' is the child of more than one joint")]
    TwoParents(String),
    /// The links do not form a tree with one root.
    #[error("the links do not form a tree: {0}")]
    NotATree(String),
    /// A joint type that this library does not model.
    #[error("joint '{joint}' has type '{kind}', which is not supported (revolute, continuous, prismatic and fixed are)")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A zero or non-finite joint axis.
    #[error("joint '{0}' has a zero or non-finite axis")]
    BadAxis(String),
    /// A physically invalid inertia.
    #[error("link or body '{body}' has an invalid inertia: {why}")]
    BadInertia {
        /// Link or body name.
        body: String,
        /// What is wrong.
        why: String,
    },
    /// The whole robot has no mass.
    #[error("the robot has no mass")]
    Massless,
    /// Two joints or two frames of one kind share a name.
    #[error("the name '{0}' is used twice")]
    DuplicateName(String),
    /// A joint or frame names a parent joint that does not exist.
    #[error("'{joint}' names parent joint {parent}, which does not exist")]
    UnknownParent {
        /// The joint or frame being added.
        joint: String,
        /// The parent index.
        parent: usize,
    },
    /// A free-flyer joint anywhere but at the root.
    #[error("free-flyer joint '{0}' must be the first joint, under the universe")]
    FreeFlyerNotRoot(String),
    /// A non-finite number in the model description.
    #[error("non-finite number in {0}")]
    NonFinite(String),
}

/// Something a model has that no physical robot has, but that the algorithms compute with (as
/// Pinocchio does): the loader accepts the model and says so in
/// [`Model::warnings`](crate::Model::warnings). The rule is in [`crate::check_inertia`]'s
/// module, `inertia_check`.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelWarning {
    /// A link with a negative mass.
    #[error(
        "link '{link}' has a negative mass ({mass} kg): some motion of it has a negative kinetic \
         energy (the model computes, but cannot be simulated)"
    )]
    NegativeMass {
        /// The link.
        link: String,
        /// Its mass, kg.
        mass: f64,
    },
    /// A body's rotational inertia (its links welded together by fixed joints) has a principal
    /// moment below zero beyond round-off.
    #[error(
        "body '{body}' (links {links:?}): its rotational inertia is not positive semi-definite \
         (smallest principal moment {smallest_moment:.4e} kg·m², below the round-off tolerance \
         −{tolerance:.1e}): some rotation of it has a negative kinetic energy (the model \
         computes, but cannot be simulated)"
    )]
    NotPositiveSemiDefinite {
        /// The body (the name of the joint carrying it).
        body: String,
        /// Its links whose own rotational inertia is not positive semi-definite.
        links: Vec<String>,
        /// Its smallest principal moment, kg·m².
        smallest_moment: f64,
        /// The round-off tolerance, kg·m².
        tolerance: f64,
    },
    /// The principal moments violate the triangle inequality beyond round-off.
    #[error(
        "link or body '{body}': principal moments ({:.4e}, {:.4e}, {:.4e}) kg·m² violate the \
         triangle inequality (the largest exceeds the sum of the others by {excess:.3e}): no \
         mass distribution has them",
        .moments[0],
        .moments[1],
        .moments[2]
    )]
    TriangleInequality {
        /// Link or body name.
        body: String,
        /// Principal moments, ascending, kg·m².
        moments: [f64; 3],
        /// `λ₃ − (λ₁ + λ₂)`, kg·m².
        excess: f64,
    },
    /// A rotational inertia without mass.
    #[error("link or body '{body}' has a rotational inertia (largest moment {largest_moment:.4e} kg·m²) but no mass")]
    InertiaWithoutMass {
        /// Link or body name.
        body: String,
        /// The largest principal moment, kg·m².
        largest_moment: f64,
    },
    /// A link's own rotational inertia is not positive semi-definite, but the body it is
    /// welded into (by fixed joints) is.
    #[error(
        "link '{link}': its rotational inertia is not positive semi-definite (smallest \
         principal moment {smallest_moment:.4e} kg·m², tolerance {tolerance:.1e}), but the body \
         '{body}' it is welded into is"
    )]
    LinkNotPositiveSemiDefinite {
        /// The link.
        link: String,
        /// The body (joint name) carrying it.
        body: String,
        /// Its smallest principal moment, kg·m².
        smallest_moment: f64,
        /// The round-off tolerance, kg·m².
        tolerance: f64,
    },
    /// A joint moves nothing with inertia about its axis ([`crate::Model::singular_joints`]):
    /// the mass matrix `M` is singular. Pinocchio loads such a model and RNEA, CRBA and the
    /// controller compute with it, but a simulator that solves with `M` cannot.
    #[error(
        "joint '{0}' moves nothing with inertia about its axis: the mass matrix is singular (the \
         model computes, but cannot be simulated)"
    )]
    SingularJoint(String),
}

impl ModelWarning {
    /// Whether the model cannot be simulated with this: a negative mass or a body that is not
    /// positive semi-definite (the kinetic energy can be negative, `M` can be indefinite), or a
    /// singular joint (`M` is singular). A simulator refuses such a model up front; the other
    /// warnings leave `M` positive definite.
    pub fn prevents_simulation(&self) -> bool {
        matches!(
            self,
            Self::NegativeMass { .. }
                | Self::NotPositiveSemiDefinite { .. }
                | Self::SingularJoint(_)
        )
    }
}
