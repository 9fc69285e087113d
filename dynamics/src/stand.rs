//! A standing configuration for a biped: both soles flat on the ground, the torso upright, the
//! centre of mass over the middle of the two soles, knees bent.
//!
//! The pose solves `c(q) = 0` by Gauss–Newton on the velocity space, the free directions of
//! `c` pulled towards a reference `q_ref` (the steps `δq = −J⁺c + (I − J⁺J)·W·(q_ref ⊖ q)`,
//! `W` zero on the base): at convergence `W·(q ⊖ q_ref)` lies in the row space of `J`, the
//! stationarity condition of `min ½‖q ⊖ q_ref‖²_W` subject to `c(q) = 0`. The rows of `c`:
//! - each sole frame flat, facing where it faces at the reference pose:
//!   `log(R_sole·R_flatᵀ) = 0`, `R_flat` the rotation about z by the sole's yaw there (its z
//!   axis must be within 45° of the vertical there), and its rectangle centre at `z = 0`;
//! - the soles' relative position in the plane kept as in `q_ref`, and their midpoint at the
//!   origin;
//! - the base upright: `log R_base = 0`;
//! - the COM over the midpoint: `(c_com − m)_xy = 0`;
//! - without a reference pose of the user's (an SRDF's), the base at `crouch · L` below its
//!   height on straight legs (`L` the hip-to-sole height); `q_ref` then has each knee bent to
//!   the angle that lowers a leg of two equal segments by that much, `2·acos(1 − crouch)`,
//!   towards the side that moves the foot back (against the sole's x axis). The knee is the
//!   middle one of a leg's joints whose axis is the sole's y.
//!
//! ```
//! use pfc_dynamics::{collision, feet, models, stand};
//! let model = models::coman23();
//! let shapes = collision::load_collisions("coman23", &model).unwrap();
//! let found = feet::find_feet(&model, &shapes, &Default::default()).unwrap();
//! let pose = stand::stand(&model, &found, &stand::StandOptions::default()).unwrap();
//! assert!(pose.residual < 1e-9);
//! ```

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::com::update_com_jacobian;
use crate::configuration::{difference, integrate};
use crate::data::Data;
use crate::feet::{Feet, Sole};
use crate::frame_point::FramePoint;
use crate::frames::compute_joint_jacobians;
use crate::joint::JointModel;
use crate::model::Model;

/// How to stand.
#[derive(Clone, Debug, PartialEq)]
pub struct StandOptions {
    /// How far the base is lowered from its height on straight legs, as a fraction of the
    /// leg's length (not used with a `reference`).
    pub crouch: f64,
    /// A reference pose (joint angles by name, others 0; an SRDF's `half_sitting`): the pose
    /// closest to it is taken, its height included.
    pub reference: Option<BTreeMap<String, f64>>,
}

impl Default for StandOptions {
    /// Lowered by 5 % of the leg's length (knees bent about 0.64 rad).
    fn default() -> Self {
        Self {
            crouch: 0.05,
            reference: None,
        }
    }
}

/// A standing configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Standing {
    /// The configuration (base at its height with the soles at `z = 0`).
    pub q: DVector<f64>,
    /// Joint angles by name (every 1-DoF joint; not the universe, joint 0).
    pub joints: BTreeMap<String, f64>,
    /// The base's position in the plane, m.
    pub base_xy: [f64; 2],
    /// The centre of mass, m.
    pub com: Vector3<f64>,
    /// The knee joints bent (empty with a reference pose).
    pub knees: Vec<String>,
    /// The leg's length (hip to sole height on straight legs), m.
    pub leg_length: f64,
    /// `‖c(q)‖∞` at the solution (rad, m).
    pub residual: f64,
}

