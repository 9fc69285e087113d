//! Collision geometry of a robot's links, as points: what finds a foot's sole when the URDF
//! names no sole frame or gives no corners (see [`crate::feet`]).
//!
//! Each URDF `<collision>` becomes a [`Collision`] on its link's body frame; its
//! [`points`](Collision::points) sample the surface (box corners, sphere poles, cylinder
//! rims, STL vertices). Meshes other than STL are skipped with a note.
//!
//! ```
//! use pfc_dynamics::{collision, models};
//! let model = models::coman23();
//! let shapes = collision::load_collisions("coman23", &model).unwrap();
//! assert!(shapes.iter().all(|c| c.frame < model.frames.len()));
//! ```

use std::path::Path;

use nalgebra::Vector3;

use crate::error::ModelError;
use crate::model::Model;
use crate::spatial::Se3;
use crate::visual::{body_frame, pose, read_urdf, shape, Shape};

/// One collision element of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// The URDF link.
    pub link: String,
    /// The link's body frame in the [`Model`] (`model.frames[frame]`, kind `Body`).
    pub frame: usize,
    /// Placement of the shape in the link frame (the `<collision>`'s `<origin>`).
    pub origin: Se3,
    /// The shape.
    pub shape: Shape,
}

/// The collision elements of a built-in robot (`coman23`) or a URDF file, matched to
/// `model`'s body frames by link name (`model` loaded from the same robot). Links the model
/// has no body frame for, and shapes with non-finite or negative sizes, are skipped.
pub fn load_collisions(name_or_path: &str, model: &Model) -> Result<Vec<Collision>, ModelError> {
    let (robot, base) = read_urdf(name_or_path)?;
    let mut out = Vec::new();
    for link in &robot.links {
        let Some(frame) = body_frame(model, &link.name) else {
            continue;
        };
        for c in &link.collision {
            let (Some(origin), Some(shape)) =
                (pose(&c.origin), shape(&c.geometry, base.as_deref()))
            else {
                continue;
            };
            out.push(Collision {
                link: link.name.clone(),
                frame,
                origin,
                shape,
            });
        }
    }
    Ok(out)
}

impl Collision {
    /// Points of the shape's surface in the link frame: a box's 8 corners, a sphere's 6
    /// poles, 16 points on each rim of a cylinder (a capsule's rims and poles), an STL mesh's
    /// vertices. `Err` names a mesh that cannot be read (not found, not STL).
    pub fn points(&self) -> Result<Vec<Vector3<f64>>, String> {
        let local: Vec<Vector3<f64>> = match &self.shape {
            Shape::Box { size } => {
                let h = Vector3::from(*size) / 2.0;
                (0..8)
                    .map(|i| {
                        let s = |b: usize| if i & b == 0 { -1.0 } else { 1.0 };
                        Vector3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
                    })
                    .collect()
            }
            Shape::Sphere { radius } => poles(*radius, Vector3::zeros()),
            Shape::Cylinder { radius, length } => rims(*radius, *length),
            Shape::Capsule { radius, length } => {
                let mut p = rims(*radius, *length);
                p.extend(poles(*radius, Vector3::new(0.0, 0.0, length / 2.0)));
                p.extend(poles(*radius, Vector3::new(0.0, 0.0, -length / 2.0)));
                p
            }
            Shape::Mesh {
                filename,
                path,
                scale,
            } => {
                let path = path
                    .as_deref()
                    .ok_or_else(|| format!("mesh '{filename}' was not found"))?;
                stl_vertices(path)?
                    .into_iter()
                    .map(|v| v.component_mul(&Vector3::from(*scale)))
                    .collect()
            }
        };
        Ok(local.iter().map(|p| self.origin.act_point(p)).collect())
    }
}

/// The six points at `radius` from `centre` along the axes.
fn poles(radius: f64, centre: Vector3<f64>) -> Vec<Vector3<f64>> {
    (0..3)
        .flat_map(|k| {
            let mut e = Vector3::zeros();
            e[k] = radius;
            [centre + e, centre - e]
        })
        .collect()
}

/// 16 points on each of the two rims of a cylinder along z.
fn rims(radius: f64, length: f64) -> Vec<Vector3<f64>> {
    let n = 16;
    (0..n)
        .flat_map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let (x, y) = (radius * a.cos(), radius * a.sin());
            [
                Vector3::new(x, y, length / 2.0),
                Vector3::new(x, y, -length / 2.0),
            ]
        })
        .collect()
}

/// The vertices of an STL file, binary or ASCII.
fn stl_vertices(path: &Path) -> Result<Vec<Vector3<f64>>, String> {
    let name = path.display();
    let is_stl = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    if !is_stl {
        return Err(format!("mesh {name} is not STL (only STL meshes are read)"));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("mesh {name}: {e}"))?;
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            let f =
                |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            return Ok((0..n)
                .flat_map(|t| {
                    let o = 84 + 50 * t + 12;
                    (0..3).map(move |k| o + 12 * k)
                })
                .map(|o| Vector3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64))
                .collect());
        }
    }
    let text = String::from_utf8_lossy(&bytes);
    let vertices: Vec<Vector3<f64>> = text
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some("vertex")).then_some(())?;
            let v: Vec<f64> = w.filter_map(|x| x.parse().ok()).collect();
            (v.len() == 3).then(|| Vector3::new(v[0], v[1], v[2]))
        })
        .collect();
    if vertices.is_empty() {
        return Err(format!("mesh {name} holds no STL vertex"));
    }
    Ok(vertices)
}
