//! The control step of eq. (2): transitions, the hierarchy from `J_c` down to the last
//! task, one RNEA call, the handover blend and the safety clip. Allocates nothing.

use nalgebra::DVector;
use pfc_dynamics::rnea;
use pfc_proto::ContactWrench;

use super::{check_state, ControlOutput, Controller};
use crate::contact::RowMode;
use crate::error::{ControlError, NumericalError};
use crate::task::TaskSpec;
use crate::trajectory::MinJerk;

impl Controller {
    /// One control step at time `t` for the state `(q, v)` with the measured contact wrenches
    /// (by contact name; missing ones are taken as unknown).
    ///
    /// Advances the transitions (contacts made when touching, broken contacts removed once
    /// their force reached zero), updates the force feedback of the force-controlled rows
    /// from the measured wrenches (a wrench that is not finite counts as missing), runs the
    /// hierarchy from `J_c` down to the last task, and computes
    /// `τ* = (N_sᵀSᵀ)⁺ N_sᵀ (RNEA(q, v, q̈₁) − J_fᵀ f_f*)`. Allocates nothing.
    pub fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&ControlOutput, ControlError> {
        check_state(&self.model, t, q.as_slice(), v.as_slice())?;
        self.q.copy_from(q);
        self.v.copy_from(v);
        let dt = t - self.time;
        self.time = t;
        self.update_kinematics();
        // A wrench that is not finite is no measurement: its contact runs feed-forward.
        let measured = |name: &str| {
            wrenches
                .iter()
                .find(|w| w.name == name)
                .map(ContactWrench::as_array)
                .filter(|w| w.iter().all(|x| x.is_finite()))
        };
        for ci in 0..self.contacts.len() {
            self.measured[ci] = measured(&self.contacts[ci].name);
        }
        for p in &mut self.pending {
            p.measured = measured(&p.contact.name);
        }
        self.advance_transitions(t);
        self.update_feedback(t, dt);

        // The hierarchy: constraints first, then the tasks in priority order.
        let kc = self.fill_constraints();
        self.hierarchy.reset(&mut self.out.qdd);
        self.hierarchy
            .push(&self.j_c.rows(0, kc), &self.c_rhs, &mut self.out.qdd)?;
        self.out.task_errors.clear();
        self.out.task_ranks.clear();
        for ti in 0..self.tasks.len() {
            let dim = self.tasks[ti].dim(&self.model);
            let err = self.tasks[ti].fill(
                t,
                &self.model,
                &self.data,
                &self.q,
                &self.v,
                &mut self.jac,
                &mut self.j_task,
                &mut self.t_rhs,
            );
            let identity = matches!(
                self.tasks[ti].spec,
                TaskSpec::Posture {
                    joints_only: false,
                    ..
                }
            );
            let report = if identity {
                self.hierarchy.push_identity(&self.t_rhs, &mut self.out.qdd)
            } else {
                self.hierarchy
                    .push(&self.j_task.rows(0, dim), &self.t_rhs, &mut self.out.qdd)?
            };
            self.out.task_errors.push(err);
            self.out.task_ranks.push(report.rank);
        }

        // b = M q̈₁ + h − J_fᵀ f_f* by one RNEA call.
        let tau_full = rnea(&self.model, &mut self.data, &self.q, &self.v, &self.out.qdd);
        self.b_rnea.copy_from(tau_full);
        // Rows handed over from force control to support blend the two torques: both give
        // q̈₁ under rigid contacts, so the blend only moves the force smoothly between them.
        let mut blend = 1.0f64;
        for c in &mut self.contacts {
            for k in 0..c.kind.rows() {
                if let RowMode::Handover { t0, duration, .. } = c.rows[k] {
                    let s = MinJerk::new(0.0, 1.0, t0, duration).sample(t).x;
                    if s >= 1.0 {
                        c.rows[k] = RowMode::Supporting;
                    } else {
                        blend = blend.min(s);
                    }
                }
            }
        }
        let ks = self.solve_layout(t, false)?;
        self.out.certificate.base_rank = self.torque.last_base_rank();
        self.out.certificate.qp = self.torque.qp_info();
        if blend < 1.0 {
            let ks_old = self.solve_layout(t, true)?;
            self.out.tau.scale_mut(blend);
            self.out.tau.axpy(1.0 - blend, &self.tau_old, 1.0);
            // Predicted forces of the handed-over rows: the same blend.
            let (mut a, mut b) = (0, 0);
            for info in self.out.rows.iter_mut() {
                let c = &self.contacts[info.contact];
                let handover = matches!(c.rows[info.row], RowMode::Handover { .. });
                if info.supporting {
                    let old = if handover {
                        c.rows[info.row].held_force()
                    } else {
                        self.f_s_old[b]
                    };
                    info.force = blend * self.out.f_s[a] + (1.0 - blend) * old;
                    a += 1;
                    if !handover {
                        b += 1;
                    }
                }
            }
            debug_assert_eq!((a, b), (ks, ks_old));
        }
        // Safety: clip to the limits, never return a non-finite torque.
        self.out.clipped = 0;
        self.out.clipped_joints.clear();
        for (k, tau) in self.out.tau.iter_mut().enumerate() {
            if !tau.is_finite() {
                return Err(NumericalError::NonFiniteTorque { joint: k }.into());
            }
            let limit = self.tau_limit[k];
            if tau.abs() > limit {
                *tau = tau.clamp(-limit, limit);
                self.out.clipped += 1;
                self.out.clipped_joints.push(k);
            }
        }
        self.certify(kc);
        Ok(&self.out)
    }
}
