//! Visual geometry of a robot's links, for drawing it (the Rerun bridge of the client).
//!
//! Kept apart from [`Model`]: the dynamics never need it. Each URDF `<visual>` becomes a
//! [`Visual`] attached to its link's body frame; a link with mass but no `<visual>` gets the
//! box of uniform density with the same mass and inertia (its *equivalent box*), so every
//! body that moves the robot's mass is drawn. Massless links without a visual (sole corners,
//! hand frames) are not drawn.
//!
//! ```
//! use pfc_dynamics::{models, visual};
//! let model = models::coman23();
//! let visuals = visual::load_visuals("coman23", &model).unwrap();
//! let pelvis = visuals.iter().find(|v| v.link == "pelvis").unwrap();
//! assert_eq!(pelvis.shape, visual::Shape::Box { size: [0.1, 0.18, 0.09] });
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::error::ModelError;
use crate::model::{FrameKind, Model};
use crate::spatial::Se3;

/// The shape of a visual, in its own frame (URDF conventions: boxes, cylinders and capsules
/// centred on the origin, cylinders and capsules along z).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box of full edge lengths `size`, m.
    Box {
        /// Edge lengths along x, y, z, m.
        size: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
    },
    /// A capsule along z (`length` between the centres of its two hemispheres).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the cylindrical part, m.
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A mesh file.
    Mesh {
        /// The file name as the URDF gives it (`package://…`, `file://…` or a relative path).
        filename: String,
        /// The file on this machine, when it was found.
        path: Option<PathBuf>,
        /// Scale along x, y, z.
        scale: [f64; 3],
    },
}

/// One visual element of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The URDF link.
    pub link: String,
    /// The link's body frame in the [`Model`] (`model.frames[frame]`, kind `Body`).
    pub frame: usize,
    /// Placement of the shape in the link frame (the `<visual>`'s `<origin>`).
    pub origin: Se3,
    /// The shape.
    pub shape: Shape,
    /// RGBA colour in 0..1, from the visual's material (inline or named at the robot level).
    pub color: Option<[f32; 4]>,
    /// Whether this is the equivalent box of a link without `<visual>` (not the URDF's).
    pub from_inertia: bool,
}

/// The visuals of a built-in robot (`coman23`) or a URDF file, matched to `model`'s frames
/// (`model` must have been loaded from the same robot).
pub fn load_visuals(name_or_path: &str, model: &Model) -> Result<Vec<Visual>, ModelError> {
    let (robot, base) = read_urdf(name_or_path)?;
    Ok(visuals_from_urdf(&robot, model, base.as_deref()))
}

/// The parsed URDF of a built-in robot (`coman23`) or a URDF file, and the file's folder
/// (which resolves its mesh names).
pub(crate) fn read_urdf(
    name_or_path: &str,
) -> Result<(urdf_rs::Robot, Option<PathBuf>), ModelError> {
    let (text, base) = match name_or_path {
        "coman23" => (crate::models::COMAN23_URDF.to_string(), None),
        path => {
            let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
                path: path.to_string(),
                why: e.to_string(),
            })?;
            (text, Path::new(path).parent().map(Path::to_path_buf))
        }
    };
    let text = text.replace("<texture />", "").replace("<texture/>", "");
    let robot = urdf_rs::read_from_string(&text).map_err(|e| ModelError::Parse(e.to_string()))?;
    Ok((robot, base))
}

/// The visuals of a parsed URDF `robot`, matched to `model`'s body frames by link name;
/// `base_dir` (the URDF's folder) resolves relative and `package://` mesh file names.
///
/// Links of the URDF that `model` has no body frame for are skipped; so are shapes with a
/// non-finite or negative size and origins with non-finite numbers.
pub fn visuals_from_urdf(
    robot: &urdf_rs::Robot,
    model: &Model,
    base_dir: Option<&Path>,
) -> Vec<Visual> {
    let mut out = Vec::new();
    for link in &robot.links {
        let Some(frame) = body_frame(model, &link.name) else {
            continue;
        };
        let before = out.len();
        for v in &link.visual {
            let Some(origin) = pose(&v.origin) else {
                continue;
            };
            let Some(shape) = shape(&v.geometry, base_dir) else {
                continue;
            };
            out.push(Visual {
                link: link.name.clone(),
                frame,
                origin,
                shape,
                color: v.material.as_ref().and_then(|m| color(m, robot)),
                from_inertia: false,
            });
        }
        if out.len() == before {
            if let Some((origin, size)) = equivalent_box(&link.inertial) {
                out.push(Visual {
                    link: link.name.clone(),
                    frame,
                    origin,
                    shape: Shape::Box { size },
                    color: None,
                    from_inertia: true,
                });
            }
        }
    }
    out
}

