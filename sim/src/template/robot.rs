//! What a template reads off a robot: its mass, feet, standing pose, right hand and arm.

use nalgebra::Vector3;
use pfc_dynamics::feet::{find_feet, Feet, FeetOptions, Side};
use pfc_dynamics::stand::{stand, StandOptions, Standing};
use pfc_dynamics::{
    collision, forward_kinematics, Data, FrameKind, FramePoint, Model, STANDARD_GRAVITY,
};

use super::TemplateError;

/// How to find the robot's parts (every field: found when `None`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotOptions {
    /// The soles' frames and size.
    pub feet: FeetOptions,
    /// How to stand.
    pub stand: StandOptions,
    /// The right hand's frame (the wall's contact).
    pub hand: Option<String>,
}

/// A robot, measured for a template.
#[derive(Clone, Debug)]
pub struct RobotSetup {
    /// `coman23` or the URDF's path.
    pub robot: String,
    /// Its model.
    pub model: Model,
    /// Its total mass, kg.
    pub mass: f64,
    /// Its soles.
    pub feet: Feet,
    /// Its standing pose.
    pub standing: Standing,
    /// The right hand's frame.
    pub hand: String,
    /// The hand's position standing, m.
    pub hand_position: Vector3<f64>,
    /// The right shoulder's position standing (the arm's top joint), m.
    pub shoulder: Vector3<f64>,
    /// The arm's length along its joints, shoulder to hand, m.
    pub arm_length: f64,
    /// The arm's joints (model joint indices), hand to shoulder.
    pub arm_joints: Vec<usize>,
    /// Each sole's rectangle centre standing (left, right), m.
    pub sole_centres: [Vector3<f64>; 2],
    /// Each sole frame's origin standing (left, right), m.
    pub sole_origins: [Vector3<f64>; 2],
    /// Where the robot faces: the soles' mean x axis standing (horizontal, unit).
    pub forward: Vector3<f64>,
    /// Its left: `z × forward`.
    pub left: Vector3<f64>,
}

impl RobotSetup {
    /// Loads `robot` and measures it.
    pub fn measure(robot: &str, opts: &RobotOptions) -> Result<Self, TemplateError> {
        let model = pfc_dynamics::models::load(robot)
            .map_err(|e| TemplateError::Robot(format!("robot '{robot}': {e}")))?;
        let shapes = collision::load_collisions(robot, &model)
            .map_err(|e| TemplateError::Robot(format!("robot '{robot}': {e}")))?;
        let feet = find_feet(&model, &shapes, &opts.feet)?;
        let standing =
            stand(&model, &feet, &opts.stand).map_err(|source| TemplateError::Stand {
                source,
                left: feet.left.frame_name.clone(),
                right: feet.right.frame_name.clone(),
            })?;
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &standing.q);
        let hand = match &opts.hand {
            Some(h) => {
                model.frame_id(h).ok_or_else(|| {
                    TemplateError::NoHand(format!("the robot has no frame '{h}'"))
                })?;
                h.clone()
            }
            None => find_hand(&model, Side::Right).ok_or_else(|| {
                TemplateError::NoHand(
                    "no right-hand frame (a right-side frame named hand, palm, gripper, tool \
                     or wrist); pass --hand FRAME"
                        .into(),
                )
            })?,
        };
        let hand_id = model.frame_id(&hand).expect("checked");
        let other = find_hand(&model, Side::Left).and_then(|h| model.frame_id(&h));
        let (shoulder, arm_length, arm_joints) = arm(&model, &data, hand_id, other);
        let hand_position = FramePoint::origin(hand_id)
            .placement(&model, &data)
            .translation;
        let sole_centres = feet.both().map(|s| {
            let mut p = s.point();
            p.offset += s.centre();
            p.placement(&model, &data).translation
        });
        let soles = feet.both().map(|s| s.point().placement(&model, &data));
        let sole_origins = soles.map(|m| m.translation);
        let x = soles[0].rotation.column(0) + soles[1].rotation.column(0);
        let forward = Vector3::new(x.x, x.y, 0.0).normalize();
        let left = Vector3::z().cross(&forward);
        Ok(Self {
            robot: robot.to_string(),
            mass: model.total_mass(),
            model,
            feet,
            standing,
            hand,
            hand_position,
            shoulder,
            arm_length,
            arm_joints,
            sole_centres,
            sole_origins,
            forward,
            left,
        })
    }

    /// The robot's weight, N.
    pub fn weight(&self) -> f64 {
        self.mass * STANDARD_GRAVITY
    }
}

/// The hand frame on `side`: a frame on that side named (in this order of preference) hand,
/// palm, gripper, tool or wrist; of those, the nearest the root, then the shortest name.
pub fn find_hand(model: &Model, side: Side) -> Option<String> {
    let depth = |mut j: usize| {
        let mut d = 0;
        while j > 0 {
            j = model.joints[j].parent;
            d += 1;
        }
        d
    };
    for word in ["hand", "palm", "gripper", "tool", "wrist"] {
        let best = model
            .frames
            .iter()
            .filter(|f| f.kind != FrameKind::Joint)
            .filter(|f| f.name.to_ascii_lowercase().contains(word))
            .filter(|f| Side::of_name(&f.name) == Some(side))
            .min_by_key(|f| (depth(f.parent), f.name.len()));
        if let Some(f) = best {
            return Some(f.name.clone());
        }
    }
    None
}

/// The arm of the hand `hand`: its top joint's position (the last joint up its chain that
/// does not also carry `other`, the other hand), the length along its joints to the hand, and
/// its joints.
fn arm(
    model: &Model,
    data: &Data,
    hand: usize,
    other: Option<usize>,
) -> (Vector3<f64>, f64, Vec<usize>) {
    let chain = |f: usize| {
        let mut out = Vec::new();
        let mut j = model.frames[f].parent;
        while j > 1 {
            out.push(j);
            j = model.joints[j].parent;
        }
        out
    };
    let shared = other.map(chain).unwrap_or_default();
    let mut points = vec![FramePoint::origin(hand).placement(model, data).translation];
    let mut joints = Vec::new();
    for j in chain(hand) {
        if shared.contains(&j) {
            break;
        }
        points.push(data.o_m_i[j].translation);
        joints.push(j);
    }
    let length = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    (
        *points.last().expect("the hand's own point"),
        length,
        joints,
    )
}
