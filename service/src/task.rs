//! Motion tasks: `J·q̈ = ẍ* − J̇·q̇` with `ẍ* = ẍ_ref + Kd·(ẋ_ref − ẋ) + Kp·(x_ref − x)`.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use pfc_dynamics::spatial::rpy_to_matrix;
use pfc_dynamics::{Data, Model};
use pfc_proto::config::{Axes, FrameRef, TaskConfig, TaskKind};

use crate::controller::validate::{check_gain, finite};
use crate::error::ControlError;
use crate::frame_point::FramePoint;
use crate::trajectory::{MinJerk, MinJerk3, RotationRamp};

/// What a task controls, with its reference trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskSpec {
    /// The centre of mass along the selected world axes.
    Com {
        /// The controlled axes.
        axes: Axes,
        /// Reference position trajectory.
        reference: MinJerk3,
    },
    /// Position and orientation rows of a frame point (world axes).
    Frame {
        /// The point.
        point: FramePoint,
        /// Controlled rows: x, y, z, rx, ry, rz.
        rows: [bool; 6],
        /// Reference position trajectory.
        position: MinJerk3,
        /// Reference orientation trajectory.
        orientation: RotationRamp,
    },
    /// The joint posture (joints only), or the whole configuration (`nv` rows, the base pose
    /// included).
    Posture {
        /// Only the `n` joints.
        joints_only: bool,
        /// Reference of each joint.
        joints: Vec<MinJerk>,
        /// Base configuration to hold (7 values), for the `nv`-row posture.
        base: [f64; 7],
    },
}

/// One motion task of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Unique name.
    pub name: String,
    /// What it controls.
    pub spec: TaskSpec,
    /// `Kp` trajectory (1/s²).
    pub kp: MinJerk,
    /// `Kd` trajectory (1/s).
    pub kd: MinJerk,
}

/// Checks task gains: finite, non-negative, within `max_kp`.
pub fn check_gains(
    task: &str,
    kp: f64,
    kd: Option<f64>,
    max_kp: f64,
) -> Result<(f64, f64), ControlError> {
    let kd = kd.unwrap_or(2.0 * kp.max(0.0).sqrt());
    check_gain(format!("kp of task '{task}'"), kp, max_kp, "max_kp")?;
    check_gain(
        format!("kd of task '{task}'"),
        kd,
        2.0 * max_kp.sqrt(),
        "max_kp (Kd ≤ 2·√max_kp)",
    )?;
    Ok((kp, kd))
}

fn parse_rows(task: &str, rows: &str) -> Result<[bool; 6], ControlError> {
    let mut out = [false; 6];
    for token in rows.split([' ', ',']).filter(|s| !s.is_empty()) {
        let mut chars = token.chars();
        match (token.starts_with('r'), token.len()) {
            (true, 2) => {
                chars.next();
                let k = "xyz"
                    .find(chars.next().unwrap())
                    .ok_or_else(|| bad_rows(task, rows))?;
                out[3 + k] = true;
            }
            _ => {
                for ch in token.chars() {
                    let k = "xyz".find(ch).ok_or_else(|| bad_rows(task, rows))?;
                    out[k] = true;
                }
            }
        }
    }
    if out == [false; 6] {
        return Err(bad_rows(task, rows));
    }
    Ok(out)
}

/// The spec of a COM task on `axes` of task `name` (`target`: the COM now where absent).
fn com_spec(
    data: &Data,
    name: &str,
    axes: Axes,
    target: Option<&[f64; 3]>,
) -> Result<TaskSpec, ControlError> {
    let now = [data.com.x, data.com.y, data.com.z];
    let target = match target {
        Some(t) => {
            finite(t, &format!("the target of task '{name}'"))?;
            let on = axes.mask();
            let mut x = now;
            for k in 0..3 {
                if on[k] {
                    x[k] = t[k];
                }
            }
            x
        }
        None => now,
    };
    Ok(TaskSpec::Com {
        axes,
        reference: MinJerk3::hold(target),
    })
}

/// The spec of a frame task of task `name` (`position`, `rpy`: the pose now where absent).
fn frame_spec(
    model: &Model,
    data: &Data,
    name: &str,
    frame: &FrameRef,
    rows: &str,
    position: Option<&[f64; 3]>,
    rpy: Option<&[f64; 3]>,
) -> Result<TaskSpec, ControlError> {
    let point = crate::frame_point::resolve(model, frame)?;
    let rows = parse_rows(name, rows)?;
    let pose = point.placement(model, data);
    let p = match position {
        Some(p) => {
            finite(p, &format!("the position of task '{name}'"))?;
            *p
        }
        None => pose.translation.into(),
    };
    let r = match rpy {
        Some(a) => {
            finite(a, &format!("the orientation of task '{name}'"))?;
            rpy_to_matrix(*a)
        }
        None => pose.rotation,
    };
    Ok(TaskSpec::Frame {
        point,
        rows,
        position: MinJerk3::hold(p),
        orientation: RotationRamp::hold(r),
    })
}

