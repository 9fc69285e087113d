//! The Composite Rigid Body Algorithm: the joint-space inertia matrix `M(q)`.

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// The joint-space inertia matrix `M(q)` (nv × nv, both triangles), stored in `data.m`.
///
/// `q` (nq). Also fills `data.li_m_i` and `data.o_m_i`. Backward pass over the composite
/// inertias `Ic_i = I_i + Σ_children λ_m_c·Ic_c`: `M_ii = S_iᵀ Ic_i S_i`, and for each ancestor
/// `j` of `i`, `M_ji = S_jᵀ (j_X*_i Ic_i S_i)` (Featherstone, *Rigid Body Dynamics Algorithms*, 6.2).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &DVector<f64>) -> &'d DMatrix<f64> {
    check_len("q", q, model.nq);
    let nj = model.njoints();
    for i in 1..nj {
        place_joint(model, data, i, q.as_slice());
        data.ycrb[i] = model.inertias[i];
    }
    data.m.fill(0.0);
    for i in (1..nj).rev() {
        let joint = &model.joints[i];
        match joint.model {
            JointModel::FreeFlyer => {
                // Root free-flyer: M[0..6, 0..6] is the composite inertia of the whole tree.
                let ic = data.ycrb[i].matrix();
                data.m
                    .fixed_view_mut::<6, 6>(joint.idx_v, joint.idx_v)
                    .copy_from(&ic);
            }
            m => {
                let s = m.axis_motion().expect("1-DoF joint");
                let col = joint.idx_v;
                let mut f = data.ycrb[i].mul_motion(&s);
                data.m[(col, col)] = s.dot(&f);
                let mut k = i;
                while model.joints[k].parent > 0 {
                    f = data.li_m_i[k].act_force(&f);
                    k = model.joints[k].parent;
                    write_ancestor_block(
                        &mut data.m,
                        &model.joints[k].model,
                        model.joints[k].idx_v,
                        col,
                        &f,
                    );
                }
            }
        }
        let p = joint.parent;
        if p > 0 {
            let moved = data.ycrb[i].transformed(&data.li_m_i[i]);
            data.ycrb[p] = data.ycrb[p].combined(&moved);
        }
    }
    &data.m
}

/// `M[j, col] = S_jᵀ f` and its symmetric entry, for ancestor joint `j` of the DoF `col`.
#[inline]
fn write_ancestor_block(
    m: &mut DMatrix<f64>,
    model: &JointModel,
    row: usize,
    col: usize,
    f: &Force,
) {
    match model {
        JointModel::FreeFlyer => {
            let x = f.to_vector();
            for r in 0..6 {
                m[(row + r, col)] = x[r];
                m[(col, row + r)] = x[r];
            }
        }
        jm => {
            let s: Motion = jm.axis_motion().expect("1-DoF joint");
            let value = s.dot(f);
            m[(row, col)] = value;
            m[(col, row)] = value;
        }
    }
}
