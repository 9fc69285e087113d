//! Frames: placements, velocities, classical accelerations and Jacobians.

use nalgebra::{DMatrix, DVector, Vector3};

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
        let joint = &model.joints[i];
        let o_m_i = &data.o_m_i[i];
        match joint.model.axis_motion() {
            Some(s) => set_column(&mut data.j, joint.idx_v, &o_m_i.act_motion(&s)),
            None => {
                for k in 0..6 {
                    let mut s = Motion::zero();
                    if k < 3 {
                        s.linear[k] = 1.0;
                    } else {
                        s.angular[k - 3] = 1.0;
                    }
                    set_column(&mut data.j, joint.idx_v + k, &o_m_i.act_motion(&s));
                }
            }
        }
    }
}

#[inline]
fn set_column(j: &mut DMatrix<f64>, col: usize, m: &Motion) {
    let mut c = j.column_mut(col);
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
    out.fill(0.0);
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.parent].compose(&f.placement);
    let p = o_m_f.translation;
    let rt = o_m_f.rotation.transpose();
    let mut k = f.parent;
    while k > 0 {
        let joint = &model.joints[k];
        let nv = match joint.model {
            JointModel::FreeFlyer => 6,
            _ => 1,
        };
        for c in joint.idx_v..joint.idx_v + nv {
            let col = data.j.column(c);
            let lin = Vector3::new(col[0], col[1], col[2]);
            let ang = Vector3::new(col[3], col[4], col[5]);
            let (l, a) = match rf {
                ReferenceFrame::World => (lin, ang),
                ReferenceFrame::LocalWorldAligned => (lin + ang.cross(&p), ang),
                ReferenceFrame::Local => (rt * (lin + ang.cross(&p)), rt * ang),
            };
            let mut o = out.column_mut(c);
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
