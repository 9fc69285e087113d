//! [`Recorder`]: wire messages in, Rerun log calls out (no Zenoh here).

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use pfc_proto::messages::{decode, DecodeError, Diagnostics, Event, Scene, Trace};
use rerun::{EntityPath, EntityPathPart, RecordingStream, RecordingStreamResult};

use super::contacts::ContactTracker;
use super::robot::{transform, PoseOrLogError, RobotView};
use super::{paths, RecordOptions, RecordSummary};
use pfc_dynamics::spatial::Se3;

/// Which stream a payload came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `<prefix>/scene` ([`Scene`]).
    Scene,
    /// `<prefix>/trace` ([`Trace`]).
    Trace,
    /// `<prefix>/diagnostics` ([`Diagnostics`]).
    Diagnostics,
    /// `<prefix>/events` ([`Event`]).
    Event,
}

impl Kind {
    /// The key suffix of the stream.
    pub fn suffix(self) -> &'static str {
        match self {
            Kind::Scene => pfc_proto::keys::SCENE,
            Kind::Trace => pfc_proto::keys::TRACE,
            Kind::Diagnostics => pfc_proto::keys::DIAGNOSTICS,
            Kind::Event => pfc_proto::keys::EVENTS,
        }
    }
}

/// Warnings printed on stderr before they are only counted (then one in every 1000).
const STDERR_WARNINGS: u64 = 20;
/// Radius of the force arrows' shafts, m.
const ARROW_RADIUS: f32 = 0.006;
/// Largest sim time accepted, s (larger ones, and negative ones, are refused).
const MAX_T: f64 = 1e9;

/// Turns pfc's wire messages into a Rerun recording.
///
/// Each message is logged on the `sim_time` timeline (its `t`, s) and, when it has one, the
/// `step` sequence (its `seq`). A payload that does not decode, or a message that cannot be
/// drawn (a `q` of the wrong length, a time out of range), is counted, reported on stderr
/// and as a warning in `events/warnings`, and skipped: the recording goes on. Nothing in
/// here panics on any input.
pub struct Recorder {
    rec: RecordingStream,
    opts: RecordOptions,
    robot: Option<RobotView>,
    robot_failed: Option<String>,
    summary: RecordSummary,
    warnings: u64,
    contacts: ContactTracker,
    /// Last contact point of each sim sensor (for the target arrows of the controller's
    /// contacts of the same name).
    points: HashMap<String, [f64; 3]>,
    /// Contacts with a target arrow drawn.
    targets: Vec<String>,
    last_pose_t: Option<f64>,
    seen_trace: bool,
    fallback: bool,
    joint_series: usize,
    last_t: f64,
}

impl Recorder {
    /// A recorder writing to `rec`. Logs the world's axes (z up) and, when `opts.robot` is
    /// set, that robot's links at once.
    pub fn new(rec: RecordingStream, opts: RecordOptions) -> Self {
        let mut r = Self {
            rec,
            opts,
            robot: None,
            robot_failed: None,
            summary: RecordSummary::default(),
            warnings: 0,
            contacts: ContactTracker::default(),
            points: HashMap::new(),
            targets: Vec::new(),
            last_pose_t: None,
            seen_trace: false,
            fallback: false,
            joint_series: 0,
            last_t: 0.0,
        };
        // z up, and "forward" along −x: the viewer's default eye looks along it, so it
        // faces the robot (which faces +x), a wall on its right seen at the side.
        let axes = r
            .rec
            .log_static(paths::WORLD, &rerun::ViewCoordinates::BRU());
        r.logged(axes);
        if let Some(name) = r.opts.robot.clone() {
            r.load_robot(&name);
        }
        r
    }

    /// What was recorded so far.
    pub fn summary(&self) -> &RecordSummary {
        &self.summary
    }

    /// The recording stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Whether a robot model is loaded (the 3D view can be drawn).
    pub fn has_robot(&self) -> bool {
        self.robot.is_some()
    }

