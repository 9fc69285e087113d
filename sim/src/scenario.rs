//! Scenario files: the robot, the environment, the initial state, the controller stack, timed
//! events and the thresholds a run must meet (JSON).
//!
//! The shipped scenarios (`wall`, `switch`, `switch_hard`; on a plant the model does not match,
//! `wall_model_error`, `switch_model_error` and, with sensor noise and delay, `wall_robust`,
//! `switch_robust`) are in `sim/scenarios/` and built in;
//! [`Scenario::load`] takes one of those names or a file path.

use std::collections::BTreeMap;

use nalgebra::{DVector, Vector3};
use pfc_dynamics::{forward_kinematics, Model};
use pfc_proto::config::{ConfigChange, FrameRef, StackConfig, TaskKind};
use serde::{Deserialize, Serialize};

use crate::contact::{ContactParams, ContactPoint, Plane, SensorGroup};
use crate::error::SimError;
use crate::plant::PlantConfig;
use crate::runner::{metric_table, FallConfig};
use crate::simulator::{Simulator, DEFAULT_DT};

/// The shipped scenarios, by name.
pub const BUILT_IN: [(&str, &str); 9] = [
    ("wall", include_str!("../scenarios/wall.json")),
    ("wall_1row", include_str!("../scenarios/wall_1row.json")),
    ("wall_lean", include_str!("../scenarios/wall_lean.json")),
    ("switch", include_str!("../scenarios/switch.json")),
    ("switch_hard", include_str!("../scenarios/switch_hard.json")),
    ("wall_robust", include_str!("../scenarios/wall_robust.json")),
    (
        "switch_robust",
        include_str!("../scenarios/switch_robust.json"),
    ),
    (
        "wall_model_error",
        include_str!("../scenarios/wall_model_error.json"),
    ),
    (
        "switch_model_error",
        include_str!("../scenarios/switch_model_error.json"),
    ),
];

/// A scenario: everything a closed-loop run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (reported in the summary).
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// The controller's robot: `coman23` or a URDF path (relative paths are taken from the
    /// current directory; from the file's folder by [`Scenario::load`]). The simulator runs
    /// it too, unless `plant` says otherwise.
    pub robot: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Control rate, Hz (default 1000).
    #[serde(default = "default_control_hz")]
    pub control_hz: f64,
    /// Integration step, s (default [`DEFAULT_DT`]).
    #[serde(default = "default_dt")]
    pub sim_dt: f64,
    /// Contact spring-damper parameters (default: the paper's).
    #[serde(default)]
    pub contact: PlantContact,
    /// Planes of the environment.
    pub planes: Vec<PlaneConfig>,
    /// Force/torque sensors: one per controller contact, named like it.
    pub sensors: Vec<SensorConfig>,
    /// Contact points of the robot, each in a sensor group.
    pub contact_points: Vec<PointConfig>,
    /// The initial state.
    #[serde(default)]
    pub initial: InitialState,
    /// The controller's initial stack.
    pub stack: StackConfig,
    /// Timed changes, applied at the first control step at or after their time.
    #[serde(default)]
    pub events: Vec<TimedChange>,
    /// What the run is measured on and must meet.
    #[serde(default)]
    pub metrics: MetricsConfig,
    /// How the simulated plant differs from the controller's model (default: not at all; not
    /// written when default).
    #[serde(default, skip_serializing_if = "PlantConfig::is_default")]
    pub plant: PlantConfig,
}

fn default_control_hz() -> f64 {
    1000.0
}

fn default_dt() -> f64 {
    DEFAULT_DT
}

/// Contact parameters in a scenario file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantContact {
    /// Normal stiffness, N/m.
    pub stiffness: f64,
    /// Normal damping, N·s/m.
    pub damping: f64,
    /// Tangential stiffness, N/m.
    pub tangential_stiffness: f64,
    /// Tangential damping, N·s/m.
    pub tangential_damping: f64,
}

impl Default for PlantContact {
    fn default() -> Self {
        let p = ContactParams::default();
        Self {
            stiffness: p.stiffness,
            damping: p.damping,
            tangential_stiffness: p.tangential_stiffness,
            tangential_damping: p.tangential_damping,
        }
    }
}

/// A plane of the environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneConfig {
    /// Name.
    pub name: String,
    /// A point of the plane, m.
    pub point: [f64; 3],
    /// Normal towards the free side.
    pub normal: [f64; 3],
    /// Coulomb friction coefficient.
    pub friction: f64,
}