/// Why no standing pose.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StandError {
    /// A reference names no joint.
    #[error("the reference pose names '{0}', which is no joint of the robot")]
    UnknownJoint(String),
    /// A reference or crouch that is no number.
    #[error("crouch {0} must be in [0, 0.5)")]
    BadCrouch(f64),
    /// No leg joint about the robot's y.
    #[error("the {0} leg has no joint about the robot's y axis, so no knee to bend")]
    NoKnee(&'static str),
    /// No convergence.
    #[error(
        "no standing pose with flat feet: the constraints are left at {residual:.2e} after \
         {iterations} iterations (feet too far apart or too close for the legs?)"
    )]
    NoConvergence {
        /// What is left of the constraints.
        residual: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// A joint outside its limits.
    #[error(
        "the standing pose puts joint '{joint}' at {value:.4} rad, outside its limits \
         [{lower}, {upper}]"
    )]
    Limit {
        /// The joint.
        joint: String,
        /// Its angle.
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// A sole frame whose z axis is not about vertical at the reference pose.
    #[error(
        "the {side} sole frame '{frame}' has its z axis {tilt:.2} rad from the vertical at \
         the reference pose: a sole's normal is its frame's z; pass --{side}-sole with such \
         a frame"
    )]
    SoleNotUp {
        /// Which foot.
        side: &'static str,
        /// The frame.
        frame: String,
        /// The angle of its z axis from the vertical, rad.
        tilt: f64,
    },
    /// A fixed-base model.
    #[error("the robot has no floating base")]
    FixedBase,
}

/// The standing pose of `model` on `feet` (see the module).
pub fn stand(model: &Model, feet: &Feet, opts: &StandOptions) -> Result<Standing, StandError> {
    if !model.has_free_flyer() {
        return Err(StandError::FixedBase);
    }
    let mut q_ref = model.neutral();
    for joint in model.joints.iter().skip(2) {
        if joint.model.nv() == 1 {
            // Inside the limits by 1 % of the range (at most 0.01 rad), so that round-off
            // cannot put a joint that stays at its reference beyond a limit.
            let l = &joint.limits;
            let margin = (0.01 * (l.upper - l.lower)).min(0.01);
            q_ref[joint.idx_q] = 0.0f64.clamp(l.lower + margin, l.upper - margin);
        }
    }
    if let Some(reference) = &opts.reference {
        for (name, value) in reference {
            let j = model
                .joint_id(name)
                .filter(|&j| j > 0 && model.joints[j].model.nv() == 1)
                .ok_or_else(|| StandError::UnknownJoint(name.clone()))?;
            q_ref[model.joints[j].idx_q] = *value;
        }
    }
    let mut data = Data::new(model);
    let centres = feet.both().map(centre_point);
    // Straight legs: the base height that puts the soles at z = 0, and the leg's length.
    compute_joint_jacobians(model, &mut data, &q_ref);
    let z_soles = centres.map(|c| c.placement(model, &data).translation.z);
    let h_straight = -(z_soles[0] + z_soles[1]) / 2.0;
    let mut knees = Vec::new();
    let mut height = None;
    let leg_length;
    if opts.reference.is_none() {
        if !(opts.crouch.is_finite() && (0.0..0.5).contains(&opts.crouch)) {
            return Err(StandError::BadCrouch(opts.crouch));
        }
        let mut lengths = Vec::new();
        for sole in feet.both() {
            let (knee, hip_z, sign) = knee(model, &data, sole)?;
            lengths.push(hip_z - centre_point(sole).placement(model, &data).translation.z);
            let angle = 2.0 * (1.0 - opts.crouch).acos();
            let joint = &model.joints[knee];
            q_ref[joint.idx_q] = (sign * angle).clamp(joint.limits.lower, joint.limits.upper);
            knees.push(joint.name.clone());
        }
        leg_length = (lengths[0] + lengths[1]) / 2.0;
        height = Some(h_straight - opts.crouch * leg_length);
    } else {
        let sole_z = centre_point(&feet.left)
            .placement(model, &data)
            .translation
            .z;
        leg_length = -sole_z;
    }
    let placements = centres.map(|c| c.placement(model, &data));
    let mut flat = [Matrix3::identity(); 2];
    for (k, m) in placements.iter().enumerate() {
        let r = &m.rotation;
        // The sole's normal is its frame's z: it must be about vertical already.
        if r[(2, 2)] < 0.7 {
            return Err(StandError::SoleNotUp {
                side: feet.both()[k].side.name(),
                frame: feet.both()[k].frame_name.clone(),
                tilt: r[(2, 2)].clamp(-1.0, 1.0).acos(),
            });
        }
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        flat[k] = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).matrix();
    }
    let targets = Targets {
        spacing: (placements[1].translation - placements[0].translation).xy(),
        height,
        flat,
    };
    let q = solve(model, &mut data, &centres, &q_ref, &targets)?;
    check_limits(model, &q)?;
    compute_joint_jacobians(model, &mut data, &q);
    update_com_jacobian(model, &mut data);
    let residual = constraints(model, &data, &centres, &q, &targets).0.amax();
    // Every 1-DoF joint: not the universe (joint 0, no DoF of its own) nor the free-flyer.
    let joints = model
        .joints
        .iter()
        .skip(1)
        .filter(|j| j.model.nv() == 1)
        .map(|j| (j.name.clone(), q[j.idx_q]))
        .collect();
    Ok(Standing {
        base_xy: [q[0], q[1]],
        com: data.com,
        joints,
        knees,
        leg_length,
        residual,
        q,
    })
}