    /// Decodes a payload of stream `kind` and records it; a payload that does not decode is
    /// reported (see [`Recorder`]) and skipped.
    pub fn handle(&mut self, kind: Kind, payload: &[u8]) {
        fn with<M: pfc_proto::messages::Message>(
            r: &mut Recorder,
            kind: Kind,
            payload: &[u8],
            f: impl FnOnce(&mut Recorder, M),
        ) {
            match decode::<M>(payload) {
                Ok(m) => f(r, m),
                Err(e) => r.malformed(kind, &e, payload.len()),
            }
        }
        match kind {
            Kind::Scene => with(self, kind, payload, |r, m: Scene| r.scene(&m)),
            Kind::Trace => with(self, kind, payload, |r, m: Trace| r.trace(&m)),
            Kind::Diagnostics => with(self, kind, payload, |r, m: Diagnostics| r.diagnostics(&m)),
            Kind::Event => with(self, kind, payload, |r, m: Event| r.event(&m)),
        }
    }

    /// Flushes the recording and returns the summary.
    pub fn finish(self) -> RecordSummary {
        // A sink that cannot take the data (a viewer gone) must not hang the caller.
        let _ = self
            .rec
            .flush_with_timeout(std::time::Duration::from_secs(10));
        self.summary
    }

    // ----------------------------------------------------------------------------------------
    // Messages.

    /// Records a scene: the planes (static), the robot's links (the model named by the scene
    /// unless [`RecordOptions::robot`] overrides it) and a line in the event log.
    pub fn scene(&mut self, s: &Scene) {
        self.summary.scenes += 1;
        for p in &s.planes {
            self.plane(&p.name, p.point, p.normal);
        }
        let robot = self.opts.robot.clone().unwrap_or_else(|| s.robot.clone());
        if self.robot.as_ref().is_none_or(|r| r.name() != robot) {
            self.load_robot(&robot);
        }
        self.rec.reset_time();
        self.rec.set_duration_secs(paths::SIM_TIME, 0.0);
        let text = format!(
            "scene: scenario {}, robot {}, nq {}, {} Hz, {} s, {}, planes {}",
            s.scenario,
            s.robot,
            s.nq,
            s.control_hz,
            s.duration,
            if s.lock_step {
                "lock-step"
            } else {
                "real-time"
            },
            s.planes
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let r = self.rec.log(
            paths::EVENTS_RUN,
            &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO),
        );
        self.logged(r);
    }

    /// Records a sim trace: the robot's pose (at most [`RecordOptions::pose_hz`] per sim
    /// second), the contact points and measured force arrows, the applied torques, the loop
    /// latency and fallback changes.
    pub fn trace(&mut self, m: &Trace) {
        self.summary.traces += 1;
        if !self.at(m.t, Some(m.seq), Kind::Trace) {
            return;
        }
        self.seen_trace = true;
        self.pose(&m.q, m.t, Kind::Trace);
        for c in &m.contacts {
            self.points.insert(c.name.clone(), c.point);
            let base = contact_path(&c.name);
            let color = if c.touching {
                rerun::Color::from_rgb(40, 200, 80)
            } else {
                rerun::Color::from_rgb(150, 150, 150)
            };
            let r = self.rec.log(
                base.clone(),
                &rerun::Points3D::new([f32x3(c.point)])
                    .with_radii([0.012])
                    .with_colors([color]),
            );
            self.logged(r);
            let arrow = c.force.map(|f| f * self.opts.force_scale);
            let r = self.rec.log(
                base.join(&part("measured")),
                &rerun::Arrows3D::from_vectors([f32x3(arrow)])
                    .with_origins([f32x3(c.point)])
                    .with_radii([ARROW_RADIUS])
                    .with_colors([rerun::Color::from_rgb(230, 60, 40)]),
            );
            self.logged(r);
        }
        self.torques(&m.tau);
        if let Some(l) = m.latency_us {
            self.scalar(
                EntityPath::from(vec![
                    part_s(paths::PLOTS),
                    part_s("timing"),
                    part_s("latency_us"),
                ]),
                l,
            );
        }
        let words = self.contacts.touching(&m.contacts);
        for w in words {
            self.text(paths::EVENTS_CONTACTS, w, rerun::TextLogLevel::INFO);
        }
        if m.fallback != self.fallback {
            self.fallback = m.fallback;
            let text = if m.fallback {
                "the sim applies its safe fallback (joint damping): no torque in time"
            } else {
                "the sim applies the service's torques again"
            };
            self.text(paths::EVENTS_RUN, text.into(), rerun::TextLogLevel::WARN);
        }
    }

