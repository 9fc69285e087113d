//! The controller's task and contact configuration, and every change a client can make to it.
//!
//! A [`StackConfig`] is the whole stack: contacts (each row supporting or force-controlled),
//! motion tasks in priority order (first = highest, below the contact constraints), and
//! settings. It is also the configuration-file format (JSON). A [`ConfigChange`] is one
//! run-time change (set a force target with a ramp, move the COM, add or remove a contact, ...).
//!
//! ```json
//! {
//!   "contacts": [
//!     {"name": "l_foot", "frame": "l_sole", "kind": "surface"},
//!     {"name": "r_hand", "frame": "r_hand", "kind": "point", "normal": [0, 1, 0],
//!      "force_control": [{"row": 0, "target": 20.0}, {"row": 1, "target": 0}, {"row": 2, "target": 0}]}
//!   ],
//!   "tasks": [
//!     {"name": "com", "type": "com", "axes": "xy", "kp": 100},
//!     {"name": "posture", "type": "posture", "kp": 10}
//!   ],
//!   "settings": {"constraint_damping": 50}
//! }
//! ```

use serde::{Deserialize, Serialize};

pub use crate::limits::{ContactLimits, InternalForces, Sole, SolePolygon, SoleRectangle};

/// The whole controller stack.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackConfig {
    /// Contacts: their rows make `J_c`; supporting rows make `J_s`, force-controlled rows `J_f`.
    #[serde(default)]
    pub contacts: Vec<ContactConfig>,
    /// Motion tasks in strict priority order, highest first.
    #[serde(default)]
    pub tasks: Vec<TaskConfig>,
    /// Numerical settings and safety limits.
    #[serde(default)]
    pub settings: ControllerSettings,
}

/// Where a contact or a frame task acts: a frame of the model by name, or a point given as a
/// link (or joint) frame plus an offset in that frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FrameRef {
    /// A frame of the model (a URDF link or joint name).
    Named(String),
    /// A point rigidly attached to a frame of the model.
    Offset {
        /// The frame it is attached to.
        link: String,
        /// Its position in that frame, m.
        offset: [f64; 3],
    },
}

impl FrameRef {
    /// The name of the model frame this refers to.
    pub fn base_name(&self) -> &str {
        match self {
            FrameRef::Named(n) => n,
            FrameRef::Offset { link, .. } => link,
        }
    }
}

/// A contact: 3 rows (a point: force only) or 6 rows (a surface: force and moment).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// 3 rows: the force at a point.
    Point,
    /// 6 rows: the force and the moment about the frame origin.
    Surface,
}

impl ContactKind {
    /// Number of constraint rows.
    pub fn rows(self) -> usize {
        match self {
            ContactKind::Point => 3,
            ContactKind::Surface => 6,
        }
    }
}

/// One contact of the stack.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Unique name (clients address the contact by it).
    pub name: String,
    /// The contact frame (its origin is the contact point; moments are taken about it).
    pub frame: FrameRef,
    /// Point (3 rows) or surface (6 rows).
    pub kind: ContactKind,
    /// The row directions in world axes, one unit vector per row of the force (the same
    /// directions for the moment rows of a surface), orthonormal. Default: the world axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions: Option<[[f64; 3]; 3]>,
    /// Shortcut for `directions`: the first row along this normal (towards the robot), the
    /// other two tangent to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// The force-controlled rows and their targets (N, or N·m for moment rows); the other
    /// rows support.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub force_control: Vec<ForceRow>,
    /// The force feedback of this contact's force-controlled rows (default: the settings'
    /// `force_kp` and `force_ki`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_gains: Option<ForceGains>,
    /// What the contact can transmit (friction, minimum normal force, sole), which the
    /// constrained choice of the supporting forces keeps. Default: [`ContactLimits::default`].
    #[serde(default, skip_serializing_if = "ContactLimits::is_default")]
    pub limits: ContactLimits,
}

