//! The paper's tests for any biped: `stand`, `switch`, `wall` and `wall_1row` scenarios
//! generated from a robot's URDF, scaled by what [`RobotSetup`] measures of it.
//!
//! Every number of a template comes from the robot, or is the same for every robot:
//! - **The contact** (per point): the stiffness and damping that give the robot coman23's
//!   static penetration and time constant: `k = 2·10⁵ N/m × m / m_coman23`, `c = k × 5 ms`.
//! - **The controller**: the COM task `K_p = 100 /s²`, the posture `25 /s²`, the hand
//!   `100 /s²` (accelerations: the same on any robot); the constraint damping
//!   [`constraint_damping`] from the contact's time constant.
//! - **The soles' limits**: friction 0.8, a minimum normal force of 1.5 % of the weight, the
//!   centre of pressure in the rhombus through the rectangle's edge midpoints scaled by 0.8
//!   (every corner of a foot on four compliant corners then carries at least 5 % of its load).
//! - **Positions** from the standing pose: the COM shifts as fractions of the soles' spacing,
//!   the hand's wall from its arm's reach; the touches' approach speeds from the contact
//!   ([`approach_speed`]).
//! - **Thresholds**: the paper's, the same on every robot (see [`paper_thresholds`]).
//!
//! ```no_run
//! use pfc_sim::template::{generate, RobotOptions, Template};
//! let scenario = generate("coman23", Template::Switch, &RobotOptions::default()).unwrap();
//! assert_eq!(scenario.name, "switch");
//! ```

mod parts;
mod reach;
mod robot;
mod switch;
mod wall;

use pfc_dynamics::feet::FeetError;
use pfc_dynamics::stand::StandError;
use serde_json::{json, Value};

pub use reach::{reach, Reach};
pub use robot::{find_hand, RobotOptions, RobotSetup};

use crate::scenario::Scenario;

/// A template: one of the paper's tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Template {
    /// Standing still in double support, 3 s.
    Stand,
    /// Test 2: the right foot's force to zero, the foot released, pressed back, its normal
    /// force ramped up, supporting again.
    Switch,
    /// Test 1: the right hand pushes a wall with 20 N (3 rows force-controlled), the COM
    /// leans towards it and back.
    Wall,
    /// Test 1 with only the wall's normal row force-controlled.
    #[value(name = "wall_1row")]
    Wall1Row,
}

impl Template {
    /// Every template.
    pub const ALL: [Template; 4] = [
        Template::Stand,
        Template::Switch,
        Template::Wall,
        Template::Wall1Row,
    ];

    /// Its name (the scenario's).
    pub fn name(self) -> &'static str {
        match self {
            Template::Stand => "stand",
            Template::Switch => "switch",
            Template::Wall => "wall",
            Template::Wall1Row => "wall_1row",
        }
    }
}

/// Why no scenario.
#[derive(Debug, thiserror::Error)]
pub enum TemplateError {
    /// The robot does not load.
    #[error("{0}")]
    Robot(String),
    /// No feet.
    #[error(transparent)]
    Feet(#[from] FeetError),
    /// No standing pose on the soles found.
    #[error(
        "{source} (standing on the soles found: left '{left}', right '{right}'; pass \
         --left-sole and --right-sole FRAME if those are not the feet)"
    )]
    Stand {
        /// Why.
        source: StandError,
        /// The left sole's frame.
        left: String,
        /// The right sole's frame.
        right: String,
    },
    /// No hand (the wall templates).
    #[error("{0}")]
    NoHand(String),
    /// The generated scenario is refused (a bug: say so).
    #[error("the generated scenario is invalid: {0}")]
    Invalid(String),
}

/// The `template` scenario for `robot` (`coman23` or a URDF path, written as given).
pub fn generate(
    robot: &str,
    template: Template,
    opts: &RobotOptions,
) -> Result<Scenario, TemplateError> {
    let setup = RobotSetup::measure(robot, opts)?;
    from_setup(&setup, template)
}

/// The `template` scenario for a measured robot.
pub fn from_setup(setup: &RobotSetup, template: Template) -> Result<Scenario, TemplateError> {
    let doc = match template {
        Template::Stand => stand(setup),
        Template::Switch => switch::switch(setup),
        Template::Wall => wall::wall(setup, false)?,
        Template::Wall1Row => wall::wall(setup, true)?,
    };
    Scenario::from_json(&doc.to_string()).map_err(|e| TemplateError::Invalid(e.to_string()))
}

/// The initial block of a scenario: the standing pose's joints, both feet standing.
pub fn initial_block(setup: &RobotSetup) -> Value {
    json!({
        "joints": setup.standing.joints,
        "stand": ["l_foot", "r_foot"],
        "base_xy": setup.standing.base_xy,
    })
}

/// The constraint damping `K_d` (1/s) of `J_c q̈ = −J̇_c q̇ − K_d J_c q̇`: a tenth of the
/// contact's rate `k / c` (coman23's contact: 200 /s, so 20 /s). Faster, it fights the
/// contact's own spring–damper and a light foot diverges at a break.
pub fn constraint_damping(k: f64, c: f64) -> f64 {
    0.1 * k / c
}

/// The largest approach speed (m/s) at which a touch of `points` contact points of
/// stiffness `k` and damping `c` jumps by at most `jump` newtons in one control period `dt`:
/// the first period's force is about `points · (c + k·dt) · v`.
pub fn approach_speed(points: usize, k: f64, c: f64, dt: f64, jump: f64) -> f64 {
    jump / (points as f64 * (c + k * dt))
}

/// The thresholds of every template: the paper's 0.01 N on the force-controlled rows held,
/// at most 2 N per step at every make and break (touches included), every sole corner
/// loaded (1 N), feet that do not slip (1 mm), the COM within 1 mm of its target.
pub fn paper_thresholds(force_rows: bool) -> Value {
    let mut t = json!({
        "max_force_jump_n": 2.0,
        "min_corner_force_n": 1.0,
        "max_foot_slip_mm": 1.0,
        "com_rmse_mm": 1.0,
    });
    if force_rows {
        t["force_rmse_n"] = json!(0.01);
    }
    t
}

/// Standing still: the controller's first stack, nothing happening.
fn stand(setup: &RobotSetup) -> Value {
    let mut doc = parts::base_document(setup, "stand", 3.0);
    doc["description"] = json!(format!(
        "The robot ({}, {:.1} kg) stands in double support for 3 s: the standing pose of \
         `pfc stand`, the soles' limits on, the COM held over the soles' middle.",
        setup.model.name, setup.mass
    ));
    doc["metrics"] = parts::metrics(paper_thresholds(false), &[]);
    doc
}