/// A force/torque sensor (a contact group).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Name: the controller contact it measures.
    pub name: String,
    /// The point moments are taken about (the contact frame).
    pub frame: FrameRef,
    /// The direction of its normal force, for the force-jump metric (default `[0, 0, 1]`).
    #[serde(default = "up")]
    pub normal: [f64; 3],
    /// Whether its points are sole corners (for the corner-force metric).
    #[serde(default)]
    pub sole: bool,
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A contact point of the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointConfig {
    /// The sensor group it belongs to.
    pub sensor: String,
    /// Where it is.
    pub frame: FrameRef,
}

/// The initial state: joint angles by name (others 0), the base placed so that the points of
/// the `stand` sensors rest on the ground at their static penetration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Joint angles, rad.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
    /// Sensors whose points stand on the ground (`z = 0`).
    #[serde(default)]
    pub stand: Vec<String>,
    /// Base position x, y, m.
    #[serde(default)]
    pub base_xy: [f64; 2],
}

/// A timed change of the controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedChange {
    /// When, s.
    pub t: f64,
    /// What.
    pub change: ConfigChange,
}

/// How a run is measured, and the verdict's thresholds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Metrics start after this time (the robot settles onto its contact springs), s.
    pub settle_time: f64,
    /// A force-controlled row enters the force RMSE this long after its ramp ended, s.
    pub force_settle: f64,
    /// The COM task the COM RMSE is computed on (default: the first COM task).
    pub com_task: Option<String>,
    /// Sensors whose normal force jumps are measured (default: all).
    pub jump_sensors: Vec<String>,
    /// Pass thresholds: what any plant running the scenario must meet (the paper's figures,
    /// physical limits). The MuJoCo plant (plants/mujoco) judges by these.
    pub thresholds: Thresholds,
    /// Regression guards: thresholds near what this simulator achieves on the scenario (about
    /// twice the committed figures), which a run of pfc's simulator must meet too. Its
    /// `allow_clipping` is not read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regression: Option<Thresholds>,
    /// Regression guards of a real-time run over Zenoh (a summary whose link was paced on
    /// the wall clock, [`Pacing::RealTime`](crate::pacing::Pacing)), used there instead of
    /// `regression`: near what real time achieves on a 2-core machine (about twice the worst
    /// of 20 runs), for the torques that come late.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub real_time_regression: Option<Thresholds>,
    /// Measure how far the COM leans before a sole corner unloads (the summary's `lean`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lean: Option<LeanConfig>,
    /// When the run counts as a fall and ends (base height, tilt, every support lost; a
    /// numerical failure always does).
    #[serde(default, skip_serializing_if = "FallConfig::is_default")]
    pub fall: FallConfig,
}

/// What `metrics.lean` measures: the COM's horizontal distance from where it is at `from`,
/// until a corner of a supporting sole carries less than `corner_n`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeanConfig {
    /// When the lean starts, s.
    pub from: f64,
    /// The corner force below which the lean has reached its limit, N (default 1).
    #[serde(default = "one_newton")]
    pub corner_n: f64,
}

fn one_newton() -> f64 {
    1.0
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            settle_time: 0.5,
            force_settle: 0.0,
            com_task: None,
            jump_sensors: Vec::new(),
            thresholds: Thresholds::default(),
            regression: None,
            real_time_regression: None,
            lean: None,
            fall: FallConfig::default(),
        }
    }
}

/// A threshold set: limits on the run's figures, each under the key of a limit of the
/// [metric table](crate::runner::metric_table) (absent: not checked), and whether the torque
/// may be clipped. In a scenario file, an object of those keys (a number each, `null` for
/// none) and `allow_clipping`; any other key is refused.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Thresholds {
    /// The limits set, by key.
    limits: BTreeMap<&'static str, f64>,
    /// Whether a torque clipped to the safety limits may be applied (default: no, the
    /// scenario fails on the first, see [`Summary::clipped_steps`](crate::runner::Summary)).
    /// Read from the pass thresholds only.
    pub allow_clipping: bool,
}

impl Thresholds {
    /// The limit set under `key`, if any.
    ///
    /// # Panics
    /// If `key` is no limit of the metric table.
    pub fn get(&self, key: &str) -> Option<f64> {
        let key = known_limit(key);
        self.limits.get(key).copied()
    }

