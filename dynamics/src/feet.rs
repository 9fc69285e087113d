//! A biped's feet: each sole's contact frame and its rectangle, found from the URDF.
//!
//! A sole is found in this order, each step for each foot:
//! 1. **The frame.** The one given, else the shortest frame name with the word `sole` on that
//!    side (`l_sole`, `left_sole_link`; the side from an `l_`/`left` or `r_`/`right` prefix,
//!    else from `left`/`right` anywhere in the name). With no such frame, the foot is the body
//!    carrying the lowest collision point on that side of the robot (at the neutral
//!    configuration; left is `y > 0`), and the sole's origin is the centre of its rectangle.
//! 2. **The rectangle**, in the sole frame: the given size centred on the frame, else the
//!    bounding box of the other frames of the foot's body lying in the sole's plane (corner
//!    frames, within 1 mm), else of the foot's collision points within 2 mm of its lowest one.
//!
//! The sole's normal is the frame's z axis: a sole is flat when its frame is upright.
//!
//! ```
//! use pfc_dynamics::{collision, feet, models};
//! let model = models::coman23();
//! let shapes = collision::load_collisions("coman23", &model).unwrap();
//! let found = feet::find_feet(&model, &shapes, &feet::FeetOptions::default()).unwrap();
//! assert_eq!(found.left.frame_name, "l_sole");
//! assert!(found.left.length() > 0.1 && found.left.width() > 0.05);
//! ```

use nalgebra::Vector3;

use crate::collision::Collision;
use crate::data::Data;
use crate::frame_point::FramePoint;
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::spatial::Se3;

/// Which foot (or hand).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The robot's left (`+y`).
    Left,
    /// The robot's right (`−y`).
    Right,
}

impl Side {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The side a frame name says, if any: an `l_`/`left` or `r_`/`right` prefix, else
    /// `left` or `right` anywhere (case-insensitive).
    pub fn of_name(name: &str) -> Option<Side> {
        let n = name.to_ascii_lowercase();
        if n.starts_with("l_") || n.starts_with("left") {
            return Some(Side::Left);
        }
        if n.starts_with("r_") || n.starts_with("right") {
            return Some(Side::Right);
        }
        match (n.contains("left"), n.contains("right")) {
            (true, false) => Some(Side::Left),
            (false, true) => Some(Side::Right),
            _ => None,
        }
    }
}

/// Where a sole's rectangle came from.
#[derive(Clone, Debug, PartialEq)]
pub enum SoleSource {
    /// The size given.
    Given,
    /// The foot's frames in the sole's plane (their names).
    CornerFrames(Vec<String>),
    /// The foot's collision geometry.
    Collision,
}

/// A foot's sole: its contact frame (a model frame and an offset in it, no rotation) and its
/// rectangle in that frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Sole {
    /// Which foot.
    pub side: Side,
    /// The model frame the sole is attached to.
    pub frame: usize,
    /// That frame's name.
    pub frame_name: String,
    /// The sole frame's origin in `frame` (zero for a sole frame of the URDF), m.
    pub offset: Vector3<f64>,
    /// The rectangle's extent along the sole's x (back, front), m.
    pub x: [f64; 2],
    /// The rectangle's extent along the sole's y (right, left), m.
    pub y: [f64; 2],
    /// The rectangle's plane: its z in the sole frame (the sole's lowest points), m.
    pub z: f64,
    /// Where the rectangle came from.
    pub source: SoleSource,
}

impl Sole {
    /// The sole frame as a point of the model.
    pub fn point(&self) -> FramePoint {
        FramePoint {
            frame: self.frame,
            offset: self.offset,
        }
    }

    /// Length along x, m.
    pub fn length(&self) -> f64 {
        self.x[1] - self.x[0]
    }

    /// Width along y, m.
    pub fn width(&self) -> f64 {
        self.y[1] - self.y[0]
    }

    /// The rectangle's centre in the sole frame.
    pub fn centre(&self) -> Vector3<f64> {
        Vector3::new(
            (self.x[0] + self.x[1]) / 2.0,
            (self.y[0] + self.y[1]) / 2.0,
            self.z,
        )
    }

    /// The rectangle's corners in the sole frame: front left, front right, back left, back
    /// right.
    pub fn corners(&self) -> [Vector3<f64>; 4] {
        let [b, f] = self.x;
        let [r, l] = self.y;
        [
            Vector3::new(f, l, self.z),
            Vector3::new(f, r, self.z),
            Vector3::new(b, l, self.z),
            Vector3::new(b, r, self.z),
        ]
    }
}

/// Both soles.
#[derive(Clone, Debug, PartialEq)]
pub struct Feet {
    /// The left sole.
    pub left: Sole,
    /// The right sole.
    pub right: Sole,
}

impl Feet {
    /// The two soles, left first.
    pub fn both(&self) -> [&Sole; 2] {
        [&self.left, &self.right]
    }
}

