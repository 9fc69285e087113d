//! The Recursive Newton-Euler Algorithm: inverse dynamics `τ = M(q)·q̈ + h(q, q̇)`.

use nalgebra::DVector;

use crate::data::Data;
use crate::joint::JointModel;
use crate::kinematics::{check_len, place_joint};
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// Inverse dynamics: the generalized forces `τ = M(q)·q̈ + h(q, q̇)` (nv), stored in `data.tau`.
///
/// `q` (nq), `v` (nv), `a` (nv). Also fills `data.li_m_i`, `data.o_m_i`, `data.v`, `data.a_gf`
/// and `data.f`. Forward pass (local frames, gravity as a fictitious base acceleration
/// `a_0 = −g`): `v_i = λ_m_i⁻¹·v_λ + S_i q̇_i`, `a_i = λ_m_i⁻¹·a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass: `τ_i = S_iᵀ f_i`, `f_λ += λ_m_i · f_i`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> &'d DVector<f64> {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    check_len("a", a, model.nv);
    rnea_forward(model, data, q, v, Some(a), true);
    rnea_backward(model, data);
    &data.tau
}

/// Bias forces `h(q, q̇) = C(q, q̇)·q̇ + g(q)` (nv): RNEA with `q̈ = 0`, stored in `data.nle`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> &'d DVector<f64> {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    rnea_forward(model, data, q, v, None, true);
    rnea_backward(model, data);
    data.nle.copy_from(&data.tau);
    &data.nle
}

/// Generalized gravity `g(q)` (nv): RNEA with `q̇ = q̈ = 0`, stored in `data.g`.
///
/// `q` (nq). Also fills `data.li_m_i` and `data.o_m_i`. Computed in the world frame, where
/// forces on bodies simply add: body `k` carries the wrench `F_k = (m_k·a₀, c_k × m_k·a₀)`
/// (at the world origin, `a₀ = −g`, `c_k` its centre of mass in the world), and
/// `g_i = (o_m_i·S_i)ᵀ · Σ_{k ∈ subtree(i)} F_k` — no velocity, no frame change per body.
pub fn generalized_gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> &'d DVector<f64> {
    check_len("q", q, model.nq);
    let a0 = -model.gravity.linear;
    let nj = model.njoints();
    for i in 1..nj {
        place_joint(model, data, i, q.as_slice());
        let inertia = &model.inertias[i];
        let weight = a0 * inertia.mass;
        let com = data.o_m_i[i].act_point(&inertia.lever);
        data.of[i] = Force::new(weight, com.cross(&weight));
    }
    for i in (1..nj).rev() {
        let joint = &model.joints[i];
        let fi = data.of[i];
        match joint.model {
            JointModel::FreeFlyer => {
                // S = identity in the base frame: the base wrench in the base frame.
                let local = data.o_m_i[i].act_inv_force(&fi).to_vector();
                data.g.fixed_rows_mut::<6>(joint.idx_v).copy_from(&local);
            }
            m => data.g[joint.idx_v] = m.world_axis(&data.o_m_i[i]).dot(&fi),
        }
        if joint.parent > 0 {
            data.of[joint.parent] += fi;
        }
    }
    &data.g
}

/// RNEA without gravity: `M(q)·q̈ + C(q, q̇)·q̇` into `data.tau` (used by the CRBA cross-checks
/// and by controllers that add gravity elsewhere).
pub fn rnea_no_gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> &'d DVector<f64> {
    check_len("q", q, model.nq);
    check_len("v", v, model.nv);
    check_len("a", a, model.nv);
    rnea_forward(model, data, q, v, Some(a), false);
    rnea_backward(model, data);
    &data.tau
}

/// The forward pass: `v_i = λ_m_i⁻¹·v_λ + S_i q̇_i`,
/// `a_i = λ_m_i⁻¹·a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i` (`a_0 = −g` with gravity),
/// `f_i = I_i a_i + v_i ×* I_i v_i`, all in the joint frames. `a = None` stands for `q̈ = 0`.
fn rnea_forward(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: Option<&DVector<f64>>,
    gravity: bool,
) {
    data.v[0] = Motion::zero();
    data.a_gf[0] = if gravity {
        model.gravity * -1.0
    } else {
        Motion::zero()
    };
    for i in 1..model.njoints() {
        place_joint(model, data, i, q.as_slice());
        let joint = &model.joints[i];
        let p = joint.parent;
        let li = &data.li_m_i[i];
        let v_j = joint.model.motion(&v.as_slice()[joint.idx_v..]);
        let vi = li.act_inv_motion(&data.v[p]) + v_j;
        let mut ai = li.act_inv_motion(&data.a_gf[p]) + vi.cross_motion(&v_j);
        if let Some(a) = a {
            ai += joint.model.motion(&a.as_slice()[joint.idx_v..]);
        }
        let inertia = &model.inertias[i];
        let fi = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        data.f[i] = fi;
        data.v[i] = vi;
        data.a_gf[i] = ai;
    }
}

/// The backward pass: `τ_i = S_iᵀ f_i`, `f_λ += λ_m_i · f_i`.
fn rnea_backward(model: &Model, data: &mut Data) {
    for i in (1..model.njoints()).rev() {
        let joint = &model.joints[i];
        let fi = data.f[i];
        match joint.model {
            JointModel::FreeFlyer => {
                let x = fi.to_vector();
                data.tau.fixed_rows_mut::<6>(joint.idx_v).copy_from(&x);
            }
            m => data.tau[joint.idx_v] = m.s_dot(&fi),
        }
        if joint.parent > 0 {
            let fp = data.li_m_i[i].act_force(&fi);
            data.f[joint.parent] += fp;
        }
    }
}
