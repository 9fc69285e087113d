//! Models from URDF (urdf-rs).
//!
//! - The root link is attached to the world by a free-flyer joint named `root_joint`
//!   ([`RootJoint::FreeFlyer`], the default) or rigidly ([`RootJoint::Fixed`]).
//! - Revolute, continuous and prismatic joints become joints; fixed joints are merged: the
//!   child link's inertia is added to its parent body and the child link and the fixed joint
//!   become frames. Floating, planar and spherical joints are refused. Mimic tags are ignored
//!   (the joint is independent), as in Pinocchio.
//! - Joints are ordered depth-first from the root, the children of a link in the alphabetical
//!   order of their joint names: the order of Pinocchio's URDF parser, so that `q` and `v`
//!   match Pinocchio's.
//! - Frames: one `Joint` frame per joint, one `Body` frame per link, one `FixedJoint` frame per
//!   fixed joint, named as in the URDF.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::error::ModelError;
use crate::inertia_check::{check_inertia, inertia_warnings, negative_moment};
use crate::joint::{JointKind, JointLimits, JointModel};
use crate::model::{FrameKind, Model};
use crate::spatial::{Inertia, Se3};
use crate::ModelWarning;

/// How the root link is attached to the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootJoint {
    /// A 6-DoF free-flyer joint named `root_joint` (a floating-base robot).
    #[default]
    FreeFlyer,
    /// Welded to the world (a fixed-base robot).
    Fixed,
}

/// Loads a URDF file with a free-flyer root.
pub fn load_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
    load_urdf_file_with(path, RootJoint::FreeFlyer)
}

/// Loads a URDF file with the given root joint.
pub fn load_urdf_file_with(path: impl AsRef<Path>, root: RootJoint) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
        path: path.display().to_string(),
        why: e.to_string(),
    })?;
    load_urdf_str_with(&text, root)
}

/// Loads a URDF document with a free-flyer root.
pub fn load_urdf_str(text: &str) -> Result<Model, ModelError> {
    load_urdf_str_with(text, RootJoint::FreeFlyer)
}

/// Loads a URDF document with the given root joint.
pub fn load_urdf_str_with(text: &str, root: RootJoint) -> Result<Model, ModelError> {
    // urdf-rs requires a `filename` on `<texture>`; urdfdom (and so Pinocchio) accepts the
    // empty `<texture />` that some public models (iCub) carry. Textures do not matter here.
    let text = text.replace("<texture />", "").replace("<texture/>", "");
    let robot = urdf_rs::read_from_string(&text).map_err(|e| ModelError::Parse(e.to_string()))?;
    model_from_urdf(&robot, root)
}

/// Builds a [`Model`] from a parsed URDF robot.
pub fn model_from_urdf(robot: &urdf_rs::Robot, root: RootJoint) -> Result<Model, ModelError> {
    if robot.links.is_empty() {
        return Err(ModelError::NoLinks);
    }
    let mut link_index = HashMap::new();
    for (k, link) in robot.links.iter().enumerate() {
        if link_index.insert(link.name.as_str(), k).is_some() {
            return Err(ModelError::DuplicateName(link.name.clone()));
        }
    }
    let mut joint_names = HashMap::new();
    let mut parent_of = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, joint) in robot.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), k).is_some() {
            return Err(ModelError::DuplicateName(joint.name.clone()));
        }
        let find = |link: &str| {
            link_index
                .get(link)
                .copied()
                .ok_or_else(|| ModelError::MissingLink {
                    joint: joint.name.clone(),
                    link: link.to_string(),
                })
        };
        let parent = find(&joint.parent.link)?;
        let child = find(&joint.child.link)?;
        if parent_of[child].replace(k).is_some() {
            return Err(ModelError::TwoParents(joint.child.link.clone()));
        }
        children[parent].push(k);
    }
    for list in &mut children {
        list.sort_by(|a, b| robot.joints[*a].name.cmp(&robot.joints[*b].name));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&k| parent_of[k].is_none())
        .collect();
    let root_link = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(ModelError::NotATree(
                "every link has a parent: the joints form a cycle".into(),
            ))
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&k| robot.links[k].name.as_str()).collect();
            return Err(ModelError::NotATree(format!(
                "several links have no parent ({}): the robot must have one root",
                names.join(", ")
            )));
        }
    };

    let mut model = Model::new(robot.name.clone());
    let root_body = match root {
        RootJoint::FreeFlyer => model.add_joint(
            0,
            "root_joint",
            JointKind::FreeFlyer,
            JointModel::FreeFlyer,
            Se3::identity(),
            JointLimits::default(),
        )?,
        RootJoint::Fixed => 0,
    };
    let mut builder = Builder {
        robot,
        children: &children,
        model,
        visited: 0,
        negative_links: Vec::new(),
    };
    builder.add_link(root_link, root_body, Se3::identity())?;
    let Builder {
        mut model,
        visited,
        negative_links,
        ..
    } = builder;
    if visited != robot.links.len() {
        return Err(ModelError::NotATree(
            "some links are not connected to the root (a cycle among them)".into(),
        ));
    }
    model.validate()?;
    // A body that is not positive semi-definite is a warning naming its links that are not
    // either; a link that is not, welded into a body that is, a warning of its own.
    for body in 1..model.joints.len() {
        if let Some((smallest_moment, tolerance)) = negative_moment(&model.inertias[body]) {
            let links = negative_links
                .iter()
                .filter(|(_, b, ..)| *b == body)
                .map(|(link, ..)| link.clone())
                .collect();
            model.warnings.push(ModelWarning::NotPositiveSemiDefinite {
                body: model.joints[body].name.clone(),
                links,
                smallest_moment,
                tolerance,
            });
        }
    }
    let singular = model.singular_joints();
    for (link, body, smallest_moment, tolerance) in negative_links {
        if negative_moment(&model.inertias[body]).is_none() {
            model
                .warnings
                .push(ModelWarning::LinkNotPositiveSemiDefinite {
                    link,
                    body: model.joints[body].name.clone(),
                    smallest_moment,
                    tolerance,
                });
        }
    }
    model
        .warnings
        .extend(singular.into_iter().map(ModelWarning::SingularJoint));
    Ok(model)
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    children: &'a [Vec<usize>],
    model: Model,
    visited: usize,
    /// Links whose own inertia is not positive semi-definite: name, body, `λ₁`, tolerance.
    negative_links: Vec<(String, usize, f64, f64)>,
}