/// The spec of a posture task of task `name` (`target`: the posture `q` now where absent).
fn posture_spec(
    model: &Model,
    q: &DVector<f64>,
    name: &str,
    joints_only: bool,
    target: Option<&Vec<f64>>,
) -> Result<TaskSpec, ControlError> {
    let n = model.nv - 6;
    let now: Vec<f64> = q.as_slice()[7..].to_vec();
    let target = match target {
        Some(t) if t.len() != n => {
            return Err(ControlError::WrongDimension {
                what: format!("target of task '{name}'"),
                expected: n,
                got: t.len(),
            })
        }
        Some(t) => {
            finite(t, &format!("the target of task '{name}'"))?;
            t.clone()
        }
        None => now,
    };
    let mut base = [0.0; 7];
    base.copy_from_slice(&q.as_slice()[..7]);
    Ok(TaskSpec::Posture {
        joints_only,
        joints: target.into_iter().map(MinJerk::hold).collect(),
        base,
    })
}

fn bad_rows(task: &str, rows: &str) -> ControlError {
    ControlError::Invalid {
        what: format!("rows of task '{task}'"),
        why: format!("'{rows}': use position axes \"xyz\" and/or orientation rows \"rx ry rz\""),
    }
}

impl Task {
    /// Builds a task from its configuration; missing targets are taken from the current
    /// state (`data` after [`pfc_dynamics::kinematics_for_control`] and
    /// [`pfc_dynamics::update_com_jacobian`] at configuration `q`).
    pub fn from_config(
        model: &Model,
        data: &Data,
        q: &DVector<f64>,
        c: &TaskConfig,
        max_kp: f64,
    ) -> Result<Self, ControlError> {
        if c.name.is_empty() {
            return Err(ControlError::Invalid {
                what: "task".into(),
                why: "empty name".into(),
            });
        }
        let (kp, kd) = check_gains(&c.name, c.kp, c.kd, max_kp)?;
        let spec = match &c.kind {
            TaskKind::Com { axes, target } => com_spec(data, &c.name, *axes, target.as_ref())?,
            TaskKind::Frame {
                frame,
                rows,
                position,
                rpy,
            } => frame_spec(
                model,
                data,
                &c.name,
                frame,
                rows,
                position.as_ref(),
                rpy.as_ref(),
            )?,
            TaskKind::Posture {
                joints_only,
                target,
            } => posture_spec(model, q, &c.name, *joints_only, target.as_ref())?,
        };
        Ok(Self {
            name: c.name.clone(),
            spec,
            kp: MinJerk::hold(kp),
            kd: MinJerk::hold(kd),
        })
    }

    /// A task holding a frame point's current pose, all 6 rows (or the 3 position rows).
    pub fn hold_pose(
        name: String,
        model: &Model,
        data: &Data,
        point: FramePoint,
        orientation: bool,
        kp: f64,
    ) -> Self {
        let pose = point.placement(model, data);
        let rows = if orientation {
            [true; 6]
        } else {
            [true, true, true, false, false, false]
        };
        Self {
            name,
            spec: TaskSpec::Frame {
                point,
                rows,
                position: MinJerk3::hold(pose.translation.into()),
                orientation: RotationRamp::hold(pose.rotation),
            },
            kp: MinJerk::hold(kp),
            kd: MinJerk::hold(2.0 * kp.sqrt()),
        }
    }

    /// Number of rows of this task.
    pub fn dim(&self, model: &Model) -> usize {
        match &self.spec {
            TaskSpec::Com { axes, .. } => axes.count(),
            TaskSpec::Frame { rows, .. } => rows.iter().filter(|a| **a).count(),
            TaskSpec::Posture {
                joints_only: true, ..
            } => model.nv - 6,
            TaskSpec::Posture {
                joints_only: false, ..
            } => model.nv,
        }
    }

    /// Fills this task's rows: `j` (dim × nv, starting at row 0) and `rhs = ẍ* − J̇·q̇` (dim),
    /// and returns the norm of the position error `x_ref − x`.
    ///
    /// Needs `data` after [`pfc_dynamics::kinematics_for_control`],
    /// [`pfc_dynamics::update_com_jacobian`] and [`pfc_dynamics::com_from_kinematics`];
    /// `jac` is a 6 × nv scratch matrix.
    #[allow(clippy::too_many_arguments)]
    pub fn fill(
        &self,
        t: f64,
        model: &Model,
        data: &Data,
        q: &DVector<f64>,
        v: &DVector<f64>,
        jac: &mut DMatrix<f64>,
        j: &mut DMatrix<f64>,
        rhs: &mut [f64],
    ) -> f64 {
        let gains = (self.kp.sample(t).x, self.kd.sample(t).x);
        match &self.spec {
            TaskSpec::Com { axes, reference } => {
                fill_com(*axes, reference, t, gains, model.nv, data, j, rhs)
            }
            TaskSpec::Frame {
                point,
                rows,
                position,
                orientation,
            } => {
                let refs = (position, orientation);
                fill_frame(point, rows, refs, t, gains, model, data, jac, j, rhs)
            }
            TaskSpec::Posture {
                joints_only,
                joints,
                base,
            } => fill_posture(*joints_only, joints, base, t, gains, model.nv, q, v, j, rhs),
        }
    }
}

