//! The real-time link's safe fallback and the blends into it and out of it: the joint
//! damping of [`crate::fallback`] mixed with the service's torque,
//!
//! `τ = w·τ_service + (1 − w)·τ_fallback(q̇)`,   `w = k/N`,   `τ_fallback,j = −D_j·q̇_j`,
//!
//! where `N` is `RealTime::blend_steps` and `k` moves by one a step: up towards `N` while the
//! service's torques come (fresh, or a stale one standing in), down towards 0 while they do
//! not (a gap longer than `RealTime::max_age` periods, or a hold). So neither the service
//! going away nor its coming back changes the torque by more than
//! `|τ_service − τ_fallback| / N` in a step, on top of what the two torques do themselves.

use nalgebra::DVector;

use crate::fallback::{damping_torques, JointDamping};

/// What a step applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Applied {
    /// The service's torque alone (`w = 1`).
    Service,
    /// The service's torque, blended in from the fallback (`0 < w < 1`, rising).
    BlendingBack,
    /// The latest service torque, blended out into the fallback (`0 < w < 1`, falling).
    BlendingOut,
    /// The fallback alone (`w = 0`).
    Damping,
}

/// The fallback's damping and the service's share `w = k/N` of the applied torque.
pub(super) struct Fallback {
    /// Each actuated joint's damping (empty in lock-step, which never falls back).
    damping: Vec<JointDamping>,
    /// `k`, in `0..=steps`.
    level: usize,
    /// `N`, at least 1.
    steps: usize,
}

impl Fallback {
    /// The fallback of `damping`, blending over `steps` steps, starting on the service's
    /// torque (`w = 1`).
    pub fn new(damping: Vec<JointDamping>, steps: usize) -> Self {
        let steps = steps.max(1);
        Self {
            damping,
            level: steps,
            steps,
        }
    }

    /// Mixes `tau` (on entry the service's torque: its latest valid one) with the fallback
    /// at the joint velocities `v[6..]`, after moving `w` one step towards 1 when `serving`
    /// (the torque is the service's answer, fresh or standing in for a late one) or towards
    /// 0 when not (the service is gone, or holds).
    pub fn mix(&mut self, tau: &mut [f64], v: &DVector<f64>, serving: bool) -> Applied {
        self.level = if serving {
            (self.level + 1).min(self.steps)
        } else {
            self.level.saturating_sub(1)
        };
        if self.level < self.steps {
            let w = self.level as f64 / self.steps as f64;
            for ((tau, qd), d) in tau.iter_mut().zip(v.iter().skip(6)).zip(&self.damping) {
                let fallback = d.torque(*qd);
                *tau = fallback + w * (*tau - fallback);
            }
        }
        match (serving, self.level) {
            (true, k) if k == self.steps => Applied::Service,
            (true, _) => Applied::BlendingBack,
            (false, 0) => Applied::Damping,
            (false, _) => Applied::BlendingOut,
        }
    }

    /// Writes the fallback alone into `tau` (no service torque to blend with: none has
    /// come yet); `w = 0`, so the first torques are blended in.
    pub fn damp(&mut self, tau: &mut [f64], v: &DVector<f64>) -> Applied {
        damping_torques(&self.damping, v, tau);
        self.level = 0;
        Applied::Damping
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fallback(steps: usize) -> (Fallback, DVector<f64>) {
        let d = JointDamping {
            gain: 2.0,
            limit: f64::INFINITY,
        };
        // q̇ = 1: the fallback torque is −2.
        let v = DVector::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        (Fallback::new(vec![d], steps), v)
    }

    #[test]
    fn the_service_alone_while_it_serves() {
        let (mut f, v) = fallback(4);
        let mut tau = [7.0];
        assert_eq!(f.mix(&mut tau, &v, true), Applied::Service);
        assert_eq!(tau, [7.0]);
    }

    #[test]
    fn blends_out_into_the_damping_and_back_linearly() {
        let (mut f, v) = fallback(4);
        // The service (10) goes: three quarters, half, a quarter of it, then damping alone.
        for (k, want, applied) in [
            (1, -2.0 + 0.75 * 12.0, Applied::BlendingOut),
            (2, 4.0, Applied::BlendingOut),
            (3, -2.0 + 0.25 * 12.0, Applied::BlendingOut),
            (4, -2.0, Applied::Damping),
            (5, -2.0, Applied::Damping),
        ] {
            let mut tau = [10.0];
            assert_eq!(f.mix(&mut tau, &v, false), applied, "step {k}");
            assert_eq!(tau, [want], "step {k}");
        }
        // It comes back: a quarter, half, three quarters of the way, then all of it.
        for (k, want, applied) in [
            (1, -2.0 + 0.25 * 12.0, Applied::BlendingBack),
            (2, 4.0, Applied::BlendingBack),
            (3, -2.0 + 0.75 * 12.0, Applied::BlendingBack),
            (4, 10.0, Applied::Service),
        ] {
            let mut tau = [10.0];
            assert_eq!(f.mix(&mut tau, &v, true), applied, "step {k}");
            assert_eq!(tau, [want], "step {k}");
        }
    }

    #[test]
    fn a_short_gap_turns_back_where_it_is() {
        let (mut f, v) = fallback(4);
        let mut tau = [10.0];
        f.mix(&mut tau, &v, false);
        assert_eq!(tau, [-2.0 + 0.75 * 12.0]);
        let mut tau = [10.0];
        assert_eq!(f.mix(&mut tau, &v, true), Applied::Service);
        assert_eq!(tau, [10.0]);
    }

    #[test]
    fn no_torque_yet_is_damping_then_blended_in() {
        let (mut f, v) = fallback(2);
        let mut tau = [0.0];
        assert_eq!(f.damp(&mut tau, &v), Applied::Damping);
        assert_eq!(tau, [-2.0]);
        let mut tau = [10.0];
        assert_eq!(f.mix(&mut tau, &v, true), Applied::BlendingBack);
        assert_eq!(tau, [4.0]);
    }
}