/// The gains of the force feedback on a contact's force-controlled rows:
/// `f_f* = f_ref + K_p (f_ref − f_meas) + K_i ∫(f_ref − f_meas) dt`, with eq. (2) as the
/// feed-forward. Zero gains give the paper's law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceGains {
    /// Proportional gain `K_p` (dimensionless, N per N of error).
    pub kp: f64,
    /// Integral gain `K_i` (1/s).
    pub ki: f64,
}

/// A force-controlled row and its target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceRow {
    /// Row index within the contact (0..3 force, 3..6 moment).
    pub row: usize,
    /// Target force on the robot along the row direction (N or N·m).
    pub target: f64,
}

/// One motion task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskConfig {
    /// Unique name.
    pub name: String,
    /// What the task controls.
    #[serde(flatten)]
    pub kind: TaskKind,
    /// Proportional gain `Kp` (1/s²).
    pub kp: f64,
    /// Derivative gain `Kd` (1/s); default `2·√Kp` (critical damping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
}

/// The quantity a task controls: `ẍ* = ẍ_ref + Kd·(ẋ_ref − ẋ) + Kp·(x_ref − x)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskKind {
    /// The centre of mass along a subset of the world axes.
    Com {
        /// The controlled axes, e.g. `"xy"` or `"xyz"`.
        axes: Axes,
        /// Target position (m); default: where the COM is when the stack is applied.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        target: Option<[f64; 3]>,
    },
    /// The position and orientation of a frame, any subset of the 6 rows
    /// (`x y z` position, `rx ry rz` orientation, world axes).
    Frame {
        /// The frame.
        frame: FrameRef,
        /// The controlled rows, e.g. `"xyz"` or `"xyz rx ry rz"`.
        rows: String,
        /// Target position (m); default: the frame's position when the stack is applied.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        position: Option<[f64; 3]>,
        /// Target orientation as roll-pitch-yaw (rad); default: its orientation when applied.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rpy: Option<[f64; 3]>,
    },
    /// The joint posture: the joints only, or all `nv` (with the base pose).
    Posture {
        /// Control the joints only (`n` rows) instead of all `nv`.
        #[serde(default)]
        joints_only: bool,
        /// Target joint positions (n values, rad); default: the posture when applied.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        target: Option<Vec<f64>>,
    },
}

/// The world axes a COM task controls: a non-empty subset of x, y and z.
///
/// On the wire it is a string of the letters `x`, `y` and `z` in any order, with spaces or
/// commas between them if wished (`"xy"`, `"x, z"`); it is written back in the order x, y, z
/// without separators (`"xy"`, `"xz"`). Decoding refuses any other character and a string
/// with no axis, so a task's axes are checked once, when its configuration is read.
///
/// ```
/// use pfc_proto::config::Axes;
///
/// let a: Axes = "y, x".parse()?;
/// assert_eq!((a.mask(), a.to_string()), ([true, true, false], "xy".to_string()));
/// assert!("xw".parse::<Axes>().is_err());
/// # Ok::<(), pfc_proto::config::AxesError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Axes([bool; 3]);

/// Why a string is not a task's [`Axes`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum AxesError {
    /// A character that is neither an axis nor a separator.
    #[error(
        "invalid axes '{axes}': '{found}' is not an axis; use a subset of \"xyz\" such as \"xy\""
    )]
    NotAnAxis {
        /// The string given.
        axes: String,
        /// The first character that is not `x`, `y`, `z`, a space or a comma.
        found: char,
    },
    /// No axis at all.
    #[error("invalid axes '{0}': no axis selected; use a subset of \"xyz\" such as \"xy\"")]
    Empty(String),
}

impl Axes {
    /// x, y and z.
    pub const XYZ: Axes = Axes([true; 3]);
    /// x and y (the COM over the support polygon).
    pub const XY: Axes = Axes([true, true, false]);