/// What overrides the search.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeetOptions {
    /// The left sole's frame.
    pub left: Option<String>,
    /// The right sole's frame.
    pub right: Option<String>,
    /// Both rectangles' length and width, centred on the sole frames, m.
    pub sole_size: Option<[f64; 2]>,
}

/// Why the feet were not found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FeetError {
    /// A frame given does not exist.
    #[error("the robot has no frame '{0}'")]
    NoFrame(String),
    /// No foot on a side.
    #[error(
        "no {side} foot: no frame named like a {side} sole (`l_sole`, `left_sole_link`) and \
         no collision geometry on the robot's {side} side; pass --{side}-sole FRAME",
        side = .0.name()
    )]
    NoFoot(Side),
    /// A foot without a rectangle.
    #[error(
        "no sole rectangle for the {} foot ('{frame}'): no corner frames in its plane and no \
         readable collision geometry{why}; pass --sole-size LENGTH,WIDTH",
        side.name()
    )]
    NoRectangle {
        /// Which foot.
        side: Side,
        /// Its frame.
        frame: String,
        /// What was unreadable, if anything.
        why: String,
    },
    /// A size given that is no size.
    #[error("--sole-size {0:?}: a length and a width, positive and finite, m")]
    BadSize([f64; 2]),
}

/// Finds both soles of `model`, with `collisions` its collision geometry (see the module).
pub fn find_feet(
    model: &Model,
    collisions: &[Collision],
    opts: &FeetOptions,
) -> Result<Feet, FeetError> {
    if let Some(s) = opts.sole_size {
        if !s.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(FeetError::BadSize(s));
        }
    }
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.neutral());
    let left = find_sole(model, &data, collisions, opts, Side::Left)?;
    let right = find_sole(model, &data, collisions, opts, Side::Right)?;
    Ok(Feet { left, right })
}

fn find_sole(
    model: &Model,
    data: &Data,
    collisions: &[Collision],
    opts: &FeetOptions,
    side: Side,
) -> Result<Sole, FeetError> {
    let given = match side {
        Side::Left => &opts.left,
        Side::Right => &opts.right,
    };
    let named = match given {
        Some(name) => Some(
            model
                .frame_id(name)
                .ok_or_else(|| FeetError::NoFrame(name.clone()))?,
        ),
        None => sole_frame(model, side),
    };
    let Some(frame) = named else {
        return foot_from_collisions(model, data, collisions, opts, side);
    };
    let name = model.frames[frame].name.clone();
    let mut sole = Sole {
        side,
        frame,
        frame_name: name.clone(),
        offset: Vector3::zeros(),
        x: [0.0; 2],
        y: [0.0; 2],
        z: 0.0,
        source: SoleSource::Given,
    };
    if let Some([l, w]) = opts.sole_size {
        sole.x = [-l / 2.0, l / 2.0];
        sole.y = [-w / 2.0, w / 2.0];
        return Ok(sole);
    }
    let i_m_s = model.frames[frame].placement;
    if let Some((names, points)) = corner_frames(model, frame, &i_m_s) {
        (sole.x, sole.y) = bounding_box(&points);
        sole.z = points.iter().map(|p| p.z).sum::<f64>() / points.len() as f64;
        sole.source = SoleSource::CornerFrames(names);
        return Ok(sole);
    }
    let parent = model.frames[frame].parent;
    let (points, why) = body_points(model, collisions, |c| {
        model.frames[c.frame].parent == parent
    });
    let points: Vec<Vector3<f64>> = points
        .into_iter()
        .map(|(i_p, _)| i_m_s.inverse().act_point(&i_p))
        .collect();
    let Some((x, y, z)) = lowest_rectangle(&points) else {
        return Err(FeetError::NoRectangle {
            side,
            frame: name,
            why,
        });
    };
    (sole.x, sole.y, sole.z) = (x, y, z);
    sole.source = SoleSource::Collision;
    Ok(sole)
}

/// The shortest frame name with the word `sole` in it on `side`.
fn sole_frame(model: &Model, side: Side) -> Option<usize> {
    (0..model.frames.len())
        .filter(|&f| {
            let n = &model.frames[f].name;
            words(n).iter().any(|w| w == "sole") && Side::of_name(n) == Some(side)
        })
        .min_by_key(|&f| model.frames[f].name.len())
}

/// The words of a frame name, lower case: split at `_`, `-`, `.`, digits and lower-to-upper
/// case changes (`l_sole`, `LSole` and `leftSoleLink` have `sole`; `TorsoLeftIMU` has not).
fn words(name: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut prev_lower = false;
    for ch in name.chars() {
        if !ch.is_ascii_alphabetic() {
            out.push(String::new());
            prev_lower = false;
            continue;
        }
        if ch.is_ascii_uppercase() && prev_lower {
            out.push(String::new());
        }
        prev_lower = ch.is_ascii_lowercase();
        out.last_mut()
            .expect("not empty")
            .push(ch.to_ascii_lowercase());
    }
    out.retain(|w| !w.is_empty());
    out
}

