//! The pieces every template shares: the robot's contact, the ground, the feet's sensors,
//! corners and supporting contacts with their limits, the base tasks, the metrics.

use pfc_dynamics::feet::Sole;
use serde_json::{json, Value};

use super::{constraint_damping, initial_block, RobotSetup};

/// coman23's contact, per point: the paper's stiffness (N/m) and damping (N·s/m).
const COMAN23_CONTACT: (f64, f64) = (2.0e5, 1.0e3);

/// The friction coefficient of the planes and of the contacts' limits.
pub const FRICTION: f64 = 0.8;

/// The contact's stiffness and damping per point for `setup`'s robot: coman23's scaled by
/// the mass ratio (the same static penetration and time constant `c/k`).
pub fn contact(setup: &RobotSetup) -> (f64, f64) {
    let ratio = setup.mass / pfc_dynamics::models::coman23().total_mass();
    (COMAN23_CONTACT.0 * ratio, COMAN23_CONTACT.1 * ratio)
}

/// The foot's contact frame as the scenario names it: the sole frame, or its link and offset.
pub fn sole_frame(sole: &Sole) -> Value {
    json!(pfc_service::sole_frame(sole))
}

/// A point of the sole frame at `p` (sole coordinates) as the scenario names it.
fn sole_point(sole: &Sole, p: nalgebra::Vector3<f64>) -> Value {
    json!({"link": sole.frame_name, "offset": (sole.offset + p).as_slice()})
}

/// The sensors and contact points of the two feet (`l_foot`, `r_foot`: four corners each).
pub fn feet_sensors(setup: &RobotSetup) -> (Vec<Value>, Vec<Value>) {
    let mut sensors = Vec::new();
    let mut points = Vec::new();
    for (name, sole) in ["l_foot", "r_foot"].into_iter().zip(setup.feet.both()) {
        sensors.push(json!({"name": name, "frame": sole_frame(sole), "sole": true}));
        for corner in sole.corners() {
            points.push(json!({"sensor": name, "frame": sole_point(sole, corner)}));
        }
    }
    (sensors, points)
}

/// A foot's supporting contact with its limits: friction, a minimum normal force, the centre
/// of pressure in the rhombus through the sole rectangle's edge midpoints scaled by 0.8.
pub fn foot_contact(setup: &RobotSetup, name: &str, sole: &Sole) -> Value {
    let c = sole.centre();
    let (hx, hy) = (0.8 * sole.length() / 2.0, 0.8 * sole.width() / 2.0);
    json!({
        "name": name,
        "frame": sole_frame(sole),
        "kind": "surface",
        "limits": {
            "friction": FRICTION,
            "min_normal_force": 0.015 * setup.weight(),
            "sole": {"polygon": [
                [c.x + hx, c.y], [c.x, c.y + hy], [c.x - hx, c.y], [c.x, c.y - hy]
            ]}
        }
    })
}

/// The scenario document every template starts from: the robot, its contact, the ground,
/// the feet, the standing pose, the double-support stack (COM xy, posture).
pub fn base_document(setup: &RobotSetup, name: &str, duration: f64) -> Value {
    let (k, c) = contact(setup);
    let (sensors, points) = feet_sensors(setup);
    json!({
        "name": name,
        "description": "",
        "robot": setup.robot,
        "duration": duration,
        "control_hz": 1000,
        "sim_dt": 0.001,
        "contact": {
            "stiffness": k, "damping": c, "tangential_stiffness": k, "tangential_damping": c
        },
        "planes": [ground()],
        "sensors": sensors,
        "contact_points": points,
        "initial": initial_block(setup),
        "stack": {
            "contacts": [
                foot_contact(setup, "l_foot", &setup.feet.left),
                foot_contact(setup, "r_foot", &setup.feet.right),
            ],
            "tasks": [
                {"name": "com", "type": "com", "axes": "xy", "kp": 100},
                {"name": "posture", "type": "posture", "kp": 25},
            ],
            "settings": {"constraint_damping": constraint_damping(k, c)},
        },
        "events": [],
    })
}

/// The ground: `z = 0`, friction 0.8.
fn ground() -> Value {
    json!({"name": "ground", "point": [0, 0, 0], "normal": [0, 0, 1], "friction": FRICTION})
}

/// A plane.
pub fn plane(name: &str, point: [f64; 3], normal: [f64; 3]) -> Value {
    json!({"name": name, "point": point, "normal": normal, "friction": FRICTION})
}

/// The metrics block: settled after 0.5 s, `thresholds`, force jumps on `jump_sensors`
/// (empty: all).
pub fn metrics(thresholds: Value, jump_sensors: &[&str]) -> Value {
    json!({
        "settle_time": 0.5,
        "jump_sensors": jump_sensors,
        "thresholds": thresholds,
    })
}

/// The COM target at `y` (world), over the soles' middle in x.
pub fn com_target(setup: &RobotSetup, y: f64) -> [f64; 3] {
    let mid = (setup.sole_centres[0] + setup.sole_centres[1]) / 2.0;
    [mid.x, y, 0.0]
}