    /// The axes whose entry of `mask` (x, y, z) is true; `None` if none is.
    pub fn from_mask(mask: [bool; 3]) -> Option<Self> {
        mask.contains(&true).then_some(Self(mask))
    }

    /// Which of x, y, z are controlled.
    pub fn mask(self) -> [bool; 3] {
        self.0
    }

    /// How many axes are controlled (1 to 3).
    pub fn count(self) -> usize {
        self.0.iter().filter(|&&on| on).count()
    }
}

impl std::str::FromStr for Axes {
    type Err = AxesError;

    fn from_str(text: &str) -> Result<Self, AxesError> {
        let mut mask = [false; 3];
        for ch in text.chars() {
            match ch {
                'x' => mask[0] = true,
                'y' => mask[1] = true,
                'z' => mask[2] = true,
                ' ' | ',' => {}
                found => {
                    return Err(AxesError::NotAnAxis {
                        axes: text.to_string(),
                        found,
                    })
                }
            }
        }
        Self::from_mask(mask).ok_or_else(|| AxesError::Empty(text.to_string()))
    }
}

impl std::fmt::Display for Axes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (on, name) in self.0.iter().zip(["x", "y", "z"]) {
            if *on {
                f.write_str(name)?;
            }
        }
        Ok(())
    }
}

impl TryFrom<String> for Axes {
    type Error = AxesError;

    fn try_from(text: String) -> Result<Self, AxesError> {
        text.parse()
    }
}

impl From<Axes> for String {
    fn from(axes: Axes) -> String {
        axes.to_string()
    }
}

/// How the torques are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlMode {
    /// The paper's partial force control: supporting rows projected out, force-controlled rows
    /// regulated.
    #[default]
    PartialForce,
    /// The baseline of Righetti et al.: every row supporting, no force control.
    Righetti,
}

/// How contacts change at run time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransitionMode {
    /// Ramp the controlled force (the paper's smooth transitions).
    #[default]
    Smooth,
    /// The hard switch: contacts added (once they touch, or at once when `immediate`) or
    /// removed in one step, whatever the duration asked.
    Hard,
}