/// The sole's rectangle centre as a point of the model.
fn centre_point(sole: &Sole) -> FramePoint {
    FramePoint {
        frame: sole.frame,
        offset: sole.offset + sole.centre(),
    }
}

/// The knee of the leg ending at `sole`: the middle joint about y of its chain, the hip's
/// height (the top joint about y), and the sign of the bend that moves the foot back (against
/// the sole's x axis).
fn knee(model: &Model, data: &Data, sole: &Sole) -> Result<(usize, f64, f64), StandError> {
    let centre = centre_point(sole);
    let sole_axes = centre.placement(model, data).rotation;
    let lateral = sole_axes.column(1).into_owned();
    let mut pitch = Vec::new();
    let mut j = model.frames[sole.frame].parent;
    while j > 1 {
        let joint = &model.joints[j];
        if let JointModel::Revolute { .. } = joint.model {
            let axis = data.j.column(joint.idx_v).fixed_rows::<3>(3).into_owned();
            if axis.dot(&lateral).abs() > 0.9 * axis.norm() {
                pitch.push(j);
            }
        }
        j = joint.parent;
    }
    // `pitch` runs from the foot up to the hip.
    if pitch.is_empty() {
        return Err(StandError::NoKnee(sole.side.name()));
    }
    let hip_z = data.o_m_i[*pitch.last().expect("not empty")].translation.z;
    let knee = pitch[pitch.len() / 2];
    let mut jac = DMatrix::zeros(6, model.nv);
    centre.jacobian(model, data, &mut jac);
    // "Back" is against the sole's x axis (its toes' direction), whatever the base's axes.
    let forward = sole_axes.column(0).into_owned();
    let dx = jac
        .fixed_view::<3, 1>(0, model.joints[knee].idx_v)
        .dot(&forward);
    let l = &model.joints[knee].limits;
    let sign = if dx.abs() > 1e-6 {
        -dx.signum()
    } else if l.upper >= -l.lower {
        1.0
    } else {
        -1.0
    };
    Ok((knee, hip_z, sign))
}

/// What the constraints hold the pose to.
struct Targets {
    /// The right sole's centre minus the left's, in the plane, m.
    spacing: nalgebra::Vector2<f64>,
    /// The base's height, when not taken from a reference pose, m.
    height: Option<f64>,
    /// Each sole frame's rotation standing: its yaw at the reference pose, flat.
    flat: [Matrix3<f64>; 2],
}

/// Gauss–Newton with the nullspace pulled to `q_ref` (see the module).
fn solve(
    model: &Model,
    data: &mut Data,
    centres: &[FramePoint; 2],
    q_ref: &DVector<f64>,
    targets: &Targets,
) -> Result<DVector<f64>, StandError> {
    let mut q = q_ref.clone();
    if let Some(h) = targets.height {
        q[2] = h;
    }
    let mut dq = DVector::zeros(model.nv);
    let mut to_ref = DVector::zeros(model.nv);
    let mut next = q.clone();
    let iterations = 500;
    let mut residual = f64::INFINITY;
    for it in 0..iterations {
        compute_joint_jacobians(model, data, &q);
        update_com_jacobian(model, data);
        let (c, jac) = constraints(model, data, centres, &q, targets);
        residual = c.amax();
        if !residual.is_finite() {
            break;
        }
        let pinv = jac
            .clone()
            .pseudo_inverse(1e-10)
            .expect("the tolerance is positive");
        difference(model, &q, q_ref, &mut to_ref);
        to_ref.rows_mut(0, 6).fill(0.0);
        let free = &to_ref - &pinv * (&jac * &to_ref);
        if residual < 1e-12 && free.amax() < 1e-10 {
            return Ok(q);
        }
        dq.copy_from(&(-&pinv * &c));
        // The pull only once the constraints hold roughly, and fully at the end.
        if residual < 1e-3 && it < iterations - 50 {
            dq += free * 0.5;
        }
        let big = dq.amax();
        if big > 0.2 {
            dq *= 0.2 / big;
        }
        integrate(model, &q, &dq, &mut next);
        std::mem::swap(&mut q, &mut next);
    }
    if residual < 1e-10 {
        return Ok(q);
    }
    Err(StandError::NoConvergence {
        residual,
        iterations,
    })
}

