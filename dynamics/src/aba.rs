//! The Articulated Body Algorithm: forward dynamics `q̈ = M⁻¹(τ − h)` in O(n).

use nalgebra::{DVector, Matrix6, Vector6};

use crate::data::Data;
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::Motion;

/// Forward dynamics: the accelerations `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (nv), stored in `data.ddq`.
///
/// `q` (nq), `v` (nv), `tau` (nv: the generalized forces, zero on the floating base of an
/// unactuated robot). Also fills `data.li_m_i`, `data.o_m_i`, `data.v`.
///
/// Pass 1 (forward): velocities, bias accelerations `c_i = v_i ×ₘ S_i q̇_i`, articulated
/// inertias `IA_i = I_i` and bias forces `pA_i = v_i ×* I_i v_i`. Pass 2 (backward):
/// `U_i = IA_i S_i`, `D_i = S_iᵀ U_i`, `u_i = τ_i − S_iᵀ pA_i`, and the parent receives
/// `Ia = IA_i − U_i D_i⁻¹ U_iᵀ`, `pa = pA_i + Ia c_i + U_i D_i⁻¹ u_i` (transformed by `λ_m_i`).
/// Pass 3 (forward, `a_0 = −g`): `a'_i = λ_m_i⁻¹ a_λ + c_i`, `q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)`,
/// `a_i = a'_i + S_i q̈_i` (Featherstone, *Rigid Body Dynamics Algorithms*, 7.3).
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> &'d DVector<f64> {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    check_len("tau", tau, model.nv);
    let nj = model.njoints();
    // Pass 1.
    for i in 1..nj {
        place_joint(model, data, i, q.as_slice());
        let joint = &model.joints[i];
        let v_j = joint.model.motion(&v.as_slice()[joint.idx_v..]);
        let vi = data.li_m_i[i].act_inv_motion(&data.v[joint.parent]) + v_j;
        data.v[i] = vi;
        data.c[i] = vi.cross_motion(&v_j);
        let inertia = &model.inertias[i];
        data.yaba[i] = inertia.matrix();
        data.pa[i] = vi.cross_force(&inertia.mul_motion(&vi)).to_vector();
    }
    // Pass 2.
    for i in (1..nj).rev() {
        let joint = &model.joints[i];
        match joint.model {
            JointModel::FreeFlyer => {
                // The root: nothing to pass on; pass 3 solves its 6×6 system.
            }
            m => {
                let s = m.axis_motion().expect("1-DoF joint").to_vector();
                let u = data.yaba[i] * s;
                let d = s.dot(&u);
                let d_inv = 1.0 / d;
                let u_tau = tau[joint.idx_v] - s.dot(&data.pa[i]);
                data.u[i] = u;
                data.d_inv[i] = d_inv;
                data.u_tau[i] = u_tau;
                let p = joint.parent;
                if p > 0 {
                    let ia: Matrix6<f64> = data.yaba[i] - u * u.transpose() * d_inv;
                    let c = data.c[i].to_vector();
                    let pa: Vector6<f64> = data.pa[i] + ia * c + u * (u_tau * d_inv);
                    let x = data.li_m_i[i].act_inv_motion_matrix();
                    let xt = x.transpose();
                    data.yaba[p] += xt * ia * x;
                    data.pa[p] += xt * pa;
                }
            }
        }
    }
    // Pass 3.
    data.a_gf[0] = model.gravity * -1.0;
    for i in 1..nj {
        let joint = &model.joints[i];
        let a_in = data.li_m_i[i].act_inv_motion(&data.a_gf[joint.parent]) + data.c[i];
        match joint.model {
            JointModel::FreeFlyer => {
                let rhs: Vector6<f64> =
                    tau.fixed_rows::<6>(joint.idx_v) - data.pa[i] - data.yaba[i] * a_in.to_vector();
                let qdd = data.yaba[i]
                    .cholesky()
                    .map(|c| c.solve(&rhs))
                    .unwrap_or_else(|| Vector6::repeat(f64::NAN));
                data.ddq.fixed_rows_mut::<6>(joint.idx_v).copy_from(&qdd);
                data.a_gf[i] = a_in + Motion::from_vector(&qdd);
            }
            m => {
                let qdd = data.d_inv[i] * (data.u_tau[i] - data.u[i].dot(&a_in.to_vector()));
                data.ddq[joint.idx_v] = qdd;
                data.a_gf[i] = a_in + m.motion(&[qdd]);
            }
        }
    }
    &data.ddq
}