impl Builder<'_> {
    /// Adds link `link`, carried by joint `body` at placement `placement` in that joint's
    /// frame, then its subtree.
    fn add_link(&mut self, link: usize, body: usize, placement: Se3) -> Result<(), ModelError> {
        self.visited += 1;
        let l = &self.robot.links[link];
        self.model
            .add_frame(l.name.clone(), body, placement, FrameKind::Body)?;
        let found = link_inertia(l)?;
        if let Some(inertia) = found.inertia {
            if body > 0 {
                self.model
                    .append_body_inertia(body, &inertia.transformed(&placement));
            }
        }
        self.model.warnings.extend(found.warning);
        if let Some((smallest_moment, tolerance)) = found.negative {
            self.negative_links
                .push((l.name.clone(), body, smallest_moment, tolerance));
        }
        for &k in &self.children[link] {
            let joint = &self.robot.joints[k];
            let origin = pose(&joint.origin, &joint.name)?;
            let at = placement.compose(&origin);
            let child = self.child_index(&joint.child.link);
            let (kind, jm) = match joint.joint_type {
                urdf_rs::JointType::Fixed => {
                    self.model
                        .add_frame(joint.name.clone(), body, at, FrameKind::FixedJoint)?;
                    self.add_link(child, body, at)?;
                    continue;
                }
                urdf_rs::JointType::Revolute => (
                    JointKind::Revolute,
                    JointModel::Revolute { axis: axis(joint)? },
                ),
                urdf_rs::JointType::Continuous => (
                    JointKind::Continuous,
                    JointModel::Revolute { axis: axis(joint)? },
                ),
                urdf_rs::JointType::Prismatic => (
                    JointKind::Prismatic,
                    JointModel::Prismatic { axis: axis(joint)? },
                ),
                ref other => {
                    return Err(ModelError::UnsupportedJoint {
                        joint: joint.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            };
            let limits = limits(joint, kind);
            let index = self
                .model
                .add_joint(body, joint.name.clone(), kind, jm, at, limits)?;
            self.add_link(child, index, Se3::identity())?;
        }
        Ok(())
    }

    fn child_index(&self, name: &str) -> usize {
        self.robot
            .links
            .iter()
            .position(|l| l.name == name)
            .expect("links checked")
    }
}

fn pose(p: &urdf_rs::Pose, owner: &str) -> Result<Se3, ModelError> {
    let (xyz, rpy) = (p.xyz.0, p.rpy.0);
    if !xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
        return Err(ModelError::NonFinite(format!("the origin of '{owner}'")));
    }
    Ok(Se3::from_xyz_rpy(xyz, rpy))
}

fn axis(joint: &urdf_rs::Joint) -> Result<Vector3<f64>, ModelError> {
    let a = Vector3::from(joint.axis.xyz.0);
    if !a.iter().all(|x| x.is_finite()) || a.norm() < 1e-12 {
        return Err(ModelError::BadAxis(joint.name.clone()));
    }
    Ok(a.normalize())
}

fn limits(joint: &urdf_rs::Joint, kind: JointKind) -> JointLimits {
    let l = &joint.limit;
    let or_inf = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
    let ordered = l.lower < l.upper; // false for NaN or absent limits
    let (lower, upper) = if kind == JointKind::Continuous || !ordered {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (l.lower, l.upper)
    };
    JointLimits {
        lower,
        upper,
        velocity: or_inf(l.velocity),
        effort: or_inf(l.effort),
    }
}

/// The inertia of a link in its own frame (`None` for a link with neither mass nor rotational
/// inertia), and what is not physical about it. A rotational inertia that is not positive
/// semi-definite is only noted: whether it is a warning of its own or part of its body's
/// depends on the body it is welded into (the caller decides).
fn link_inertia(link: &urdf_rs::Link) -> Result<LinkInertia, ModelError> {
    let i = &link.inertial;
    let t = &i.inertia;
    let origin = pose(&i.origin, &link.name)?;
    let rot = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let local = Inertia::new(i.mass.value, Vector3::zeros(), rot);
    check_inertia(&link.name, &local)?;
    let negative = negative_moment(&local);
    let warning = match (negative, local.mass < 0.0) {
        (Some(_), false) => None,
        _ => inertia_warnings(&link.name, &local),
    };
    let inertia = if i.mass.value == 0.0 && rot == Matrix3::zeros() {
        None
    } else {
        Some(local.transformed(&origin))
    };
    Ok(LinkInertia {
        inertia,
        negative,
        warning,
    })
}

/// What [`link_inertia`] found.
struct LinkInertia {
    inertia: Option<Inertia>,
    /// `(λ₁, tol)` if the link's rotational inertia is not positive semi-definite.
    negative: Option<(f64, f64)>,
    warning: Option<ModelWarning>,
}
