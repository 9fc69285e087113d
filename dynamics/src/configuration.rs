//! The configuration manifold: `integrate` (`q ⊕ v`), `difference` (`q₁ ⊖ q₀`), normalisation,
//! and the unit-quaternion rule of a configuration.
//!
//! The free-flyer lives on SE(3) as in Pinocchio: `integrate` is `M(q) · exp6(v)` with the
//! base twist `v` in the base's local frame; `difference` is `log6(M(q₀)⁻¹ · M(q₁))`.
//! The other joints are Euclidean (a continuous joint's angle is not wrapped).

use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::joint::JointModel;
use crate::model::Model;
use crate::spatial::skew;

/// `out = q ⊕ v`: the configuration reached from `q` (nq) by following the velocity `v` (nv)
/// for unit time. For a step of `dt`, pass `v·dt`. `out` may not alias `q`.
pub fn integrate(model: &Model, q: &DVector<f64>, v: &DVector<f64>, out: &mut DVector<f64>) {
    assert_eq!(q.len(), model.nq, "q has the wrong length");
    assert_eq!(v.len(), model.nv, "v has the wrong length");
    assert_eq!(out.len(), model.nq, "out has the wrong length");
    for joint in &model.joints[1..] {
        let (iq, iv) = (joint.idx_q, joint.idx_v);
        match joint.model {
            JointModel::FreeFlyer => {
                let p = Vector3::new(q[iq], q[iq + 1], q[iq + 2]);
                let quat = quat_from_slice(&q.as_slice()[iq + 3..iq + 7]);
                let lin = Vector3::new(v[iv], v[iv + 1], v[iv + 2]);
                let ang = Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]);
                let (dq, dp) = exp6(&lin, &ang);
                let p_new = p + quat * dp;
                let mut q_new = quat.into_inner() * dq.into_inner();
                // Same hemisphere as the input, then renormalise (as Pinocchio does).
                if q_new.coords.dot(&quat.coords) < 0.0 {
                    q_new = -q_new;
                }
                let q_new = q_new.normalize();
                out[iq] = p_new.x;
                out[iq + 1] = p_new.y;
                out[iq + 2] = p_new.z;
                out[iq + 3] = q_new.i;
                out[iq + 4] = q_new.j;
                out[iq + 5] = q_new.k;
                out[iq + 6] = q_new.w;
            }
            _ => out[iq] = q[iq] + v[iv],
        }
    }
}

/// `out = q₁ ⊖ q₀`: the velocity (nv) that [`integrate`]s `q₀` into `q₁` in unit time.
pub fn difference(model: &Model, q0: &DVector<f64>, q1: &DVector<f64>, out: &mut DVector<f64>) {
    assert_eq!(q0.len(), model.nq, "q0 has the wrong length");
    assert_eq!(q1.len(), model.nq, "q1 has the wrong length");
    assert_eq!(out.len(), model.nv, "out has the wrong length");
    for joint in &model.joints[1..] {
        let (iq, iv) = (joint.idx_q, joint.idx_v);
        match joint.model {
            JointModel::FreeFlyer => {
                let p0 = Vector3::new(q0[iq], q0[iq + 1], q0[iq + 2]);
                let p1 = Vector3::new(q1[iq], q1[iq + 1], q1[iq + 2]);
                let r0 = quat_from_slice(&q0.as_slice()[iq + 3..iq + 7]);
                let r1 = quat_from_slice(&q1.as_slice()[iq + 3..iq + 7]);
                let dr = r0.inverse() * r1;
                let dp = r0.inverse() * (p1 - p0);
                let (lin, ang) = log6(&dr, &dp);
                for k in 0..3 {
                    out[iv + k] = lin[k];
                    out[iv + 3 + k] = ang[k];
                }
            }
            _ => out[iv] = q1[iq] - q0[iq],
        }
    }
}

