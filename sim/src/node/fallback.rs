//! The real-time link's safe fallback and the blend back to the service's torque: the joint
//! damping of [`crate::fallback`], and after it the service's torque brought in over
//! `RealTime::blend_steps` steps.

use nalgebra::DVector;

use crate::fallback::{damping_torques, JointDamping};

/// The fallback's damping and where the blend after it is.
pub(super) struct Fallback {
    /// Each actuated joint's damping (empty in lock-step, which never falls back).
    damping: Vec<JointDamping>,
    /// The step of the blend from the fallback to the service's torque.
    blend: Option<usize>,
}

impl Fallback {
    pub fn new(damping: Vec<JointDamping>) -> Self {
        Self {
            damping,
            blend: None,
        }
    }

    /// Writes the fallback torque `τ_j = −D_j·q̇_j` (clipped) into `tau`; the service's next
    /// torques are blended in.
    pub fn apply(&mut self, tau: &mut [f64], v: &DVector<f64>) {
        damping_torques(&self.damping, v, tau);
        self.blend = Some(0);
    }

    /// After a fallback, blends the service's torque `tau` in:
    /// `τ = τ_fallback + (k/N)·(τ_service − τ_fallback)` at the blend's `k`-th step of `N`.
    /// Returns whether this step was blended (`false` outside a blend and at its end).
    pub fn blend(&mut self, tau: &mut [f64], v: &DVector<f64>, steps: usize) -> bool {
        let Some(k) = self.blend else { return false };
        let k = k + 1;
        if k >= steps {
            self.blend = None;
            return false;
        }
        let a = k as f64 / steps as f64;
        for ((tau, qd), d) in tau.iter_mut().zip(v.iter().skip(6)).zip(&self.damping) {
            let fallback = d.torque(*qd);
            *tau = fallback + a * (*tau - fallback);
        }
        self.blend = Some(k);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blends_back_linearly() {
        let d = JointDamping {
            gain: 2.0,
            limit: f64::INFINITY,
        };
        let mut f = Fallback::new(vec![d]);
        let v = DVector::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let mut tau = [7.0];
        assert!(!f.blend(&mut tau, &v, 4), "no blend before a fallback");
        assert_eq!(tau, [7.0]);
        f.apply(&mut tau, &v);
        assert_eq!(tau, [-2.0]);
        // The service says 10: a quarter, half, three quarters of the way, then all of it.
        for (k, want) in [(1, -2.0 + 0.25 * 12.0), (2, 4.0), (3, -2.0 + 0.75 * 12.0)] {
            let mut tau = [10.0];
            assert!(f.blend(&mut tau, &v, 4), "step {k}");
            assert_eq!(tau, [want], "step {k}");
        }
        let mut tau = [10.0];
        assert!(!f.blend(&mut tau, &v, 4));
        assert_eq!(tau, [10.0]);
    }
}