/// Numerical settings and safety limits of the controller.
///
/// The safety limits are `max_force`, `max_kp`, `max_torque`, `clip_to_effort_limits`,
/// `max_com_step`, `com_bounds`, `max_force_kp`, `max_force_ki` and `max_force_correction`. A request beyond them is refused, naming the setting. The
/// limits a controller is built with are its ceiling: a later `set_stack` may tighten them,
/// never loosen them (a client that may configure the stack cannot lift its own bounds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSettings {
    /// Partial force control, or the Righetti baseline.
    pub mode: ControlMode,
    /// Smooth transitions, or the hard-switch baseline.
    pub transitions: TransitionMode,
    /// Relative singular-value tolerance of the pseudo-inverses: `σ ≤ rtol·σ_max` is zero.
    pub pinv_rtol: f64,
    /// `K_d` (1/s) of the constraint level `J_c q̈ = −J̇_c q̇ − K_d J_c q̇` (0: the paper's law).
    pub constraint_damping: f64,
    /// Measured force magnitude (N) above which a contact being made counts as touching.
    pub contact_threshold: f64,
    /// Largest force-target magnitude a client may ask (N; N·m for moment rows).
    pub max_force: f64,
    /// Largest gain a client may set (`Kp`, 1/s²; `Kd` is bounded by `2·√max_kp`).
    pub max_kp: f64,
    /// Largest torque magnitude (N·m): one number for every joint, or one per joint in joint
    /// order. Torques are clipped to it (and to the URDF's effort limits when
    /// `clip_to_effort_limits`, whichever is lower) and the clipped joints are reported.
    /// Default: no limit beyond the URDF's effort limits.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_torque: Option<TorqueLimit>,
    /// Also clip torques to the URDF's effort limits.
    pub clip_to_effort_limits: bool,
    /// Largest distance (m) a COM target may be from the current COM (over the task's axes).
    pub max_com_step: f64,
    /// The box (world axes, m) every COM target must be in, on the task's axes. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub com_bounds: Option<ComBounds>,
    /// Gains of the pose-holding task added when a contact is removed.
    pub hold_kp: f64,
    /// Time (s) over which a force-controlled row that starts to support hands its force over
    /// (the torques of the two row layouts are blended), so that the switch makes no jump.
    pub handover_time: f64,
    /// Default proportional gain `K_p` of the force feedback (dimensionless; 0: the paper's
    /// feed-forward law). A contact's `force_gains` overrides it.
    pub force_kp: f64,
    /// Default integral gain `K_i` of the force feedback, 1/s (0: no integral).
    pub force_ki: f64,
    /// Largest force-feedback `K_p` a client may set. A measured force lags the command by at
    /// least one control period, and the loop oscillates for `K_p ≥ 1`.
    pub max_force_kp: f64,
    /// Largest force-feedback `K_i` a client may set, 1/s. With a one-period delay the
    /// integral loop is stable for `K_i·dt < 1`; the default keeps `K_i·dt ≤ 0.2` at 1 kHz.
    pub max_force_ki: f64,
    /// Largest correction `|f_f* − f_ref|` the feedback adds to a row (N, N·m for moment
    /// rows): the integral stops growing there (anti-windup).
    pub max_force_correction: f64,
    /// The choice of the supporting forces (the QP over eq. (2)'s free part).
    pub internal_forces: InternalForces,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            mode: ControlMode::PartialForce,
            transitions: TransitionMode::Smooth,
            pinv_rtol: 1e-10,
            constraint_damping: 0.0,
            contact_threshold: 2.0,
            max_force: 500.0,
            max_kp: 1e4,
            max_torque: None,
            clip_to_effort_limits: true,
            max_com_step: 0.3,
            com_bounds: None,
            hold_kp: 400.0,
            handover_time: 0.3,
            force_kp: 0.0,
            force_ki: 0.0,
            max_force_kp: 0.5,
            max_force_ki: 200.0,
            max_force_correction: 50.0,
            internal_forces: InternalForces::default(),
        }
    }
}

/// A torque bound (N·m): one for every joint, or one per joint.
///
/// ```json
/// 40.0
/// [40.0, 40.0, 60.0, "… one per joint, in joint order"]
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a torque bound: a number (N·m, every joint) or a list of numbers (one per joint, in joint order)"
)]
pub enum TorqueLimit {
    /// The same bound for every joint.
    All(f64),
    /// One bound per joint, in joint order (n values).
    PerJoint(Vec<f64>),
}

impl TorqueLimit {
    /// The bound of joint `k` (`None` if a per-joint list has no entry for it).
    pub fn joint(&self, k: usize) -> Option<f64> {
        match self {
            TorqueLimit::All(x) => Some(*x),
            TorqueLimit::PerJoint(v) => v.get(k).copied(),
        }
    }
}

/// An axis-aligned box in world axes, m: `min[k] ≤ x[k] ≤ max[k]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComBounds {
    /// The lower corner, m.
    pub min: [f64; 3],
    /// The upper corner, m.
    pub max: [f64; 3],
}

