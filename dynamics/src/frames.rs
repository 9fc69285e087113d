//! Frames: placements, velocities, classical accelerations and Jacobians.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::data::Data;
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// The frame in which a velocity, an acceleration or a Jacobian is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The world frame: spatial quantities taken at the world origin.
    World,
    /// The frame itself: its origin and its axes.
    Local,
    /// The frame's origin with the world's axes (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    LocalWorldAligned,
}

/// Placements of every frame in the world, `data.o_m_f[f] = o_m_i[parent] · i_m_f`.
///
/// Needs `data.o_m_i` (any forward kinematics).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, frame) in model.frames.iter().enumerate() {
        data.o_m_f[k] = data.o_m_i[frame.parent].compose(&frame.placement);
    }
}

/// Placement of frame `frame` in the world (also stored in `data.o_m_f`).
///
/// Needs `data.o_m_i` (any forward kinematics).
pub fn update_frame_placement(model: &Model, data: &mut Data, frame: usize) -> Se3 {
    let f = &model.frames[frame];
    data.o_m_f[frame] = data.o_m_i[f.parent].compose(&f.placement);
    data.o_m_f[frame]
}

/// Spatial velocity of frame `frame` in `rf`.
///
/// Needs [`crate::forward_kinematics_vel`] (or `_acc`).
pub fn frame_velocity(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion {
    let f = &model.frames[frame];
    let local = f.placement.act_inv_motion(&data.v[f.parent]);
    express(local, &data.o_m_i[f.parent].compose(&f.placement), rf)
}

/// Spatial acceleration of frame `frame` in `rf` (the derivative of the spatial velocity, not
/// the acceleration of the frame origin; see [`frame_classical_acceleration`]).
///
/// Needs [`crate::forward_kinematics_acc`].
pub fn frame_acceleration(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion {
    let f = &model.frames[frame];
    let local = f.placement.act_inv_motion(&data.a[f.parent]);
    express(local, &data.o_m_i[f.parent].compose(&f.placement), rf)
}

/// Classical acceleration of frame `frame` in `rf`: the linear part is the acceleration of the
/// frame origin, `ä = a_lin + ω × v_lin` (frame-local `a`, `v`, `ω`), the angular part is the
/// angular acceleration. With `q̈ = 0` in the forward kinematics this is the drift `J̇·q̇`.
///
/// Needs [`crate::forward_kinematics_acc`]. For [`ReferenceFrame::World`] the linear part is the
/// same acceleration of the origin as for `LocalWorldAligned` (Pinocchio's convention).
pub fn frame_classical_acceleration(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
) -> Motion {
    let f = &model.frames[frame];
    let v = f.placement.act_inv_motion(&data.v[f.parent]);
    let a = f.placement.act_inv_motion(&data.a[f.parent]);
    let local = Motion::new(a.linear + v.angular.cross(&v.linear), a.angular);
    match rf {
        ReferenceFrame::Local => local,
        _ => {
            let r = data.o_m_i[f.parent].rotation * f.placement.rotation;
            Motion::new(r * local.linear, r * local.angular)
        }
    }
}

fn express(local: Motion, o_m_f: &Se3, rf: ReferenceFrame) -> Motion {
    match rf {
        ReferenceFrame::Local => local,
        ReferenceFrame::LocalWorldAligned => Motion::new(
            o_m_f.rotation * local.linear,
            o_m_f.rotation * local.angular,
        ),
        ReferenceFrame::World => o_m_f.act_motion(&local),
    }
}

/// World-frame joint Jacobians into `data.j` (6 × nv): column `k` is `o_m_i · S_k`, the
/// spatial motion of DoF `k` expressed in the world (taken at the world origin).
///
/// `q` (nq). Also fills `data.li_m_i` and `data.o_m_i`.
pub fn compute_joint_jacobians<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> &'d DMatrix<f64> {
    check_len("q", q, model.nq);
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
    }
    update_joint_jacobians(model, data);
    &data.j
}

/// World-frame joint Jacobians from the placements already in `data.o_m_i`.
pub fn update_joint_jacobians(model: &Model, data: &mut Data) {
    for i in 1..model.njoints() {
        set_joint_jacobian_columns(model, data, i);
    }
}

