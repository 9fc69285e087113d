//! The robot in 3D: its links' visual geometry (logged once, static) and their world poses
//! from `q` by forward kinematics (logged every frame).
//!
//! Entities: `world/robot/<link>` carries the link's pose (a [`rerun::Transform3D`] on the
//! timelines); `world/robot/<link>/visual_<k>` its `k`-th shape, with the shape's origin in
//! the link frame as a static transform.

use nalgebra::DVector;
use pfc_dynamics::spatial::{matrix_to_quaternion, Se3};
use pfc_dynamics::visual::{load_visuals, Shape, Visual};
use pfc_dynamics::{forward_kinematics, Data, Model};
use rerun::{EntityPath, EntityPathPart, RecordingStream, RecordingStreamResult};

use super::RecordError;

/// Colour of links whose material gives none (and of inertia boxes).
const DEFAULT_COLOR: [u8; 4] = [160, 160, 170, 255];
/// Opacity the links are drawn with (times the material's).
const LINK_ALPHA: f32 = 0.7;

/// A robot model, its visuals and the buffers to pose them.
pub struct RobotView {
    name: String,
    model: Model,
    data: Data,
    visuals: Vec<Visual>,
    /// Each drawn link: its entity and its body frame.
    links: Vec<(EntityPath, usize)>,
    q: DVector<f64>,
}

/// Why a configuration could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// `q` has the wrong length for the model.
    #[error("q has {got} values, the model '{robot}' takes nq = {expected}")]
    Length {
        /// The model's name.
        robot: String,
        /// Its nq.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A non-finite number, or a zero base quaternion.
    #[error("q is not a valid configuration ({0})")]
    Invalid(&'static str),
}

impl RobotView {
    /// Loads `robot` (`coman23` or a URDF path) and its visuals.
    pub fn load(robot: &str) -> Result<Self, RecordError> {
        let model = pfc_dynamics::models::load(robot).map_err(|e| RecordError::Robot {
            robot: robot.to_string(),
            why: e.to_string(),
        })?;
        let visuals = load_visuals(robot, &model).map_err(|e| RecordError::Robot {
            robot: robot.to_string(),
            why: e.to_string(),
        })?;
        let mut links: Vec<(EntityPath, usize)> = Vec::new();
        for v in &visuals {
            if !links.iter().any(|(_, f)| *f == v.frame) {
                links.push((link_path(&v.link), v.frame));
            }
        }
        Ok(Self {
            name: robot.to_string(),
            data: Data::new(&model),
            q: model.neutral(),
            model,
            visuals,
            links,
        })
    }

    /// Where the model came from (`coman23` or the URDF path).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The names of the actuated joints, in τ order.
    pub fn joint_names(&self) -> Vec<String> {
        self.model
            .actuated_joint_names()
            .into_iter()
            .map(str::to_string)
            .collect()
    }

    /// Logs every visual (static): the shape and its origin in the link frame.
    pub fn log_static(&self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        let mut index = vec![0usize; self.model.frames.len()];
        for v in &self.visuals {
            let k = index[v.frame];
            index[v.frame] += 1;
            let path = link_path(&v.link).join(&EntityPath::from(vec![EntityPathPart::new(
                format!("visual_{k}"),
            )]));
            rec.log_static(path.clone(), &transform(&v.origin))?;
            let mut color = v.color.map_or(DEFAULT_COLOR, |c| {
                c.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8)
            });
            // Slightly see-through, so that the contact arrows and the COM inside show.
            color[3] = (f32::from(color[3]) * LINK_ALPHA).round() as u8;
            let color =
                rerun::Color::from_unmultiplied_rgba(color[0], color[1], color[2], color[3]);
            log_shape(rec, &path, &v.shape, color)?;
        }
        Ok(())
    }

    /// Poses every drawn link at `q` (nq values) on the current timelines.
    ///
    /// Returns an error, and logs nothing, for a `q` of the wrong length, with a non-finite
    /// number or a zero base quaternion (a non-unit one is normalised).
    pub fn log_pose(&mut self, rec: &RecordingStream, q: &[f64]) -> Result<(), PoseOrLogError> {
        if q.len() != self.model.nq {
            return Err(PoseOrLogError::Pose(PoseError::Length {
                robot: self.name.clone(),
                expected: self.model.nq,
                got: q.len(),
            }));
        }
        if !q.iter().all(|x| x.is_finite()) {
            return Err(PoseOrLogError::Pose(PoseError::Invalid(
                "a non-finite value",
            )));
        }
        self.q.as_mut_slice().copy_from_slice(q);
        if self.model.has_free_flyer() {
            let n = self.q.rows(3, 4).norm();
            if !(n > 1e-9 && n.is_finite()) {
                return Err(PoseOrLogError::Pose(PoseError::Invalid(
                    "a zero base quaternion",
                )));
            }
            for i in 3..7 {
                self.q[i] /= n;
            }
        }
        forward_kinematics(&self.model, &mut self.data, &self.q);
        for (path, f) in &self.links {
            let frame = &self.model.frames[*f];
            let pose = self.data.o_m_i[frame.parent].compose(&frame.placement);
            rec.log(path.clone(), &transform(&pose))
                .map_err(PoseOrLogError::Log)?;
        }
        Ok(())
    }
}