/// One run-time change of the stack. Every ramp is minimum-jerk over `duration` seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum ConfigChange {
    /// Ramp a force-controlled row's target to `target` (a supporting row becomes
    /// force-controlled, starting from its measured force).
    SetForce {
        /// Contact name.
        contact: String,
        /// Row within the contact.
        row: usize,
        /// New target, N (N·m for moment rows).
        target: f64,
        /// Ramp time, s.
        duration: f64,
    },
    /// Set the force-feedback gains of a contact's force-controlled rows, at once. The integral
    /// term is kept as a force, so a new `K_i` makes no jump.
    SetForceGains {
        /// Contact name.
        contact: String,
        /// The new gains.
        gains: ForceGains,
    },
    /// Turn a force-controlled row back into a supporting row.
    SupportRow {
        /// Contact name.
        contact: String,
        /// Row within the contact.
        row: usize,
    },
    /// Ramp the COM task's target to `target` over `duration`.
    SetCom {
        /// The COM task (default: the first COM task).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        task: Option<String>,
        /// New target, m (only the task's axes are used).
        target: [f64; 3],
        /// Ramp time, s.
        duration: f64,
    },
    /// Ramp a frame task's target position (and orientation).
    SetFrame {
        /// Task name.
        task: String,
        /// New position, m.
        position: [f64; 3],
        /// New orientation (roll-pitch-yaw, rad); default: unchanged.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rpy: Option<[f64; 3]>,
        /// Ramp time, s.
        duration: f64,
    },
    /// Ramp a posture task's target.
    SetPosture {
        /// Task name.
        task: String,
        /// New joint targets (n), rad.
        target: Vec<f64>,
        /// Ramp time, s.
        duration: f64,
    },
    /// Ramp a task's gains.
    SetGains {
        /// Task name.
        task: String,
        /// New `Kp`.
        kp: f64,
        /// New `Kd` (default `2·√Kp`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        kd: Option<f64>,
        /// Ramp time, s.
        duration: f64,
    },
    /// Make a contact: once its measured force exceeds the threshold, add it
    /// with every row force-controlled from the measured force, ramp to the targets of
    /// `contact.force_control` (0 for the other rows) over `duration`, then turn the rows
    /// without a target into supporting rows. `release_task` (an approach task) is removed
    /// when contact is made.
    AddContact {
        /// The contact to make.
        contact: ContactConfig,
        /// Ramp time after touching, s.
        duration: f64,
        /// A task to remove once touching (the approach).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        release_task: Option<String>,
        /// Add it at once, without waiting for a measured force.
        #[serde(default)]
        immediate: bool,
    },
    /// Break a contact: every row becomes force-controlled from its measured force, ramps to
    /// zero over `duration`, then the contact is removed and a task holds the frame's pose.
    RemoveContact {
        /// Contact name.
        contact: String,
        /// Ramp time, s.
        duration: f64,
    },
    /// Remove a motion task.
    RemoveTask {
        /// Task name.
        task: String,
    },
    /// Append a motion task (lowest priority unless `priority` is given: 0 is the highest).
    AddTask {
        /// The task.
        task: TaskConfig,
        /// Its place in the priority order.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        priority: Option<usize>,
    },
    /// Replace the whole stack.
    SetStack {
        /// The new stack.
        stack: StackConfig,
    },
}

impl ContactConfig {
    /// A 6-row surface contact at a frame, every row supporting, world-axis directions.
    pub fn surface(name: impl Into<String>, frame: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            frame: FrameRef::Named(frame.into()),
            kind: ContactKind::Surface,
            directions: None,
            normal: None,
            force_control: Vec::new(),
            force_gains: None,
            limits: ContactLimits::default(),
        }
    }
}

impl TaskConfig {
    /// A COM task on `axes` (e.g. `"xy"`, as [`Axes`] reads it) holding the COM where it is,
    /// critically damped.
    ///
    /// # Panics
    /// If `axes` is not valid [`Axes`]: this is for axes written in the code.
    pub fn com(name: impl Into<String>, axes: &str, kp: f64) -> Self {
        let axes = axes
            .parse()
            .unwrap_or_else(|e| panic!("TaskConfig::com: {e}"));
        Self {
            name: name.into(),
            kind: TaskKind::Com { axes, target: None },
            kp,
            kd: None,
        }
    }

    /// A posture task over all `nv` holding the current configuration, critically damped.
    pub fn posture(name: impl Into<String>, kp: f64) -> Self {
        Self {
            name: name.into(),
            kind: TaskKind::Posture {
                joints_only: false,
                target: None,
            },
            kp,
            kd: None,
        }
    }
}