/// Normalises the free-flyer quaternion of `q` in place.
pub fn normalize(model: &Model, q: &mut DVector<f64>) {
    if model.has_free_flyer() {
        let i = model.joints[1].idx_q + 3;
        let n = (q[i].powi(2) + q[i + 1].powi(2) + q[i + 2].powi(2) + q[i + 3].powi(2)).sqrt();
        for k in 0..4 {
            q[i + k] /= n;
        }
    }
}

/// How far from 1 the norm of the free-flyer quaternion of a configuration may be for the
/// controller to take it (a state, an input file): round-off, not an unnormalised quaternion.
pub const UNIT_QUATERNION_TOLERANCE: f64 = 1e-6;

/// The norm of the free-flyer quaternion of `q` (nq values) when it is not 1 within
/// [`UNIT_QUATERNION_TOLERANCE`]; `None` when it is, or when the model has no free flyer. A
/// non-finite quaternion is not caught here: check that `q` is finite first.
pub fn non_unit_base_quaternion(model: &Model, q: &[f64]) -> Option<f64> {
    if !model.has_free_flyer() {
        return None;
    }
    let i = model.joints[1].idx_q + 3;
    let norm = q[i..i + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
    ((norm - 1.0).abs() > UNIT_QUATERNION_TOLERANCE).then_some(norm)
}

fn quat_from_slice(x: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(x[3], x[0], x[1], x[2]))
}

/// `exp6` of the twist `(v, ω)`: the rotation `exp3(ω)` and translation `V(ω)·v` with
/// `V = E + (1 − cos θ)/θ²·[ω]× + (θ − sin θ)/θ³·[ω]×²`, `θ = |ω|`.
fn exp6(v: &Vector3<f64>, w: &Vector3<f64>) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let theta2 = w.norm_squared();
    let theta = theta2.sqrt();
    let (a, b) = if theta < 1e-4 {
        // Taylor series to O(θ⁶), exact to round-off at this size.
        (
            0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0,
            1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0,
        )
    } else {
        (
            (1.0 - theta.cos()) / theta2,
            (theta - theta.sin()) / (theta2 * theta),
        )
    };
    let k = skew(w);
    let vmat = Matrix3::identity() + k * a + k * k * b;
    (UnitQuaternion::from_scaled_axis(*w), vmat * v)
}

/// `log6` of a transform `(R, p)`: the twist `(v, ω)` with `ω = log3(R)` and `v = V(ω)⁻¹·p`,
/// `V⁻¹ = E − ½[ω]× + (1/θ² − (1 + cos θ)/(2θ sin θ))·[ω]×²`.
fn log6(r: &UnitQuaternion<f64>, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let w = r.scaled_axis();
    let theta2 = w.norm_squared();
    let theta = theta2.sqrt();
    let c = if theta < 1e-4 {
        1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0
    } else {
        1.0 / theta2 - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    let k = skew(&w);
    let vinv = Matrix3::identity() - k * 0.5 + k * k * c;
    (vinv * p, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log6_inverts_exp6() {
        for (v, w) in [
            (Vector3::new(0.3, -0.2, 1.0), Vector3::new(0.5, -1.2, 0.7)),
            (
                Vector3::new(0.3, -0.2, 1.0),
                Vector3::new(1e-6, 2e-6, -1e-6),
            ),
            (Vector3::new(-1.0, 0.0, 2.0), Vector3::new(0.0, 0.0, 3.0)),
        ] {
            let (r, p) = exp6(&v, &w);
            let (v2, w2) = log6(&r, &p);
            assert!((v2 - v).norm() < 1e-12, "{v2} vs {v}");
            assert!((w2 - w).norm() < 1e-12);
        }
    }

    #[test]
    fn the_base_quaternion_is_unit_within_the_tolerance() {
        let model = crate::models::coman23();
        let mut q = model.neutral();
        assert_eq!(non_unit_base_quaternion(&model, q.as_slice()), None);
        q[6] = 1.0 + 0.9 * UNIT_QUATERNION_TOLERANCE;
        assert_eq!(non_unit_base_quaternion(&model, q.as_slice()), None);
        q[6] = 2.0;
        assert_eq!(non_unit_base_quaternion(&model, q.as_slice()), Some(2.0));
    }
}