/// The body frame of link `name` in `model`, if it has one.
pub(crate) fn body_frame(model: &Model, name: &str) -> Option<usize> {
    model
        .frames
        .iter()
        .position(|f| f.kind == FrameKind::Body && f.name == name)
}

/// The box of uniform density with the mass and inertia of `inertial`: its placement in the
/// link frame (the centre of mass, principal axes) and its edge lengths. `None` for a
/// massless link or invalid numbers. Edges are at least 1 cm, so a thin link stays visible.
///
/// For principal moments `I₁, I₂, I₃` of a box of mass `m` and edges `a, b, c`:
/// `a² = 6 (I₂ + I₃ − I₁) / m` (and cyclically).
pub fn equivalent_box(inertial: &urdf_rs::Inertial) -> Option<(Se3, [f64; 3])> {
    let m = inertial.mass.value;
    if !(m.is_finite() && m > 0.0) {
        return None;
    }
    let t = &inertial.inertia;
    let i = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if !i.iter().all(|x| x.is_finite()) {
        return None;
    }
    let origin = pose(&inertial.origin)?;
    let eig = SymmetricEigen::new(i);
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let p = eig.eigenvalues;
    let edge = |a: f64, b: f64, c: f64| (6.0 * (b + c - a) / m).max(0.0).sqrt().max(0.01);
    let size = [
        edge(p[0], p[1], p[2]),
        edge(p[1], p[2], p[0]),
        edge(p[2], p[0], p[1]),
    ];
    Some((origin.compose(&Se3::new(axes, Vector3::zeros())), size))
}

pub(crate) fn pose(p: &urdf_rs::Pose) -> Option<Se3> {
    let (xyz, rpy) = (p.xyz.0, p.rpy.0);
    xyz.iter()
        .chain(rpy.iter())
        .all(|x| x.is_finite())
        .then(|| Se3::from_xyz_rpy(xyz, rpy))
}

pub(crate) fn shape(g: &urdf_rs::Geometry, base_dir: Option<&Path>) -> Option<Shape> {
    let ok = |x: f64| x.is_finite() && x >= 0.0;
    let s = match g {
        urdf_rs::Geometry::Box { size } => Shape::Box { size: size.0 },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
            filename: filename.clone(),
            path: resolve_mesh(filename, base_dir),
            scale: scale.map_or([1.0; 3], |s| s.0),
        },
    };
    let sizes: Vec<f64> = match &s {
        Shape::Box { size } => size.to_vec(),
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            vec![*radius, *length]
        }
        Shape::Sphere { radius } => vec![*radius],
        Shape::Mesh { scale, .. } => scale.iter().map(|x| x.abs()).collect(),
    };
    sizes.into_iter().all(ok).then_some(s)
}

/// The file a URDF mesh name refers to: `file://` paths as they are, relative paths from the
/// URDF's folder, `package://PKG/REST` from the nearest ancestor folder of the URDF named
/// `PKG` (or holding a `PKG` folder). `None` if no such file exists.
pub fn resolve_mesh(filename: &str, base_dir: Option<&Path>) -> Option<PathBuf> {
    let found = |p: PathBuf| p.is_file().then_some(p);
    if let Some(rest) = filename.strip_prefix("file://") {
        return found(PathBuf::from(rest));
    }
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/')?;
        let mut dir = base_dir?.to_path_buf();
        loop {
            if dir.file_name().is_some_and(|n| n == pkg) {
                if let Some(p) = found(dir.join(rel)) {
                    return Some(p);
                }
            }
            if let Some(p) = found(dir.join(pkg).join(rel)) {
                return Some(p);
            }
            if !dir.pop() {
                return None;
            }
        }
    }
    let p = Path::new(filename);
    if p.is_absolute() {
        return found(p.to_path_buf());
    }
    found(base_dir.unwrap_or(Path::new(".")).join(p))
}

fn color(m: &urdf_rs::Material, robot: &urdf_rs::Robot) -> Option<[f32; 4]> {
    let c = match &m.color {
        Some(c) => c.rgba.0,
        None => {
            robot
                .materials
                .iter()
                .find(|r| r.name == m.name)?
                .color
                .as_ref()?
                .rgba
                .0
        }
    };
    c.iter()
        .all(|x| x.is_finite())
        .then(|| c.map(|x| x.clamp(0.0, 1.0) as f32))
}