/// A failed [`RobotView::log_pose`].
#[derive(Debug, thiserror::Error)]
pub enum PoseOrLogError {
    /// The configuration cannot be drawn.
    #[error(transparent)]
    Pose(#[from] PoseError),
    /// Rerun refused the log call.
    #[error("rerun: {0}")]
    Log(rerun::RecordingStreamError),
}

/// `world/robot/<link>`.
pub fn link_path(link: &str) -> EntityPath {
    EntityPath::from(vec![
        EntityPathPart::new("world"),
        EntityPathPart::new("robot"),
        EntityPathPart::new(link),
    ])
}

/// A rigid transform as Rerun's (translation and quaternion, f32).
pub fn transform(pose: &Se3) -> rerun::Transform3D {
    let [x, y, z, w] = matrix_to_quaternion(&pose.rotation);
    let t = pose.translation;
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([x as f32, y as f32, z as f32, w as f32]),
    )
}

fn log_shape(
    rec: &RecordingStream,
    path: &EntityPath,
    shape: &Shape,
    color: rerun::Color,
) -> RecordingStreamResult<()> {
    let f = |x: f64| x as f32;
    match shape {
        Shape::Box { size } => rec.log_static(
            path.clone(),
            &rerun::Boxes3D::from_sizes([[f(size[0]), f(size[1]), f(size[2])]])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cylinder { radius, length } => rec.log_static(
            path.clone(),
            &rerun::Cylinders3D::from_lengths_and_radii([f(*length)], [f(*radius)])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        // Rerun's capsule starts at its origin and runs along +z; URDF's is centred.
        Shape::Capsule { radius, length } => rec.log_static(
            path.clone(),
            &rerun::Capsules3D::from_lengths_and_radii([f(*length)], [f(*radius)])
                .with_translations([[0.0, 0.0, -f(*length) / 2.0]])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Sphere { radius } => rec.log_static(
            path.clone(),
            &rerun::Ellipsoids3D::from_radii([f(*radius)])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Mesh {
            path: file, scale, ..
        } => {
            let asset = file
                .as_ref()
                .and_then(|p| rerun::Asset3D::from_file_path(p).ok());
            match asset {
                Some(asset) => {
                    let scaled = path.join(&EntityPath::from(vec![EntityPathPart::new("mesh")]));
                    rec.log_static(
                        scaled.clone(),
                        &rerun::Transform3D::from_scale([f(scale[0]), f(scale[1]), f(scale[2])]),
                    )?;
                    rec.log_static(scaled, &asset.with_albedo_factor(*color))
                }
                // A mesh that is not on this machine: a small marker where it would be.
                None => rec.log_static(
                    path.clone(),
                    &rerun::Boxes3D::from_sizes([[0.03, 0.03, 0.03]])
                        .with_colors([color])
                        .with_fill_mode(rerun::FillMode::MajorWireframe),
                ),
            }
        }
    }
}