/// `c(q)` and its Jacobian (see the module), from the kinematics and COM Jacobian in `data`.
fn constraints(
    model: &Model,
    data: &Data,
    centres: &[FramePoint; 2],
    q: &DVector<f64>,
    targets: &Targets,
) -> (DVector<f64>, DMatrix<f64>) {
    let height = targets.height;
    let rows = 17 + usize::from(height.is_some());
    let mut c = DVector::zeros(rows);
    let mut jac = DMatrix::zeros(rows, model.nv);
    let mut j6 = [DMatrix::zeros(6, model.nv), DMatrix::zeros(6, model.nv)];
    let mut p = [Vector3::zeros(); 2];
    for k in 0..2 {
        let m = centres[k].placement(model, data);
        centres[k].jacobian(model, data, &mut j6[k]);
        p[k] = m.translation;
        let r = 4 * k;
        c.fixed_rows_mut::<3>(r)
            .copy_from(&log3(&(m.rotation * targets.flat[k].transpose())));
        jac.rows_mut(r, 3).copy_from(&j6[k].rows(3, 3));
        c[r + 3] = m.translation.z;
        jac.row_mut(r + 3).copy_from(&j6[k].row(2));
    }
    let d = (p[1] - p[0]).xy() - targets.spacing;
    let mid = (p[0] + p[1]).xy() / 2.0;
    for a in 0..2 {
        c[8 + a] = d[a];
        jac.row_mut(8 + a).copy_from(&(j6[1].row(a) - j6[0].row(a)));
        c[10 + a] = mid[a];
        jac.row_mut(10 + a)
            .copy_from(&((j6[0].row(a) + j6[1].row(a)) * 0.5));
        c[15 + a] = data.com[a] - mid[a];
        jac.row_mut(15 + a)
            .copy_from(&(data.jcom.row(a) - (j6[0].row(a) + j6[1].row(a)) * 0.5));
    }
    // The base: its rotation (local angular velocity `v[3..6]`, world rate `R·ω`) and height.
    let base = base_rotation(q);
    c.fixed_rows_mut::<3>(12).copy_from(&log3(&base));
    jac.view_mut((12, 3), (3, 3)).copy_from(&base);
    if let Some(h) = height {
        c[17] = q[2] - h;
        jac.view_mut((17, 0), (1, 3)).copy_from(&base.row(2));
    }
    (c, jac)
}

fn base_rotation(q: &DVector<f64>) -> Matrix3<f64> {
    crate::spatial::quaternion_to_matrix([q[3], q[4], q[5], q[6]])
}

/// `log R` as a rotation vector: `θ·u` from `sin θ·u = vee(R − Rᵀ)/2` and `cos θ =
/// (tr R − 1)/2` by `atan2`, exact to round-off near the identity (where `acos` of the trace
/// loses half the digits).
fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = w.norm();
    let theta = s.atan2((r.trace() - 1.0) / 2.0);
    if s < 1e-300 {
        w
    } else {
        w * (theta / s)
    }
}

fn check_limits(model: &Model, q: &DVector<f64>) -> Result<(), StandError> {
    for joint in model.joints.iter().skip(2) {
        if joint.model.nv() != 1 {
            continue;
        }
        let (value, l) = (q[joint.idx_q], &joint.limits);
        if value < l.lower - 1e-12 || value > l.upper + 1e-12 {
            return Err(StandError::Limit {
                joint: joint.name.clone(),
                value,
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    Ok(())
}