    /// Records a control step's diagnostics: target and measured force of each
    /// force-controlled row (plots, and target arrows in 3D), the COM and its target, task
    /// errors, compute time, clipped joints, and contact changes as events.
    pub fn diagnostics(&mut self, d: &Diagnostics) {
        self.summary.diagnostics += 1;
        if !self.at(d.t, Some(d.seq), Kind::Diagnostics) {
            return;
        }
        // The robot is posed from the diagnostics until a trace comes (a run without a sim's
        // traces is still drawn). The torque plot is the applied torque, from the traces only:
        // taking the diagnostics' τ until the first trace made its number of samples depend on
        // which of the service's diagnostics and the sim's first trace arrived first (two
        // publishers on two connections), 500 to 502 samples for 500 steps.
        if !self.seen_trace {
            self.pose(&d.q, d.t, Kind::Diagnostics);
        }
        // Force rows.
        let mut arrows: Vec<(String, Vector3<f64>)> = Vec::new();
        for r in d.rows.iter().filter(|r| !r.supporting) {
            let row = EntityPath::from(vec![
                part_s(paths::PLOTS),
                part_s("force"),
                EntityPathPart::new(r.contact.as_str()),
                EntityPathPart::new(format!("row{}", r.row)),
            ]);
            if let Some(target) = r.target {
                self.scalar(row.join(&part("target")), target);
                let dir = Vector3::from(r.direction) * target;
                match arrows.iter_mut().find(|(c, _)| *c == r.contact) {
                    Some((_, v)) => *v += dir,
                    None => arrows.push((r.contact.clone(), dir)),
                }
            }
            if let Some(m) = r.measured {
                self.scalar(row.join(&part("measured")), m);
            }
        }
        for (c, f) in &arrows {
            let Some(&p) = self.points.get(c) else {
                continue;
            };
            let v = f * self.opts.force_scale;
            let r = self.rec.log(
                contact_path(c).join(&part("target")),
                &rerun::Arrows3D::from_vectors([[v.x as f32, v.y as f32, v.z as f32]])
                    .with_origins([f32x3(p)])
                    .with_radii([ARROW_RADIUS])
                    .with_colors([rerun::Color::from_rgb(40, 120, 240)]),
            );
            self.logged(r);
        }
        let gone: Vec<String> = self
            .targets
            .iter()
            .filter(|c| !arrows.iter().any(|(a, _)| a == *c))
            .cloned()
            .collect();
        for c in gone {
            let r = self.rec.log(
                contact_path(&c).join(&part("target")),
                &rerun::Clear::flat(),
            );
            self.logged(r);
        }
        self.targets = arrows.into_iter().map(|(c, _)| c).collect();
        // COM.
        let r = self.rec.log(
            paths::WORLD_COM,
            &rerun::Points3D::new([f32x3(d.com)])
                .with_radii([0.02])
                .with_colors([rerun::Color::from_rgb(250, 200, 0)]),
        );
        self.logged(r);
        let com = |axis: &str| {
            EntityPath::from(vec![
                part_s(paths::PLOTS),
                part_s("com"),
                EntityPathPart::new(axis),
            ])
        };
        // x and y only: the COM tasks are in the ground plane, and the height (ten times
        // larger) would flatten the plot; the 3D view shows it.
        self.scalar(com("x"), d.com[0]);
        self.scalar(com("y"), d.com[1]);
        if let Some(target) = d.com_target {
            let r = self.rec.log(
                paths::WORLD_COM_TARGET,
                &rerun::Points3D::new([f32x3(target)])
                    .with_radii([0.015])
                    .with_colors([rerun::Color::from_rgb(40, 120, 240)]),
            );
            self.logged(r);
            // Just above the ground, which it would otherwise flicker with.
            let ground = [d.com[0], d.com[1], 0.003];
            let r = self.rec.log(
                paths::WORLD_COM_GROUND,
                &rerun::Points3D::new([f32x3(ground)])
                    .with_radii([0.012])
                    .with_colors([rerun::Color::from_rgb(250, 200, 0)]),
            );
            self.logged(r);
            self.scalar(com("x_target"), target[0]);
            self.scalar(com("y_target"), target[1]);
        }
        for t in &d.tasks {
            let p = EntityPath::from(vec![
                part_s(paths::PLOTS),
                part_s("task_error"),
                EntityPathPart::new(t.name.as_str()),
            ]);
            self.scalar(p, t.error);
        }
        let timing = |name: &str| {
            EntityPath::from(vec![
                part_s(paths::PLOTS),
                part_s("timing"),
                EntityPathPart::new(name),
            ])
        };
        self.scalar(timing("compute_us"), d.compute_us);
        self.scalar(
            EntityPath::from(vec![part_s(paths::PLOTS), part_s("clipped")]),
            f64::from(d.clipped),
        );
        if let Some(c) = &d.certificate {
            self.certificate(c);
        }
        for w in self.contacts.rows(&d.rows) {
            self.text(paths::EVENTS_CONTACTS, w, rerun::TextLogLevel::INFO);
        }
    }

