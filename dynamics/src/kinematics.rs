//! Forward kinematics: joint placements, velocities and accelerations.

use nalgebra::DVector;

use crate::data::Data;
use crate::model::Model;

/// Checks the size of an input vector (a programming error if wrong: use the validating
/// wrappers of the callers for untrusted input).
#[inline]
pub(crate) fn check_len(what: &str, x: &DVector<f64>, n: usize) {
    assert_eq!(
        x.len(),
        n,
        "{what} has length {}, the model needs {n}",
        x.len()
    );
}

/// `λ(i)_m_i = λ(i)_m_j · M_J(q_i)` and `o_m_i = o_m_λ(i) · λ(i)_m_i` for joint `i`
/// (`o_m_i = λ(i)_m_i` under the universe, whose placement is the identity).
#[inline]
pub(crate) fn place_joint(model: &Model, data: &mut Data, i: usize, q: &[f64]) {
    let joint = &model.joints[i];
    let li_m_i = joint.model.placed(&joint.placement, &q[joint.idx_q..]);
    data.li_m_i[i] = li_m_i;
    data.o_m_i[i] = if joint.parent == 0 {
        li_m_i
    } else {
        data.o_m_i[joint.parent].compose(&li_m_i)
    };
}

/// Placements of every joint frame: `data.li_m_i`, `data.o_m_i`.
///
/// `q`: configuration (nq).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    check_len("q", q, model.nq);
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
    }
}

/// Placements and body velocities: `data.li_m_i`, `data.o_m_i`, `data.v` (local frames).
///
/// `v_i = λ(i)_m_i⁻¹ · v_λ(i) + S_i·q̇_i`.
pub fn forward_kinematics_vel(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
        let joint = &model.joints[i];
        let v_j = joint.model.motion(&v.as_slice()[joint.idx_v..]);
        data.v[i] = data.li_m_i[i].act_inv_motion(&data.v[joint.parent]) + v_j;
    }
}

/// Placements, body velocities and accelerations (without gravity): `data.li_m_i`,
/// `data.o_m_i`, `data.v`, `data.a`, all local.
///
/// `a_i = λ(i)_m_i⁻¹ · a_λ(i) + S_i·q̈_i + v_i ×ₘ (S_i·q̇_i)`.
/// With `a = 0`, `data.a` holds the drift terms `J̇·q̇` of every body.
pub fn forward_kinematics_acc(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    check_len("a", a, model.nv);
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
        let joint = &model.joints[i];
        let p = joint.parent;
        let v_j = joint.model.motion(&v.as_slice()[joint.idx_v..]);
        let a_j = joint.model.motion(&a.as_slice()[joint.idx_v..]);
        let li = data.li_m_i[i];
        data.v[i] = li.act_inv_motion(&data.v[p]) + v_j;
        data.a[i] = li.act_inv_motion(&data.a[p]) + a_j + data.v[i].cross_motion(&v_j);
    }
}
