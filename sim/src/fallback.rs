//! The safe fallback of a real-time run: joint damping `τ_j = −D_j·q̇_j`, each joint's gain
//! capped by its effective inertia so that the damping, computed at a control step and held
//! over the period, is stable.
//!
//! A damping torque held for the control period `T` is explicit in time: a joint whose
//! effective inertia is `1/(M⁻¹)_jj` (the inertia it sees with the rest of the robot free,
//! far smaller than `M_jj` for wrists and ankles) has its velocity multiplied by
//! `1 − D·T·(M⁻¹)_jj` each period, stable only for `D·T·(M⁻¹)_jj < 2`. A uniform `D` that
//! damps the legs makes the light joints diverge. So
//!
//! `D_j = min(D, 1 / (4T·(M⁻¹)_jj))`, at the run's initial configuration `q₀`,
//!
//! which keeps the factor in `[3/4, 1)`, and the torque is clipped to the joint's effort
//! limit.

use nalgebra::DVector;
use pfc_dynamics::{crba, Data, Model};

/// One actuated joint's fallback damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDamping {
    /// The gain `D_j`, N·m·s/rad.
    pub gain: f64,
    /// The torque bound, N·m: the joint's effort limit (infinite without one).
    pub limit: f64,
}

impl JointDamping {
    /// The fallback torque at joint velocity `qd`: `clamp(−D_j·q̇_j, −limit, limit)`.
    pub fn torque(&self, qd: f64) -> f64 {
        (-self.gain * qd).clamp(-self.limit, self.limit)
    }
}

/// The fallback damping of each actuated joint (those after the free-flyer's six velocity
/// coordinates, in order): `D_j = min(D, 1 / (4T·(M⁻¹)_jj))` with `M = M(q₀)` from CRBA,
/// inverted through its Cholesky factor, and the joint's effort limit as the torque bound.
///
/// Allocates (it runs once, when a run starts). `data` is `model`'s workspace.
///
/// # Panics
/// If `M(q₀)` is not positive definite (a model the loader accepted always has one).
pub fn fallback_damping(
    model: &Model,
    data: &mut Data,
    q0: &DVector<f64>,
    damping: f64,
    period: f64,
) -> Vec<JointDamping> {
    let m = crba(model, data, q0).clone();
    let m_inv = m
        .cholesky()
        .map(|c| c.inverse())
        .expect("the mass matrix is positive definite");
    let n = model.nv - 6;
    model.joints[model.joints.len() - n..]
        .iter()
        .enumerate()
        .map(|(k, j)| JointDamping {
            gain: damping.min(1.0 / (4.0 * period * m_inv[(6 + k, 6 + k)])),
            limit: j.limits.effort,
        })
        .collect()
}

/// Writes the fallback torque of each actuated joint into `tau` from the velocity `v`
/// (`v[6..]` are the joints').
pub fn damping_torques(damping: &[JointDamping], v: &DVector<f64>, tau: &mut [f64]) {
    for ((tau, qd), d) in tau.iter_mut().zip(v.iter().skip(6)).zip(damping) {
        *tau = d.torque(*qd);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Against `M⁻¹` from an LU inverse (not the Cholesky the function uses): each gain is
    /// the stated minimum, the per-period factor `1 − D_j·T·(M⁻¹)_jj` is in `[3/4, 1)`, the
    /// cap binds on the light joints at the real-time default (5 N·m·s/rad, 1 kHz) and not on
    /// the heavy ones, and the torque is clipped at the effort limit.
    #[test]
    fn capped_by_effective_inertia() {
        let scenario = Scenario::load("wall").unwrap();
        let (sim, q0, _) = scenario.build().unwrap();
        let model = sim.model();
        let mut data = Data::new(model);
        let (d, period) = (5.0, 1e-3);
        let damping = fallback_damping(model, &mut data, &q0, d, period);
        let n = model.nv - 6;
        assert_eq!(damping.len(), n);
        let m_inv = crba(model, &mut data, &q0).clone().try_inverse().unwrap();
        let (mut capped, mut free) = (0, 0);
        for (k, jd) in damping.iter().enumerate() {
            let inv = m_inv[(6 + k, 6 + k)];
            let expect = d.min(1.0 / (4.0 * period * inv));
            assert!(
                (jd.gain - expect).abs() <= 1e-9 * expect,
                "joint {k}: {} vs {expect}",
                jd.gain
            );
            let factor = 1.0 - jd.gain * period * inv;
            assert!((0.75 - 1e-12..1.0).contains(&factor), "joint {k}: {factor}");
            if jd.gain < d {
                capped += 1;
            } else {
                free += 1;
            }
            let joint = &model.joints[model.joints.len() - n + k];
            assert_eq!(jd.limit, joint.limits.effort);
        }
        assert!(capped > 0 && free > 0, "capped {capped}, free {free}");

        let jd = JointDamping {
            gain: 5.0,
            limit: 2.0,
        };
        assert_eq!(jd.torque(0.1), -0.5);
        assert_eq!(jd.torque(-1.0), 2.0);
        assert_eq!(jd.torque(10.0), -2.0);
        let mut v = DVector::zeros(6 + n);
        v[6] = 0.2;
        let mut tau = vec![1.0; n];
        damping_torques(&damping, &v, &mut tau);
        assert_eq!(tau[0], damping[0].torque(0.2));
        assert!(tau[1..].iter().all(|&t| t == 0.0));
    }
}
