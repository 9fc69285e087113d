//! The Composite Rigid Body Algorithm: the joint-space inertia matrix `M(q)`.

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::frames::{jacobian_column, set_joint_jacobian_columns};
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::{Force, InertiaMoments};

/// The joint-space inertia matrix `M(q)` (nv × nv, both triangles), stored in `data.m`.
///
/// `q` (nq). Also fills `data.li_m_i`, `data.o_m_i` and the joint Jacobians `data.j`.
///
/// Computed in the world frame (Pinocchio's CRBA, `Convention::WORLD`), where composite
/// inertias add without a change of frame. Forward pass: `o_m_i`, the world-frame motion of
/// each DoF `J_k = o_m_i·S_k` (a column of `data.j`) and each body's inertia in the world `oI_i`.
/// Backward pass, children before parents: the composite inertia `Ic_i = oI_i + Σ_children Ic_c`
/// (moments about the world origin: a sum), the force columns `F_k = Ic_i·J_k` of the joint's
/// DoFs, and for every DoF `r` of the subtree of DoF `k`, `M_rk = M_kr = J_kᵀ·F_r`
/// (Featherstone, *Rigid Body Dynamics Algorithms*, 6.2). For the free-flyer root, whose
/// `J = X(o_m_1)`, `M[0..6, r] = o_m_1⁻¹·F_r` and `M[0..6, 0..6]` is `Ic_1` in the base frame.
///
/// Only the entries of the sparsity pattern are written (`M_rk` with `r` in the subtree of
/// `k` or `k` in the subtree of `r`); the others are structural zeros, left as `Data::new`
/// set them.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &DVector<f64>) -> &'d DMatrix<f64> {
    check_len("q", q, model.nq);
    let nj = model.njoints();
    for i in 1..nj {
        place_joint(model, data, i, q.as_slice());
        set_joint_jacobian_columns(model, data, i);
        let inertia = model.inertias[i].transformed(&data.o_m_i[i]);
        data.ycrb[i] = InertiaMoments::from_inertia(&inertia);
    }
    let nv = model.nv;
    for i in (1..nj).rev() {
        let joint = &model.joints[i];
        let ic = data.ycrb[i];
        match joint.model {
            JointModel::FreeFlyer => write_free_flyer_rows(model, data, i),
            _ => {
                let k = joint.idx_v;
                let jk = jacobian_column(&data.j, k);
                data.crb_f[k] = ic.mul_motion(&jk);
                let m = data.m.as_mut_slice();
                // Column k, rows k .. k + subtree: contiguous in the column-major `M`.
                let end = k + model.nv_subtree[i];
                for r in k..end {
                    let value = jk.dot(&data.crb_f[r]);
                    m[k * nv + r] = value;
                    m[r * nv + k] = value;
                }
            }
        }
        let p = joint.parent;
        if p > 0 {
            data.ycrb[p] += ic;
        }
    }
    &data.m
}

/// The rows (and columns) of the free-flyer root `i`: its 6×6 block, the composite inertia of
/// the whole tree in the base frame, and `M[0..6, r] = o_m_i⁻¹·F_r` for the other DoFs, since
/// the root's `Jᵀ·F` is `F` expressed in the base frame.
fn write_free_flyer_rows(model: &Model, data: &mut Data, i: usize) {
    let nv = model.nv;
    let k0 = model.joints[i].idx_v;
    let o_m_i = data.o_m_i[i];
    let block = data.ycrb[i].transformed(&o_m_i.inverse()).matrix();
    data.m.fixed_view_mut::<6, 6>(k0, k0).copy_from(&block);
    let end = k0 + model.nv_subtree[i];
    let m = data.m.as_mut_slice();
    for r in k0 + 6..end {
        let f: Force = o_m_i.act_inv_force(&data.crb_f[r]);
        let x = f.to_vector();
        m[r * nv + k0..r * nv + k0 + 6].copy_from_slice(x.as_slice());
        for (c, value) in x.iter().enumerate() {
            m[(k0 + c) * nv + r] = *value;
        }
    }
}