    /// Records an event of the run as a line of the event log.
    pub fn event(&mut self, e: &Event) {
        self.summary.events += 1;
        if !self.at(e.t, None, Kind::Event) {
            return;
        }
        let level = if e.text.contains("refused") || e.text.contains("rejected") {
            rerun::TextLogLevel::WARN
        } else {
            rerun::TextLogLevel::INFO
        };
        self.text(
            paths::EVENTS_RUN,
            format!("[{}] {}", e.source, e.text),
            level,
        );
    }

    // ----------------------------------------------------------------------------------------
    // Helpers.

    /// Sets the timelines for a message at `t` (and `seq`), or reports it and returns false.
    fn at(&mut self, t: f64, seq: Option<u64>, kind: Kind) -> bool {
        if !(t.is_finite() && (0.0..=MAX_T).contains(&t)) {
            self.summary.invalid += 1;
            self.warn(format!(
                "{}: sim time {t} out of range, message skipped",
                kind.suffix()
            ));
            return false;
        }
        self.rec.reset_time();
        self.rec.set_duration_secs(paths::SIM_TIME, t);
        if let Some(seq) = seq {
            self.rec
                .set_time_sequence(paths::STEP, i64::try_from(seq).unwrap_or(i64::MAX / 2));
        }
        self.last_t = t;
        self.summary.last_t = Some(self.summary.last_t.map_or(t, |l: f64| l.max(t)));
        true
    }

    fn pose(&mut self, q: &[f64], t: f64, kind: Kind) {
        let Some(robot) = self.robot.as_mut() else {
            return;
        };
        let period = if self.opts.pose_hz > 0.0 {
            1.0 / self.opts.pose_hz
        } else {
            0.0
        };
        // A time going back (a new run) restarts the thinning.
        if let Some(last) = self.last_pose_t {
            if t >= last && t < last + period - 1e-9 {
                return;
            }
        }
        match robot.log_pose(&self.rec, q) {
            Ok(()) => {
                self.last_pose_t = Some(t);
                self.summary.poses += 1;
            }
            Err(PoseOrLogError::Pose(e)) => {
                self.summary.invalid += 1;
                self.warn(format!("{}: {e}: robot not drawn", kind.suffix()));
            }
            Err(PoseOrLogError::Log(e)) => self.log_error(&e),
        }
    }

    fn torques(&mut self, tau: &[f64]) {
        if tau.is_empty() {
            return;
        }
        if self.joint_series != tau.len() {
            // Name the series once per length: joint names when they match the model.
            let names: Vec<String> = match &self.robot {
                Some(r) if r.model().nv.saturating_sub(6) == tau.len() => r.joint_names(),
                _ => (0..tau.len()).map(|k| format!("joint {k}")).collect(),
            };
            let r = self
                .rec
                .log_static(paths::TORQUE, &rerun::SeriesLines::new().with_names(names));
            self.logged(r);
            self.joint_series = tau.len();
        }
        let r = self
            .rec
            .log(paths::TORQUE, &rerun::Scalars::new(tau.iter().copied()));
        self.logged(r);
    }

    pub(super) fn scalar(&mut self, path: EntityPath, x: f64) {
        let r = self.rec.log(path, &rerun::Scalars::single(x));
        self.logged(r);
    }

    fn text(&mut self, path: &str, text: String, level: &str) {
        let r = self
            .rec
            .log(path, &rerun::TextLog::new(text).with_level(level));
        self.logged(r);
    }