    /// Sets the limit under `key` (`None`: none).
    ///
    /// # Panics
    /// If `key` is no limit of the metric table.
    pub fn set(&mut self, key: &str, limit: Option<f64>) {
        let key = known_limit(key);
        match limit {
            Some(x) => self.limits.insert(key, x),
            None => self.limits.remove(key),
        };
    }

    /// The same set with the limit under `key` at `limit`.
    ///
    /// # Panics
    /// If `key` is no limit of the metric table.
    pub fn with(mut self, key: &str, limit: f64) -> Self {
        self.set(key, Some(limit));
        self
    }
}

/// The metric table's own name for `key`.
fn known_limit(key: &str) -> &'static str {
    match metric_table::limit(key) {
        Some((_, limit)) => limit.key,
        None => panic!("no limit of the metric table is named '{key}'"),
    }
}

/// The limits set, in the metric table's order, then `allow_clipping`.
impl Serialize for Thresholds {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.limits.len() + 1))?;
        for key in metric_table::limit_keys() {
            if let Some(x) = self.limits.get(key) {
                map.serialize_entry(key, x)?;
            }
        }
        map.serialize_entry("allow_clipping", &self.allow_clipping)?;
        map.end()
    }
}

/// The metric table's limit keys and `allow_clipping`, each at most once; any other key is
/// refused, naming the known ones.
impl<'de> Deserialize<'de> for Thresholds {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Thresholds;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("thresholds: an object of limits and allow_clipping")
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Thresholds, A::Error> {
                use serde::de::Error;
                let mut th = Thresholds::default();
                let mut seen: Vec<String> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if seen.contains(&key) {
                        return Err(A::Error::custom(format!("duplicate field `{key}`")));
                    }
                    if key == "allow_clipping" {
                        th.allow_clipping = map.next_value()?;
                    } else if let Some((_, limit)) = metric_table::limit(&key) {
                        if let Some(x) = map.next_value::<Option<f64>>()? {
                            th.limits.insert(limit.key, x);
                        }
                    } else {
                        let known: Vec<String> = metric_table::limit_keys()
                            .chain(["allow_clipping"])
                            .map(|k| format!("`{k}`"))
                            .collect();
                        return Err(A::Error::custom(format!(
                            "unknown field `{key}`, expected one of {}",
                            known.join(", ")
                        )));
                    }
                    seen.push(key);
                }
                Ok(th)
            }
        }
        deserializer.deserialize_map(Visitor)
    }
}

