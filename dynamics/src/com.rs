//! The centre of mass, its velocity, acceleration, Jacobian and drift.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::data::Data;
use crate::frames::update_joint_jacobians;
use crate::kinematics::{check_len, forward_kinematics, forward_kinematics_acc};
use crate::model::Model;

/// Centre of mass `data.com`, its velocity `data.vcom` and acceleration `data.acom` (world).
///
/// `q` (nq), `v` (nv), `a` (nv). With `a = 0`, `data.acom` is the drift `J̇_com·q̇`.
/// Each body adds `m_i·R_i·(a_lin + a_ang × c_i + ω × (v_lin + ω × c_i))`, the classical
/// acceleration of its centre of mass `c_i` (local `v`, `a`).
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Vector3<f64> {
    forward_kinematics_acc(model, data, q, v, a);
    com_from_kinematics(model, data);
    data.com
}

/// Centre of mass, its velocity and acceleration from the body placements, velocities and
/// accelerations already in `data` (after [`crate::forward_kinematics_acc`] or
/// [`crate::kinematics_for_control`], whose `data.a` gives the drift).
pub fn com_from_kinematics(model: &Model, data: &mut Data) {
    let mut mc = Vector3::zeros();
    let mut mv = Vector3::zeros();
    let mut ma = Vector3::zeros();
    let mut mass = 0.0;
    for i in 1..model.njoints() {
        let inertia = &model.inertias[i];
        let m = inertia.mass;
        if m == 0.0 {
            continue;
        }
        let c = &inertia.lever;
        let o = &data.o_m_i[i];
        let (vi, ai) = (&data.v[i], &data.a[i]);
        let v_c = vi.linear + vi.angular.cross(c);
        let a_c = ai.linear + ai.angular.cross(c) + vi.angular.cross(&v_c);
        mc += o.act_point(c) * m;
        mv += o.rotation * v_c * m;
        ma += o.rotation * a_c * m;
        mass += m;
    }
    data.com = mc / mass;
    data.vcom = mv / mass;
    data.acom = ma / mass;
}

/// Jacobian of the centre of mass `data.jcom` (3 × nv), with `data.com` and the joint
/// Jacobians `data.j`.
///
/// `q` (nq). Column `k` of a DoF of joint `j` is `(m_sub(j)·v_k + ω_k × Σ_sub m_i c_i) / m`,
/// where `(v_k, ω_k)` is the world-frame motion of the DoF and the sums run over the subtree.
pub fn jacobian_center_of_mass<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> &'d DMatrix<f64> {
    check_len("q", q, model.nq);
    forward_kinematics(model, data, q);
    update_joint_jacobians(model, data);
    update_com_jacobian(model, data);
    &data.jcom
}

/// The centre of mass and its Jacobian from the placements and joint Jacobians already in
/// `data` (after [`crate::compute_joint_jacobians`] or [`crate::kinematics_for_control`]).
pub fn update_com_jacobian(model: &Model, data: &mut Data) {
    let nj = model.njoints();
    for i in 1..nj {
        let inertia = &model.inertias[i];
        data.sub_mass[i] = inertia.mass;
        data.sub_mc[i] = data.o_m_i[i].act_point(&inertia.lever) * inertia.mass;
    }
    for i in (1..nj).rev() {
        let p = model.joints[i].parent;
        if p > 0 {
            let (m, mc) = (data.sub_mass[i], data.sub_mc[i]);
            data.sub_mass[p] += m;
            data.sub_mc[p] += mc;
        }
    }
    let total = data.mass;
    let mut mc = Vector3::zeros();
    let jac = data.j.as_slice();
    let jcom = data.jcom.as_mut_slice();
    for i in 1..nj {
        let joint = &model.joints[i];
        if joint.parent == 0 {
            mc += data.sub_mc[i];
        }
        let cols = joint.idx_v..joint.idx_v + joint.model.nv();
        let (m, mc_i) = (data.sub_mass[i] / total, data.sub_mc[i] / total);
        for (out, col) in jcom[3 * cols.start..3 * cols.end]
            .chunks_exact_mut(3)
            .zip(jac[6 * cols.start..6 * cols.end].chunks_exact(6))
        {
            let lin = Vector3::new(col[0], col[1], col[2]);
            let ang = Vector3::new(col[3], col[4], col[5]);
            let c = lin * m + ang.cross(&mc_i);
            out.copy_from_slice(c.as_slice());
        }
    }
    data.com = mc / total;
}
