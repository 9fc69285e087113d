//! The Articulated Body Algorithm: forward dynamics `q̈ = M⁻¹(τ − h)` in O(n).

use nalgebra::{DVector, Vector6};

use crate::data::Data;
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::{ArticulatedInertia, Motion};

/// Forward dynamics: the accelerations `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (nv), stored in `data.ddq`.
///
/// `q` (nq), `v` (nv), `tau` (nv: the generalized forces, zero on the floating base of an
/// unactuated robot). Also fills `data.li_m_i`, `data.o_m_i`, `data.v` and `data.a_gf` (body
/// velocities and accelerations with gravity, in the joint frames).
///
/// - Pass 1 (forward): velocities `v_i = λ_m_i⁻¹·v_λ + S_i q̇_i`, bias accelerations
///   `c_i = v_i ×ₘ S_i q̇_i`, articulated inertias `IA_i = I_i` and bias forces
///   `pA_i = v_i ×* I_i v_i`.
/// - Pass 2 (backward): `U_i = IA_i S_i` (a column of `IA_i` for a joint about a frame axis),
///   `D_i = S_iᵀ U_i`, `u_i = τ_i − S_iᵀ pA_i`; the parent receives `Ia = IA_i − U_i D_i⁻¹ U_iᵀ`
///   and `pa = pA_i + Ia c_i + U_i D_i⁻¹ u_i`, expressed in its frame by `λ_m_i` (the
///   structured `X*·Ia·X⁻¹` of [`ArticulatedInertia::transformed`]).
/// - Pass 3 (forward, `a_0 = −g`): `a'_i = λ_m_i⁻¹ a_λ + c_i`,
///   `q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)`, `a_i = a'_i + S_i q̈_i`; the free-flyer root solves
///   `IA_1 (a'_1 + q̈_1) + pA_1 = τ_1`.
///
/// (Featherstone, *Rigid Body Dynamics Algorithms*, 7.3.)
///
/// Everything stays in the joint frames, where inertias are of the size of the bodies: the
/// world-frame variant (no change of frame, but lever arms of the size of the robot) lost two
/// digits of accuracy on the free-flyer humanoids of the tests.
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
    let (q, v, tau) = (q.as_slice(), v.as_slice(), tau.as_slice());
    // Pass 1.
    data.v[0] = Motion::zero();
    for i in 1..nj {
        place_joint(model, data, i, q);
        let joint = &model.joints[i];
        let v_j = joint.model.motion(&v[joint.idx_v..]);
        let vi = data.li_m_i[i].act_inv_motion(&data.v[joint.parent]) + v_j;
        data.v[i] = vi;
        data.c[i] = vi.cross_motion(&v_j);
        let inertia = &model.inertias[i];
        data.yaba[i] = ArticulatedInertia::from_rigid(inertia);
        data.pa[i] = vi.cross_force(&inertia.mul_motion(&vi));
    }
    // Pass 2.
    for i in (1..nj).rev() {
        let joint = &model.joints[i];
        if let JointModel::FreeFlyer = joint.model {
            // The root: nothing to pass on; pass 3 solves its 6×6 system.
            continue;
        }
        let mut ia = data.yaba[i];
        let u = joint.model.mul_s(&ia);
        let d_inv = 1.0 / joint.model.s_dot(&u);
        let u_tau = tau[joint.idx_v] - joint.model.s_dot(&data.pa[i]);
        data.u[i] = u;
        data.d_inv[i] = d_inv;
        data.u_tau[i] = u_tau;
        let p = joint.parent;
        if p > 0 {
            ia.sub_outer(&u, d_inv);
            let pa = data.pa[i] + ia.mul_motion(&data.c[i]) + u * (u_tau * d_inv);
            let li = &data.li_m_i[i];
            let ia_p = ia.transformed(li);
            let pa_p = li.act_force(&pa);
            data.yaba[p] += ia_p;
            data.pa[p] += pa_p;
        }
    }
    // Pass 3.
    data.a_gf[0] = model.gravity * -1.0;
    for i in 1..nj {
        let joint = &model.joints[i];
        let a_in = data.li_m_i[i].act_inv_motion(&data.a_gf[joint.parent]) + data.c[i];
        match joint.model {
            JointModel::FreeFlyer => {
                let y = data.yaba[i].matrix();
                let rhs: Vector6<f64> =
                    Vector6::from_column_slice(&tau[joint.idx_v..joint.idx_v + 6])
                        - data.pa[i].to_vector()
                        - y * a_in.to_vector();
                let qdd = y
                    .cholesky()
                    .map(|c| c.solve(&rhs))
                    .unwrap_or_else(|| Vector6::repeat(f64::NAN));
                data.ddq.fixed_rows_mut::<6>(joint.idx_v).copy_from(&qdd);
                data.a_gf[i] = a_in + Motion::from_vector(&qdd);
            }
            m => {
                let qdd = data.d_inv[i] * (data.u_tau[i] - a_in.dot(&data.u[i]));
                data.ddq[joint.idx_v] = qdd;
                data.a_gf[i] = a_in + m.motion(&[qdd]);
            }
        }
    }
    &data.ddq
}