impl Scenario {
    /// A built-in scenario by name, or a scenario file.
    /// A relative robot path in a file is taken from the file's folder.
    pub fn load(name_or_path: &str) -> Result<Self, SimError> {
        if let Some((_, text)) = BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::from_json(text);
        }
        let text = std::fs::read_to_string(name_or_path).map_err(|e| {
            let names: Vec<&str> = BUILT_IN.iter().map(|(n, _)| *n).collect();
            SimError::Scenario(format!(
                "'{name_or_path}' is neither a built-in scenario ({}) nor a readable file: {e}",
                names.join(", ")
            ))
        })?;
        let mut s = Self::from_json(&text)?;
        let dir = std::path::Path::new(name_or_path).parent();
        resolve_robot(&mut s.robot, dir);
        if let Some(robot) = &mut s.plant.robot {
            resolve_robot(robot, dir);
        }
        Ok(s)
    }

    /// The same scenario with the paper's least-norm internal forces: the QP over eq. (2)'s
    /// free part off (`settings.internal_forces.constrained = false`) in its stack and in every
    /// stack its events set.
    pub fn with_least_norm_internal_forces(mut self) -> Self {
        self.stack.settings.internal_forces.constrained = false;
        for e in &mut self.events {
            if let ConfigChange::SetStack { stack } = &mut e.change {
                stack.settings.internal_forces.constrained = false;
            }
        }
        self
    }

    /// Parses and checks a scenario document.
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        let s: Scenario = serde_json::from_str(text)
            .map_err(|e| SimError::Scenario(format!("invalid scenario: {e}")))?;
        s.check()?;
        Ok(s)
    }

    /// The checks [`Scenario::from_json`] makes of a parsed document (sizes, times, the names
    /// its metrics and sensors use).
    pub fn check(&self) -> Result<(), SimError> {
        self.plant.check()?;
        let bad = |why: String| Err(SimError::Scenario(why));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!("duration: {} must be positive", self.duration));
        }
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return bad(format!("control_hz: {} must be positive", self.control_hz));
        }
        let ratio = 1.0 / (self.control_hz * self.sim_dt);
        if !(ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-6) {
            return bad(format!(
                "sim_dt: the control period must be a whole number of sim steps (sim_dt {}, control_hz {})",
                self.sim_dt, self.control_hz
            ));
        }
        for (i, p) in self.contact_points.iter().enumerate() {
            if !self.sensors.iter().any(|s| s.name == p.sensor) {
                return bad(format!(
                    "contact_points[{i}].sensor: the contact point on '{}' names no sensor \
                     ('{}')",
                    p.frame.base_name(),
                    p.sensor
                ));
            }
        }
        for (i, name) in self.initial.stand.iter().enumerate() {
            if !self.sensors.iter().any(|s| &s.name == name) {
                return bad(format!("initial.stand[{i}]: '{name}' is no sensor"));
            }
        }
        for (i, e) in self.events.iter().enumerate() {
            if !e.t.is_finite() || e.t < 0.0 {
                return bad(format!("events[{i}].t: event time {} is not a time", e.t));
            }
        }
        // A metric naming nothing would measure nothing, and its threshold would pass.
        if let Some(name) = &self.metrics.com_task {
            let added = self.events.iter().filter_map(|e| match &e.change {
                ConfigChange::AddTask { task, .. } => Some(&task.name),
                _ => None,
            });
            let mut tasks = self.stack.tasks.iter().map(|t| &t.name).chain(added);
            if !tasks.any(|t| t == name) {
                let names: Vec<&str> = self.stack.tasks.iter().map(|t| t.name.as_str()).collect();
                return bad(format!(
                    "metrics.com_task: '{name}' names no task of the stack or of an event \
                     (the stack's: {})",
                    names.join(", ")
                ));
            }
        }
        for (i, name) in self.metrics.jump_sensors.iter().enumerate() {
            if !self.sensors.iter().any(|s| &s.name == name) {
                let names: Vec<&str> = self.sensors.iter().map(|s| s.name.as_str()).collect();
                return bad(format!(
                    "metrics.jump_sensors[{i}]: '{name}' is no sensor (sensors: {})",
                    names.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// The COM task the COM RMSE is computed on: `metrics.com_task`, else the stack's first
    /// COM task.
    pub fn com_task(&self) -> Option<&str> {
        self.metrics.com_task.as_deref().or_else(|| {
            self.stack
                .tasks
                .iter()
                .find(|t| matches!(t.kind, TaskKind::Com { .. }))
                .map(|t| t.name.as_str())
        })
    }

    /// Sim steps per control period.
    pub fn steps_per_control(&self) -> usize {
        (1.0 / (self.control_hz * self.sim_dt)).round() as usize
    }

    /// The controller's model: the nominal model of `robot` (the simulator's is
    /// [`Scenario::plant_model`]).
    pub fn controller_model(&self) -> Result<Model, SimError> {
        pfc_dynamics::models::load(&self.robot)
            .map_err(|e| SimError::Scenario(format!("robot '{}': {e}", self.robot)))
    }

    /// The plant's model, the one the simulator runs: `plant.robot` (checked to have the
    /// controller's joints, and named like the controller's robot), else `robot`, with
    /// `plant.link_errors` applied.
    pub fn plant_model(&self) -> Result<Model, SimError> {
        let mut model = match &self.plant.robot {
            None => self.controller_model()?,
            Some(robot) => {
                let mut plant = pfc_dynamics::models::load(robot)
                    .map_err(|e| SimError::Scenario(format!("plant.robot '{robot}': {e}")))?;
                let controller = self.controller_model()?;
                check_same_joints(&controller, &plant, robot)?;
                // Named like the controller's robot: the keys and the run request name it.
                plant.name = controller.name;
                plant
            }
        };
        if let Some(errors) = &self.plant.link_errors {
            errors.apply(&mut model);
        }
        Ok(model)
    }

    /// Builds the simulator on the plant's model ([`Scenario::plant_model`]) and the initial
    /// state `(q, v)` (the plant's; the controller starts from it too). The controller's
    /// model is [`Scenario::controller_model`].
    pub fn build(&self) -> Result<(Simulator, DVector<f64>, DVector<f64>), SimError> {
        let model = self.plant_model()?;
        let resolve = |r: &FrameRef| -> Result<pfc_dynamics::FramePoint, SimError> {
            let name = r.base_name();
            let frame = model
                .frame_id(name)
                .ok_or_else(|| SimError::Scenario(format!("the robot has no frame '{name}'")))?;
            let offset = match r {
                FrameRef::Named(_) => Vector3::zeros(),
                FrameRef::Offset { offset, .. } => Vector3::from(*offset),
            };
            Ok(pfc_dynamics::FramePoint { frame, offset })
        };
        let groups = self
            .sensors
            .iter()
            .map(|s| {
                Ok(SensorGroup {
                    name: s.name.clone(),
                    reference: resolve(&s.frame)?,
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let points = self
            .contact_points
            .iter()
            .map(|p| {
                let group = self
                    .sensors
                    .iter()
                    .position(|s| s.name == p.sensor)
                    .expect("checked");
                Ok(ContactPoint {
                    name: p.frame.base_name().to_string(),
                    point: resolve(&p.frame)?,
                    group,
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let planes = self
            .planes
            .iter()
            .map(|p| Plane::new(p.name.clone(), p.point, p.normal, p.friction))
            .collect();
        let c = &self.contact;
        let params = ContactParams {
            stiffness: c.stiffness,
            damping: c.damping,
            tangential_stiffness: c.tangential_stiffness,
            tangential_damping: c.tangential_damping,
        };
        let q = self.initial_configuration(&model, &points, &groups, params.stiffness)?;
        let v = DVector::zeros(model.nv);
        let mut sim = Simulator::new(model, planes, points, groups, params, self.sim_dt)?;
        sim.set_state(&q, &v, 0.0)?;
        Ok((sim, q, v))
    }

    fn initial_configuration(
        &self,
        model: &Model,
        points: &[ContactPoint],
        groups: &[SensorGroup],
        k: f64,
    ) -> Result<DVector<f64>, SimError> {
        let mut q = model.neutral();
        for (name, value) in &self.initial.joints {
            let j = model
                .joint_id(name)
                .ok_or_else(|| SimError::Scenario(format!("the robot has no joint '{name}'")))?;
            if j == 0 || model.joints[j].model.nv() != 1 {
                return Err(SimError::Scenario(format!(
                    "initial.joints: '{name}' is no joint of one degree of freedom (the base is \
                     placed by initial.stand and initial.base_xy)"
                )));
            }
            q[model.joints[j].idx_q] = *value;
        }
        q[0] = self.initial.base_xy[0];
        q[1] = self.initial.base_xy[1];
        if !self.initial.stand.is_empty() {
            let mut data = pfc_dynamics::Data::new(model);
            forward_kinematics(model, &mut data, &q);
            let standing: Vec<&ContactPoint> = points
                .iter()
                .filter(|p| self.initial.stand.contains(&groups[p.group].name))
                .collect();
            if standing.is_empty() {
                return Err(SimError::Scenario(
                    "initial.stand names no sensor with contact points".into(),
                ));
            }
            let lowest = standing
                .iter()
                .map(|p| p.point.placement(model, &data).translation.z)
                .fold(f64::INFINITY, f64::min);
            // Static penetration of the standing points sharing the weight.
            let depth =
                model.total_mass() * pfc_dynamics::STANDARD_GRAVITY / (standing.len() as f64 * k);
            q[2] = -lowest - depth;
        }
        Ok(q)
    }
}

/// A relative robot path (not `coman23`) taken from `dir`.
fn resolve_robot(robot: &mut String, dir: Option<&std::path::Path>) {
    if robot != "coman23" && std::path::Path::new(robot.as_str()).is_relative() {
        if let Some(dir) = dir {
            *robot = dir.join(robot.as_str()).to_string_lossy().into_owned();
        }
    }
}

/// The plant's robot `name` must have the controller's joints: the same names in the same
/// order, with the same sizes.
fn check_same_joints(controller: &Model, plant: &Model, name: &str) -> Result<(), SimError> {
    let joints = |m: &Model| -> Vec<(String, usize, usize)> {
        m.joints
            .iter()
            .skip(1)
            .map(|j| (j.name.clone(), j.idx_q, j.idx_v))
            .collect()
    };
    if controller.nq != plant.nq || controller.nv != plant.nv || joints(controller) != joints(plant)
    {
        let names = |m: &Model| -> Vec<String> {
            m.joints.iter().skip(1).map(|j| j.name.clone()).collect()
        };
        return Err(SimError::Scenario(format!(
            "plant.robot '{name}' has other joints than the controller's robot \
             (nq {} and {}; joints [{}] and [{}])",
            plant.nq,
            controller.nq,
            names(plant).join(", "),
            names(controller).join(", ")
        )));
    }
    Ok(())
}
