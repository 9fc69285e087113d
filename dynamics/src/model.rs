//! The constant description of a robot: its kinematic tree, inertias and frames.

use nalgebra::Vector3;

use crate::error::{ModelError, ModelWarning};
use crate::inertia_check::check_inertia;
use crate::joint::{JointKind, JointLimits, JointModel};
use crate::spatial::{Inertia, Motion, Se3};

/// One joint of the tree (joint 0 is the universe and has no degrees of freedom).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name (the URDF joint name; `root_joint` for the free-flyer, `universe` for joint 0).
    pub name: String,
    /// Kind as declared in the URDF.
    pub kind: JointKind,
    /// Joint model (its motion).
    pub model: JointModel,
    /// Index of the parent joint (the universe is its own parent).
    pub parent: usize,
    /// `λ_m_j`: placement of this joint's frame in its parent's frame, at `q = 0`.
    pub placement: Se3,
    /// First index of this joint in `q`.
    pub idx_q: usize,
    /// First index of this joint in `v`.
    pub idx_v: usize,
    /// Limits (1-DoF joints).
    pub limits: JointLimits,
}

/// What a frame marks, as Pinocchio names its frame types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The frame of a joint.
    Joint,
    /// The frame of a URDF fixed joint (merged into its parent body).
    FixedJoint,
    /// The frame of a URDF link.
    Body,
    /// A frame declared by the user (a contact point, a tool).
    Operational,
}

/// A named frame rigidly attached to a joint's body.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Name (unique within its kind).
    pub name: String,
    /// Index of the joint whose body carries the frame.
    pub parent: usize,
    /// `i_m_f`: placement of the frame in the joint frame.
    pub placement: Se3,
    /// What the frame marks.
    pub kind: FrameKind,
}

/// The constant model of a floating-base (or fixed-base) robot, as Pinocchio's `Model`.
///
/// Joints are stored parent before child (`joints[i].parent < i`), joint 0 being the universe.
/// Build one with [`crate::urdf::load_urdf_file`], [`crate::urdf::load_urdf_str`] or
/// [`crate::models::coman23`]; pair it with a [`crate::Data`] for the algorithms.
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// Joints, universe first.
    pub joints: Vec<Joint>,
    /// Rigid-body inertia of each joint's body (fixed links merged), in the joint frame.
    pub inertias: Vec<Inertia>,
    /// Frames (joints, links, fixed joints, operational frames).
    pub frames: Vec<Frame>,
    /// Configuration size `nq`.
    pub nq: usize,
    /// Velocity size `nv`.
    pub nv: usize,
    /// Gravity as a spatial acceleration, linear part `[0, 0, −9.81]` m/s².
    pub gravity: Motion,
    /// For each velocity index, the velocity index of its parent DoF (`usize::MAX` for none):
    /// the sparsity of the mass matrix (Pinocchio's `parents_fromRow`).
    pub parent_dof: Vec<usize>,
    /// For each joint, the number of velocity indices it and its descendants span (its subtree
    /// is `idx_v .. idx_v + nv_subtree`).
    pub nv_subtree: Vec<usize>,
    /// What the loader accepted that no physical robot has (Pinocchio accepts it too): see
    /// [`ModelWarning`]. Empty for a model built in code.
    pub warnings: Vec<ModelWarning>,
}

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.81;

impl Model {
    /// An empty model holding only the universe.
    pub fn new(name: impl Into<String>) -> Self {
        let universe = Joint {
            name: "universe".into(),
            kind: JointKind::Revolute,
            model: JointModel::Revolute { axis: Vector3::z() },
            parent: usize::MAX,
            placement: Se3::identity(),
            idx_q: 0,
            idx_v: 0,
            limits: JointLimits::default(),
        };
        Self {
            name: name.into(),
            joints: vec![universe],
            inertias: vec![Inertia::zero()],
            frames: vec![Frame {
                name: "universe".into(),
                parent: 0,
                placement: Se3::identity(),
                kind: FrameKind::Body,
            }],
            nq: 0,
            nv: 0,
            gravity: Motion::new(Vector3::new(0.0, 0.0, -STANDARD_GRAVITY), Vector3::zeros()),
            parent_dof: Vec::new(),
            nv_subtree: vec![0],
            warnings: Vec::new(),
        }
    }

