//! The row layout of a step: the split of `J_c` into supporting rows `J_s` and
//! force-controlled rows `J_f` with their `f_f*` (reference plus force feedback), and the
//! torque solve
//! `τ* = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)`.

use pfc_dynamics::{Data, Model};
use pfc_proto::config::ControlMode;

use super::contact_set::ContactSet;
use super::output::RowInfo;
use super::settings::Settings;
use super::workspace::Workspace;
use super::MAX_SUPPORT_ROWS;
use crate::contact::{Contact, Phase, RowMode};
use crate::error::ControlError;
use crate::support::SupportForce;

impl Workspace {
    /// Gathers `J_s`, `J_f` and `f_f*` for one row layout of `contacts` and solves the
    /// torques: the current layout into `out` (rows reported), or with the rows being handed
    /// over still force-controlled (`old`) into the `_old` buffers. Needs `j_c` and `b_rnea`
    /// of this step. Returns the number of supporting rows.
    pub(super) fn solve_layout(
        &mut self,
        t: f64,
        old: bool,
        contacts: &ContactSet,
        settings: &Settings,
        model: &Model,
        data: &Data,
    ) -> Result<usize, ControlError> {
        let righetti = settings.current.mode == ControlMode::Righetti;
        self.b.copy_from(&self.b_rnea);
        if !old {
            self.out.rows.clear();
            self.out.f_f_star.clear();
        }
        let mut ks = 0;
        let mut row = 0;
        let constrained = settings.current.internal_forces.constrained;
        self.support_rows.clear();
        for (ci, contact) in contacts.as_slice().iter().enumerate() {
            for k in 0..contact.nrows() {
                let mode = contact.rows[k];
                let force = fixed_force(contact, k, t, righetti, old);
                match force {
                    Some((f_ref, correction)) => {
                        let f = f_ref + correction;
                        for c in 0..model.nv {
                            self.b[c] -= f * self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = SupportForce::Fixed(f);
                    }
                    None => {
                        for c in 0..model.nv {
                            self.j_s[(ks, c)] = self.j_c[(row, c)];
                        }
                        self.row_forces[ci][k] = SupportForce::Support(ks);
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
                        measured: contacts.measured[ci].map(|w| contact.row_of_wrench(k, &w)),
                        held: held && !righetti,
                    });
                }
                row += 1;
            }
            if constrained {
                let frame = contact.point.placement(model, data).rotation;
                crate::support::push_rows(
                    contact,
                    &frame,
                    &self.row_forces[ci],
                    &mut self.support_rows,
                    MAX_SUPPORT_ROWS,
                );
            }
        }
        self.solve_torque(old, ks, settings)?;
        Ok(ks)
    }

    /// The torque solve of one layout with `ks` supporting rows in `j_s` and `b` (the limits
    /// of the supporting forces in `support_rows` when the choice of the internal forces is
    /// constrained).
    fn solve_torque(
        &mut self,
        old: bool,
        ks: usize,
        settings: &Settings,
    ) -> Result<(), ControlError> {
        let constrained = settings.current.internal_forces.constrained;
        let tau_max: &[f64] = if settings.current.internal_forces.torque_limits {
            &settings.torque_bounds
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
        Ok(())
    }

    /// Blends the torque of the current layout (`ks` supporting rows) with weight `blend`
    /// into the one of the layout before the handovers (`ks_old` supporting rows), and the
    /// predicted forces of the handed-over rows likewise.
    pub(super) fn blend_layouts(
        &mut self,
        blend: f64,
        contacts: &ContactSet,
        ks: usize,
        ks_old: usize,
    ) {
        self.out.tau.scale_mut(blend);
        self.out.tau.axpy(1.0 - blend, &self.tau_old, 1.0);
        // Predicted forces of the handed-over rows: the same blend.
        let (mut a, mut b) = (0, 0);
        for info in self.out.rows.iter_mut() {
            let c = &contacts.as_slice()[info.contact];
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
}

/// The force of row `k` of `contact` when it is not supporting in this layout: the reference
/// and the force feedback's correction, `f_f* = f_ref + correction`, of a force-controlled row
/// (and of a handed-over row in the layout before the handovers, `old`: its held force). None
/// for a supporting row (every row under Righetti's law).
fn fixed_force(
    contact: &Contact,
    k: usize,
    t: f64,
    righetti: bool,
    old: bool,
) -> Option<(f64, f64)> {
    let mode = contact.rows[k];
    match (mode, righetti, old) {
        (_, true, _) => None,
        (RowMode::Force(target), _, _) => {
            Some((target.sample(t).x, contact.feedback[k].correction))
        }
        (RowMode::Handover { .. }, _, true) => Some((mode.held_force(), 0.0)),
        _ => None,
    }
}
