//! The switch (Test 2 of the paper) for any biped.

use serde_json::{json, Value};

use super::parts::{base_document, com_target, foot_contact, metrics};
use super::{paper_thresholds, RobotSetup};

/// The switch: the COM over the left foot, the right foot's force ramped to zero and the foot
/// released, pressed back down 4 mm until it touches, its normal force ramped to a third of
/// the weight, its rows supporting again, the COM back to the middle.
pub fn switch(setup: &RobotSetup) -> Value {
    let mut doc = base_document(setup, "switch", 11.0);
    let y_left = setup.sole_centres[0].y;
    let mid_y = (setup.sole_centres[0].y + setup.sole_centres[1].y) / 2.0;
    let half_width = 0.8 * setup.feet.left.width() / 2.0;
    // Over the left foot, short of its centre by a tenth of the half-spacing (at most 30 % of
    // the CoP rhombus's half-width).
    let over_left = y_left - (0.1 * (y_left - mid_y)).min(0.3 * half_width);
    let part_way = mid_y + 0.4 * (y_left - mid_y);
    let reload = setup.weight() / 3.0;
    let right = &setup.feet.right;
    // The right sole frame's origin standing.
    let origin = setup.sole_origins[1];
    let mut back = foot_contact(setup, "r_foot", right);
    back["force_control"] = json!([{"row": 2, "target": reload}]);
    doc["description"] = json!(format!(
        "Test 2 of the paper on {} ({:.1} kg): the COM moves over the left foot; the right \
         foot's force ramps to zero (all 6 rows force-controlled from the measured wrench, \
         minimum-jerk over 1.5 s) and the foot is released (single support, its pose held); \
         the foot is pressed 4 mm down until the measured force says it touches, its normal \
         force ramps to {reload:.1} N (a third of the weight), and its rows support again \
         (double support). Tasks by priority: right foot force, COM xy, posture. Generated \
         by `pfc scenario new --template switch`.",
        setup.model.name, setup.mass
    ));
    doc["events"] = json!([
        {"t": 0.5, "change": {"op": "set_com", "target": com_target(setup, part_way),
            "duration": 1.5}},
        {"t": 2.5, "change": {"op": "remove_contact", "contact": "r_foot", "duration": 1.5}},
        {"t": 2.5, "change": {"op": "set_com", "target": com_target(setup, over_left),
            "duration": 1.5}},
        {"t": 5.0, "change": {"op": "add_contact", "contact": back, "duration": 1.5}},
        {"t": 5.0, "change": {"op": "set_frame", "task": "r_foot_hold",
            "position": [origin.x, origin.y, origin.z - 0.004], "duration": 1.0}},
        {"t": 5.2, "change": {"op": "set_com", "target": com_target(setup, part_way),
            "duration": 1.5}},
        {"t": 8.0, "change": {"op": "support_row", "contact": "r_foot", "row": 2}},
        {"t": 9.0, "change": {"op": "set_com", "target": com_target(setup, mid_y),
            "duration": 1.5}},
    ]);
    doc["metrics"] = metrics(paper_thresholds(true), &["r_foot"]);
    doc
}