    fn plane(&mut self, name: &str, point: [f64; 3], normal: [f64; 3]) {
        let n = Vector3::from(normal);
        let p = Vector3::from(point);
        if !(n.iter().chain(p.iter()).all(|x| x.is_finite()) && n.norm() > 1e-9) {
            self.summary.invalid += 1;
            self.warn(format!(
                "scene: plane '{name}' has an invalid point or normal"
            ));
            return;
        }
        let n = n.normalize();
        // Axes of the drawn slab: `u` up the plane (world z projected on it, or x for the
        // ground) and `w = u × n` (so that (w, u, n) is right-handed); the slab lies in
        // (w, u) with its top face on the plane.
        let ground = n.z.abs() > 0.9;
        let up = if ground { Vector3::x() } else { Vector3::z() };
        let u = (up - n * n.dot(&up)).normalize();
        let w = u.cross(&n);
        let (half, centre) = if ground {
            ([0.6f32, 0.6, 0.005], p - n * 0.005)
        } else {
            // A wall from the ground up, 1 m wide and 0.9 m high around the point.
            let lift = 0.45 - p.dot(&u);
            ([0.5f32, 0.45, 0.005], p + u * lift - n * 0.005)
        };
        let pose = Se3::new(Matrix3::from_columns(&[w, u, n]), centre);
        let path = EntityPath::from(vec![
            part_s(paths::WORLD),
            part_s("planes"),
            EntityPathPart::new(name),
        ]);
        let color = if ground {
            rerun::Color::from_unmultiplied_rgba(190, 185, 170, 255)
        } else {
            rerun::Color::from_unmultiplied_rgba(150, 180, 220, 90)
        };
        let r: RecordingStreamResult<()> = (|| {
            self.rec.log_static(path.clone(), &transform(&pose))?;
            self.rec.log_static(
                path,
                &rerun::Boxes3D::from_half_sizes([half])
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            )
        })();
        self.logged(r);
    }

    fn load_robot(&mut self, name: &str) {
        match RobotView::load(name) {
            Ok(robot) => {
                let r = robot.log_static(&self.rec);
                self.logged(r);
                self.robot = Some(robot);
                self.robot_failed = None;
                self.joint_series = 0;
                self.last_pose_t = None;
            }
            Err(e) => {
                if self.robot_failed.as_deref() != Some(name) {
                    self.warn(format!("{e}: the robot is not drawn"));
                    self.robot_failed = Some(name.to_string());
                }
            }
        }
    }

    fn malformed(&mut self, kind: Kind, e: &DecodeError, len: usize) {
        self.summary.malformed += 1;
        self.warn(format!("{}: {e} ({len} bytes), skipped", kind.suffix()));
    }

    fn logged(&mut self, r: RecordingStreamResult<()>) {
        if let Err(e) = r {
            self.log_error(&e);
        }
    }

    fn log_error(&mut self, e: &rerun::RecordingStreamError) {
        self.summary.log_errors += 1;
        if self.summary.log_errors <= STDERR_WARNINGS {
            eprintln!("pfc record: rerun: {e}");
        }
    }

    /// Reports a problem on stderr (the first few, then one in 1000) and in the recording.
    fn warn(&mut self, text: String) {
        self.warnings += 1;
        if self.warnings <= STDERR_WARNINGS || self.warnings.is_multiple_of(1000) {
            eprintln!("pfc record: warning {}: {text}", self.warnings);
        }
        if self.summary.first_problem.is_none() {
            self.summary.first_problem = Some(text.clone());
        }
        self.rec.reset_time();
        self.rec.set_duration_secs(paths::SIM_TIME, self.last_t);
        let r = self.rec.log(
            paths::EVENTS_WARNINGS,
            &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::WARN),
        );
        if let Err(e) = r {
            self.log_error(&e);
        }
    }
}

fn part(s: &'static str) -> EntityPath {
    EntityPath::from(vec![EntityPathPart::new(s)])
}

fn part_s(s: &'static str) -> EntityPathPart {
    EntityPathPart::new(s)
}

/// `world/contacts/<name>`.
fn contact_path(name: &str) -> EntityPath {
    EntityPath::from(vec![
        part_s(paths::WORLD),
        part_s("contacts"),
        EntityPathPart::new(name),
    ])
}

fn f32x3(x: [f64; 3]) -> [f32; 3] {
    x.map(|v| v as f32)
}