/// The rows of a COM task (see [`Task::fill`]).
#[allow(clippy::too_many_arguments)]
fn fill_com(
    axes: Axes,
    reference: &MinJerk3,
    t: f64,
    (kp, kd): (f64, f64),
    nv: usize,
    data: &Data,
    j: &mut DMatrix<f64>,
    rhs: &mut [f64],
) -> f64 {
    let r = reference.sample(t);
    let on = axes.mask();
    let mut row = 0;
    let mut err2 = 0.0;
    for k in 0..3 {
        if !on[k] {
            continue;
        }
        for c in 0..nv {
            j[(row, c)] = data.jcom[(k, c)];
        }
        let e = r[k].x - data.com[k];
        err2 += e * e;
        rhs[row] = r[k].ddx + kd * (r[k].dx - data.vcom[k]) + kp * e - data.acom[k];
        row += 1;
    }
    err2.sqrt()
}

/// The rows of a frame task (see [`Task::fill`]).
#[allow(clippy::too_many_arguments)]
fn fill_frame(
    point: &FramePoint,
    rows: &[bool; 6],
    (position, orientation): (&MinJerk3, &RotationRamp),
    t: f64,
    (kp, kd): (f64, f64),
    model: &Model,
    data: &Data,
    jac: &mut DMatrix<f64>,
    j: &mut DMatrix<f64>,
    rhs: &mut [f64],
) -> f64 {
    let nv = model.nv;
    point.jacobian(model, data, jac);
    let pose = point.placement(model, data);
    let vel = point.velocity(model, data);
    let drift = point.drift(model, data);
    let p = position.sample(t);
    let (r_ref, w_ref, dw_ref) = orientation.sample(t);
    let e_rot = UnitQuaternion::from_matrix(&(r_ref * pose.rotation.transpose())).scaled_axis();
    let mut row = 0;
    let mut err2 = 0.0;
    for k in 0..6 {
        if !rows[k] {
            continue;
        }
        for c in 0..nv {
            j[(row, c)] = jac[(k, c)];
        }
        rhs[row] = if k < 3 {
            let e = p[k].x - pose.translation[k];
            err2 += e * e;
            p[k].ddx + kd * (p[k].dx - vel.linear[k]) + kp * e - drift.linear[k]
        } else {
            let a = k - 3;
            dw_ref[a] + kd * (w_ref[a] - vel.angular[a]) + kp * e_rot[a] - drift.angular[a]
        };
        row += 1;
    }
    err2.sqrt()
}

/// The rows of a posture task (see [`Task::fill`]).
#[allow(clippy::too_many_arguments)]
fn fill_posture(
    joints_only: bool,
    joints: &[MinJerk],
    base: &[f64; 7],
    t: f64,
    (kp, kd): (f64, f64),
    nv: usize,
    q: &DVector<f64>,
    v: &DVector<f64>,
    j: &mut DMatrix<f64>,
    rhs: &mut [f64],
) -> f64 {
    let off = if joints_only { 6 } else { 0 };
    let rows = nv - off;
    for r in 0..rows {
        for c in 0..nv {
            j[(r, c)] = if c == r + off { 1.0 } else { 0.0 };
        }
    }
    let mut err2 = 0.0;
    for (k, reference) in joints.iter().enumerate() {
        let s = reference.sample(t);
        let e = s.x - q[7 + k];
        err2 += e * e;
        rhs[6 - off + k] = s.ddx + kd * (s.dx - v[6 + k]) + kp * e;
    }
    if !joints_only {
        // Base error: the twist from the base pose to the held one (local frame).
        let quat = |x: &[f64]| {
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(x[6], x[3], x[4], x[5]))
        };
        let (r, r_ref) = (quat(&q.as_slice()[..7]), quat(base));
        let dp = r.inverse()
            * (Vector3::new(base[0], base[1], base[2]) - Vector3::new(q[0], q[1], q[2]));
        let dr = (r.inverse() * r_ref).scaled_axis();
        for k in 0..3 {
            rhs[k] = kp * dp[k] - kd * v[k];
            rhs[3 + k] = kp * dr[k] - kd * v[3 + k];
        }
    }
    err2.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_parse() {
        assert_eq!(parse_rows("t", "xyz rx ry rz").unwrap(), [true; 6]);
        assert_eq!(
            parse_rows("t", "z,rz").unwrap(),
            [false, false, true, false, false, true]
        );
        assert!(parse_rows("t", "q").is_err());
    }

    #[test]
    fn gains_are_checked() {
        assert_eq!(check_gains("t", 100.0, None, 1e4).unwrap(), (100.0, 20.0));
        assert!(check_gains("t", -1.0, None, 1e4).is_err());
        assert!(check_gains("t", 1e5, None, 1e4).is_err());
        assert!(check_gains("t", f64::NAN, None, 1e4).is_err());
    }
}