    /// Number of joints including the universe (Pinocchio's `njoints`).
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Adds a joint under `parent` and returns its index. A free-flyer may only be the first
    /// joint, under the universe.
    pub fn add_joint(
        &mut self,
        parent: usize,
        name: impl Into<String>,
        kind: JointKind,
        model: JointModel,
        placement: Se3,
        limits: JointLimits,
    ) -> Result<usize, ModelError> {
        let name = name.into();
        if parent >= self.joints.len() {
            return Err(ModelError::UnknownParent {
                joint: name,
                parent,
            });
        }
        if matches!(model, JointModel::FreeFlyer) && !(parent == 0 && self.joints.len() == 1) {
            return Err(ModelError::FreeFlyerNotRoot(name));
        }
        if self.joints.iter().any(|j| j.name == name) {
            return Err(ModelError::DuplicateName(name));
        }
        let model = match model {
            JointModel::Revolute { axis } => JointModel::Revolute {
                axis: unit_axis(&name, axis)?,
            },
            JointModel::Prismatic { axis } => JointModel::Prismatic {
                axis: unit_axis(&name, axis)?,
            },
            m => m,
        };
        let index = self.joints.len();
        self.joints.push(Joint {
            name: name.clone(),
            kind,
            model,
            parent,
            placement,
            idx_q: self.nq,
            idx_v: self.nv,
            limits,
        });
        self.inertias.push(Inertia::zero());
        self.frames.push(Frame {
            name,
            parent: index,
            placement: Se3::identity(),
            kind: FrameKind::Joint,
        });
        self.nq += model.nq();
        self.nv += model.nv();
        self.rebuild_topology();
        Ok(index)
    }

    /// Adds a frame attached to joint `parent` and returns its index. Names must be unique
    /// among frames of the same kind.
    pub fn add_frame(
        &mut self,
        name: impl Into<String>,
        parent: usize,
        placement: Se3,
        kind: FrameKind,
    ) -> Result<usize, ModelError> {
        let name = name.into();
        if parent >= self.joints.len() {
            return Err(ModelError::UnknownParent {
                joint: name,
                parent,
            });
        }
        if self.frames.iter().any(|f| f.name == name && f.kind == kind) {
            return Err(ModelError::DuplicateName(name));
        }
        self.frames.push(Frame {
            name,
            parent,
            placement,
            kind,
        });
        Ok(self.frames.len() - 1)
    }

    /// Adds `inertia` (expressed in joint `joint`'s frame) to the body of that joint.
    pub fn append_body_inertia(&mut self, joint: usize, inertia: &Inertia) {
        self.inertias[joint] = self.inertias[joint].combined(inertia);
    }