/// The other frames of the sole's body within 1 mm of its plane and at least 1 cm from its
/// origin, in the sole frame, when they span a rectangle of at least 1 cm × 1 cm.
fn corner_frames(
    model: &Model,
    sole: usize,
    i_m_s: &Se3,
) -> Option<(Vec<String>, Vec<Vector3<f64>>)> {
    let parent = model.frames[sole].parent;
    let mut names = Vec::new();
    let mut points: Vec<Vector3<f64>> = Vec::new();
    for (f, frame) in model.frames.iter().enumerate() {
        if f == sole || frame.parent != parent {
            continue;
        }
        let p = i_m_s.inverse().act_point(&frame.placement.translation);
        let duplicate = points.iter().any(|q| (q - p).norm() < 1e-9);
        if p.z.abs() < 1e-3 && p.xy().norm() > 0.01 && !duplicate {
            names.push(frame.name.clone());
            points.push(p);
        }
    }
    let (x, y) = bounding_box(&points);
    (points.len() >= 3 && x[1] - x[0] > 0.01 && y[1] - y[0] > 0.01).then_some((names, points))
}

/// The collision points (in their joint's frame, with their collision) of the collisions
/// `keep` takes, and a note on the meshes that could not be read.
fn body_points<'c>(
    model: &Model,
    collisions: &'c [Collision],
    keep: impl Fn(&Collision) -> bool,
) -> (Vec<(Vector3<f64>, &'c Collision)>, String) {
    let mut out = Vec::new();
    let mut unread = Vec::new();
    for c in collisions.iter().filter(|c| keep(c)) {
        let i_m_l = model.frames[c.frame].placement;
        match c.points() {
            Ok(points) => out.extend(points.iter().map(|p| (i_m_l.act_point(p), c))),
            Err(why) => unread.push(why),
        }
    }
    let why = if unread.is_empty() {
        String::new()
    } else {
        format!(" ({})", unread.join("; "))
    };
    (out, why)
}

/// The bounding box (x, y) of the points within 2 mm of the lowest, and that lowest z.
fn lowest_rectangle(points: &[Vector3<f64>]) -> Option<([f64; 2], [f64; 2], f64)> {
    let z = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let low: Vec<Vector3<f64>> = points.iter().filter(|p| p.z < z + 2e-3).copied().collect();
    let (x, y) = bounding_box(&low);
    (z.is_finite() && x[1] - x[0] > 0.01 && y[1] - y[0] > 0.01).then_some((x, y, z))
}

fn bounding_box(points: &[Vector3<f64>]) -> ([f64; 2], [f64; 2]) {
    let range = |k: usize| {
        points
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], p| {
                [lo.min(p[k]), hi.max(p[k])]
            })
    };
    (range(0), range(1))
}

/// No sole frame: the body with the lowest collision point on `side` is the foot; the sole's
/// origin is its rectangle's centre, in its body frame.
fn foot_from_collisions(
    model: &Model,
    data: &Data,
    collisions: &[Collision],
    opts: &FeetOptions,
    side: Side,
) -> Result<Sole, FeetError> {
    let on_side = |c: &Collision| {
        let y = data.o_m_i[model.frames[c.frame].parent].translation.y;
        match side {
            Side::Left => y > 1e-3,
            Side::Right => y < -1e-3,
        }
    };
    let (points, _) = body_points(model, collisions, on_side);
    let world =
        |(p, c): &(Vector3<f64>, &Collision)| data.o_m_i[model.frames[c.frame].parent].act_point(p);
    let lowest = points
        .iter()
        .min_by(|a, b| world(a).z.total_cmp(&world(b).z))
        .ok_or(FeetError::NoFoot(side))?;
    let frame = lowest.1.frame;
    let i_m_b = model.frames[frame].placement;
    let (all, why) = body_points(model, collisions, |c| c.frame == frame);
    let local: Vec<Vector3<f64>> = all
        .into_iter()
        .map(|(p, _)| i_m_b.inverse().act_point(&p))
        .collect();
    let name = model.frames[frame].name.clone();
    let Some((x, y, z)) = lowest_rectangle(&local) else {
        return Err(FeetError::NoRectangle {
            side,
            frame: name,
            why,
        });
    };
    let centre = Vector3::new((x[0] + x[1]) / 2.0, (y[0] + y[1]) / 2.0, z);
    let (x, y) = match opts.sole_size {
        Some([l, w]) => ([-l / 2.0, l / 2.0], [-w / 2.0, w / 2.0]),
        None => (
            [x[0] - centre.x, x[1] - centre.x],
            [y[0] - centre.y, y[1] - centre.y],
        ),
    };
    let source = match opts.sole_size {
        Some(_) => SoleSource::Given,
        None => SoleSource::Collision,
    };
    Ok(Sole {
        side,
        frame,
        frame_name: name,
        offset: centre,
        x,
        y,
        z: 0.0,
        source,
    })
}