/// The columns of joint `i` in `data.j`, from `data.o_m_i[i] = (R, t)`: `o_m_i·S`. For a 1-DoF
/// joint see [`JointModel::world_axis`]; for the free-flyer (`S = E` in the base frame) the
/// 6×6 action matrix `[R, [t]×R; 0, R]`.
#[inline]
pub(crate) fn set_joint_jacobian_columns(model: &Model, data: &mut Data, i: usize) {
    let joint = &model.joints[i];
    let o_m_i = &data.o_m_i[i];
    match joint.model {
        JointModel::FreeFlyer => {
            let (r, t) = (&o_m_i.rotation, &o_m_i.translation);
            for k in 0..3 {
                let axis: Vector3<f64> = r.column(k).into();
                let linear = Motion::new(axis, Vector3::zeros());
                let angular = Motion::new(t.cross(&axis), axis);
                set_column(&mut data.j, joint.idx_v + k, &linear);
                set_column(&mut data.j, joint.idx_v + 3 + k, &angular);
            }
        }
        m => set_column(&mut data.j, joint.idx_v, &m.world_axis(o_m_i)),
    }
}

/// Column `k` of a 6-row Jacobian as a motion (linear rows first).
#[inline]
pub(crate) fn jacobian_column(j: &DMatrix<f64>, k: usize) -> Motion {
    let c = &j.as_slice()[6 * k..6 * k + 6];
    Motion::new(
        Vector3::new(c[0], c[1], c[2]),
        Vector3::new(c[3], c[4], c[5]),
    )
}

#[inline]
fn set_column(j: &mut DMatrix<f64>, col: usize, m: &Motion) {
    let c = &mut j.as_mut_slice()[6 * col..6 * col + 6];
    c[0] = m.linear.x;
    c[1] = m.linear.y;
    c[2] = m.linear.z;
    c[3] = m.angular.x;
    c[4] = m.angular.y;
    c[5] = m.angular.z;
}

/// Jacobian of frame `frame` in `rf` into `out` (6 × nv, linear rows first): `out·q̇` is the
/// frame's spatial velocity in `rf`. Columns of joints that do not move the frame are zero.
///
/// Needs [`compute_joint_jacobians`] (or [`update_joint_jacobians`] after forward kinematics).
/// The world-frame column `(v, ω)` of a DoF that moves the frame becomes `(v + ω × p, ω)` at
/// the frame origin `p` (LOCAL_WORLD_ALIGNED), then `Rᵀ·` both parts for LOCAL.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut DMatrix<f64>,
) {
    assert_eq!(
        out.shape(),
        (6, model.nv),
        "frame Jacobian output must be 6 × nv"
    );
    let f = &model.frames[frame];
    let o_m_p = &data.o_m_i[f.parent];
    let p = o_m_p.act_point(&f.placement.translation);
    let rt = match rf {
        ReferenceFrame::Local => (o_m_p.rotation * f.placement.rotation).transpose(),
        _ => Matrix3::identity(),
    };
    let out = out.as_mut_slice();
    out.fill(0.0);
    let jac = &data.j.as_slice()[..6 * model.nv];
    let mut k = f.parent;
    while k > 0 {
        let joint = &model.joints[k];
        let cols = 6 * joint.idx_v..6 * (joint.idx_v + joint.model.nv());
        for (o, c) in out[cols.clone()]
            .chunks_exact_mut(6)
            .zip(jac[cols].chunks_exact(6))
        {
            let lin = Vector3::new(c[0], c[1], c[2]);
            let ang = Vector3::new(c[3], c[4], c[5]);
            let (l, a) = match rf {
                ReferenceFrame::World => (lin, ang),
                ReferenceFrame::LocalWorldAligned => (lin + ang.cross(&p), ang),
                ReferenceFrame::Local => (rt * (lin + ang.cross(&p)), rt * ang),
            };
            o[0] = l.x;
            o[1] = l.y;
            o[2] = l.z;
            o[3] = a.x;
            o[4] = a.y;
            o[5] = a.z;
        }
        k = joint.parent;
    }
}

/// Convenience: placements, velocities and `J̇·q̇` drifts (`q̈ = 0`) of every body and joint
/// Jacobians in one pass, the inputs a task-space controller needs.
///
/// Fills `data.li_m_i`, `data.o_m_i`, `data.v`, `data.a` (drift), `data.j` and `data.o_m_f`.
pub fn kinematics_for_control(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
        let joint = &model.joints[i];
        let p = joint.parent;
        let v_j = joint.model.motion(&v.as_slice()[joint.idx_v..]);
        let li = data.li_m_i[i];
        data.v[i] = li.act_inv_motion(&data.v[p]) + v_j;
        data.a[i] = li.act_inv_motion(&data.a[p]) + data.v[i].cross_motion(&v_j);
    }
    update_joint_jacobians(model, data);
    update_frame_placements(model, data);
}