    /// The index of the joint named `name`.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The index of the frame named `name`. Where a link and a joint share a name, the body
    /// frame wins, then the joint frame, as in Pinocchio's `getFrameId` with no type given.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        let order = [
            FrameKind::Body,
            FrameKind::Joint,
            FrameKind::FixedJoint,
            FrameKind::Operational,
        ];
        order.iter().find_map(|kind| {
            self.frames
                .iter()
                .position(|f| f.name == name && f.kind == *kind)
        })
    }

    /// The names of the movable joints, in `q`/`v` order (without the universe and the
    /// free-flyer).
    pub fn actuated_joint_names(&self) -> Vec<&str> {
        self.joints[1..]
            .iter()
            .filter(|j| !matches!(j.model, JointModel::FreeFlyer))
            .map(|j| j.name.as_str())
            .collect()
    }

    /// Whether the first joint is a free-flyer.
    pub fn has_free_flyer(&self) -> bool {
        self.joints.len() > 1 && matches!(self.joints[1].model, JointModel::FreeFlyer)
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }

    /// The neutral configuration: zero joints, identity base orientation.
    pub fn neutral(&self) -> nalgebra::DVector<f64> {
        let mut q = nalgebra::DVector::zeros(self.nq);
        if self.has_free_flyer() {
            q[6] = 1.0;
        }
        q
    }

    fn rebuild_topology(&mut self) {
        let n = self.joints.len();
        self.parent_dof = vec![usize::MAX; self.nv];
        for i in 1..n {
            let j = &self.joints[i];
            let nv = j.model.nv();
            // Within a joint, each DoF's parent is the previous DoF of the same joint.
            for k in 0..nv {
                self.parent_dof[j.idx_v + k] = if k > 0 {
                    j.idx_v + k - 1
                } else if j.parent == 0 {
                    usize::MAX
                } else {
                    let p = &self.joints[j.parent];
                    p.idx_v + p.model.nv() - 1
                };
            }
        }
        self.nv_subtree = vec![0; n];
        for i in (1..n).rev() {
            self.nv_subtree[i] += self.joints[i].model.nv();
            let p = self.joints[i].parent;
            if p != 0 {
                self.nv_subtree[p] += self.nv_subtree[i];
            }
        }
        self.nv_subtree[0] = self.nv;
    }

    /// Checks that the model can be computed with: at least one moving joint, body inertias
    /// that pass [`check_inertia`] (finite and symmetric; the rule and its round-off tolerance
    /// are documented there) and a positive total mass. What is computable but not physical is
    /// a [`ModelWarning`](crate::ModelWarning) of the URDF loader, not a refusal. A joint that moves nothing with inertia about its axis is not
    /// refused here: see [`Model::singular_joints`].
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.joints.len() < 2 {
            return Err(ModelError::NoJoints);
        }
        for (i, inertia) in self.inertias.iter().enumerate() {
            check_inertia(&self.joints[i].name, inertia)?;
        }
        if self.total_mass() <= 0.0 {
            return Err(ModelError::Massless);
        }
        Ok(())
    }

    /// The joints that move nothing with inertia about their axis (`Sᵀ·Ic·S ≤ 1e-12` with `Ic`
    /// the composite inertia of the joint's subtree at `q = 0`, in the joint frame; for a free
    /// joint, `min(m, λ_min)`): they make the mass matrix `M` singular. Pinocchio loads such
    /// models and RNEA, CRBA and the controller compute with them, but a simulator that solves
    /// with `M` (ABA, a Cholesky factorisation) cannot; the URDF loader reports them as
    /// [`ModelWarning::SingularJoint`](crate::ModelWarning::SingularJoint).
    pub fn singular_joints(&self) -> Vec<String> {
        let n = self.joints.len();
        let mut composite = self.inertias.clone();
        for i in (1..n).rev() {
            let p = self.joints[i].parent;
            if p != 0 {
                let c = composite[i].transformed(&self.joints[i].placement);
                composite[p] = composite[p].combined(&c);
            }
        }
        let mut singular = Vec::new();
        for (j, c) in self.joints.iter().zip(&composite).skip(1) {
            let weight = match j.model.axis_motion() {
                Some(s) => s.dot(&c.mul_motion(&s)),
                None => c.mass.min(c.rotational.symmetric_eigenvalues().min()),
            };
            // (NaN counts as singular.)
            if weight.is_nan() || weight <= 1e-12 {
                singular.push(j.name.clone());
            }
        }
        singular
    }
}

fn unit_axis(joint: &str, axis: Vector3<f64>) -> Result<Vector3<f64>, ModelError> {
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(ModelError::BadAxis(joint.to_string()));
    }
    Ok(axis / norm)
}
