//! The row layout of a step: `J_c` with its drift, the split into supporting rows `J_s` and
//! force-controlled rows `J_f` with their `f_f*` (reference plus force feedback), and the
//! torque solve
//! `τ* = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)`.

use pfc_proto::config::ControlMode;

use super::{Controller, RowInfo, MAX_SUPPORT_ROWS};
use crate::contact::{Phase, RowMode};
use crate::error::ControlError;
use crate::support::RowForce;

impl Controller {
    /// Gathers `J_s`, `J_f` and `f_f*` for one row layout and solves the torques: the current
    /// layout into `out` (rows reported), or with the rows being handed over still
    /// force-controlled (`old`) into the `_old` buffers. Returns the number of supporting rows.
    pub(super) fn solve_layout(&mut self, t: f64, old: bool) -> Result<usize, ControlError> {
        let righetti = self.settings.mode == ControlMode::Righetti;
        self.b.copy_from(&self.b_rnea);
        if !old {
            self.out.rows.clear();
            self.out.f_f_star.clear();
        }
        let mut ks = 0;
        let mut row = 0;
        let constrained = self.settings.internal_forces.constrained;
        self.support_rows.clear();
        for ci in 0..self.contacts.len() {
            let contact = &self.contacts[ci];
            for k in 0..contact.nrows() {
                let mode = contact.rows[k];
                // The reference and the force feedback's correction: f_f* = f_ref + correction.
                let force = match (mode, righetti, old) {
                    (_, true, _) => None,
                    (RowMode::Force(target), _, _) => {
                        Some((target.sample(t).x, contact.feedback[k].correction))
                    }
                    (RowMode::Handover { .. }, _, true) => Some((mode.held_force(), 0.0)),
                    _ => None,
                };
                match force {
                    Some((f_ref, correction)) => {
                        let f = f_ref + correction;
                        for c in 0..self.model.nv {
                            self.b[c] -= f * self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = RowForce::Fixed(f);
                    }
                    None => {
                        for c in 0..self.model.nv {
                            self.j_s[(ks, c)] = self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = RowForce::Support(ks);
                        ks += 1;
                    }
                }
                if !old {
                    let held = match mode {
                        RowMode::Force(target) => target.done(t) && contact.phase == Phase::Active,
                        _ => false,
                    };
                    if let Some((f_ref, correction)) = force {
                        self.out.f_f_star.push(f_ref + correction);
                    }
                    self.out.rows.push(RowInfo {
                        contact: ci,
                        row: k,
                        supporting: force.is_none(),
                        direction: contact.direction(k).into(),
                        force: force.map_or(0.0, |(f_ref, _)| f_ref),
                        correction: force.map_or(0.0, |(_, c)| c),
                        measured: self.measured[ci].map(|w| contact.row_of_wrench(k, &w)),
                        held: held && !righetti,
                    });
                }
                row += 1;
            }
            if constrained {
                let frame = contact.point.placement(&self.model, &self.data).rotation;
                crate::support::push_rows(
                    contact,
                    &frame,
                    &self.row_forces[ci],
                    &mut self.support_rows,
                    MAX_SUPPORT_ROWS,
                );
            }
        }
        let tau_max: &[f64] = if self.settings.internal_forces.torque_limits {
            &self.tau_limit
        } else {
            &[]
        };
        let limits = constrained.then_some((&self.support_rows[..], tau_max, usize::from(old)));
        if old {
            self.f_s_old.clear();
            self.f_s_old.resize(ks, 0.0);
            self.torque.solve_constrained(
                &self.j_s.rows(0, ks),
                &self.b,
                limits,
                &mut self.tau_old,
                &mut self.f_s_old,
            )?;
        } else {
            self.out.f_s.clear();
            self.out.f_s.resize(ks, 0.0);
            self.torque.solve_constrained(
                &self.j_s.rows(0, ks),
                &self.b,
                limits,
                &mut self.out.tau,
                &mut self.out.f_s,
            )?;
            for (info, f) in self
                .out
                .rows
                .iter_mut()
                .filter(|r| r.supporting)
                .zip(&self.out.f_s)
            {
                info.force = *f;
            }
        }
        Ok(ks)
    }

    /// Fills `j_c` and `c_rhs` (`−J̇_c q̇ − K_d J_c q̇`) for every contact row; returns the
    /// number of rows.
    pub(super) fn fill_constraints(&mut self) -> usize {
        let mut r0 = 0;
        let kd = self.settings.constraint_damping;
        for ci in 0..self.contacts.len() {
            let contact = &self.contacts[ci];
            contact
                .point
                .jacobian(&self.model, &self.data, &mut self.jac);
            contact.fill_jacobian(&self.jac, &mut self.j_c, r0);
            contact.fill_drift(&self.model, &self.data, &mut self.c_rhs, r0);
            for k in 0..contact.nrows() {
                let jv = self.j_c.row(r0 + k).tr_dot(&self.v);
                self.c_rhs[r0 + k] = -self.c_rhs[r0 + k] - kd * jv;
            }
            r0 += contact.nrows();
        }
        r0
    }
}
