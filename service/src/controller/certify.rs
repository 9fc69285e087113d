//! The certificate of the torque a step returns (see `certificate.rs`), filled by the [`Workspace`]: the residuals of
//! eq. (2), the predicted force error when they are above round-off, and each supporting
//! contact's friction and CoP margins.

use nalgebra::{DVector, Vector3};
use pfc_dynamics::{Data, Model};

use super::workspace::Workspace;
use crate::certificate::ContactCertificate;
use crate::contact::Contact;

impl Workspace {
    /// Fills `out.certificate` for the torque in `out` (`kc` rows in `J_c`, of `contacts`),
    /// at the state `q` whose kinematics are in `data`.
    pub(super) fn certify(
        &mut self,
        kc: usize,
        model: &Model,
        data: &Data,
        q: &DVector<f64>,
        contacts: &[Contact],
    ) {
        let n = model.nv - 6;
        // r_d = M q̈₁ + h − J_cᵀ f̂ − Sᵀτ, f̂ the forces each row is taken to carry
        // (f_f* = f_ref + correction on a force-controlled row, f_s on a supporting one).
        for (r, info) in self.out.rows.iter().enumerate() {
            self.row_buf[r] = info.force + info.correction;
        }
        self.residual.copy_from(&self.b_rnea);
        self.residual
            .gemv_tr(-1.0, &self.j_c.rows(0, kc), &self.row_buf.rows(0, kc), 1.0);
        let mut joints = self.residual.rows_mut(6, n);
        joints -= &self.out.tau;
        let r_d = self.residual.norm();
        // r_c = J_c q̈₁ − (−J̇_c q̇ − K_d J_c q̇).
        let mut rc = self.row_buf.rows_mut(0, kc);
        rc.gemv(1.0, &self.j_c.rows(0, kc), &self.out.qdd, 0.0);
        for (r, x) in rc.iter_mut().enumerate() {
            *x -= self.c_rhs[r];
        }
        let r_c = rc.norm();
        let cert = &mut self.out.certificate;
        cert.dynamics_residual = r_d;
        cert.constraint_residual = r_c;
        let scale_d = 1.0 + self.b_rnea.amax();
        let scale_c = 1.0 + self.c_rhs[..kc].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        cert.force_error = if r_d <= 1e-9 * scale_d && r_c <= 1e-9 * scale_c {
            Some(0.0)
        } else {
            let (r_c_buf, df) = self.df.split_at_mut(kc);
            r_c_buf.copy_from_slice(&self.row_buf.as_slice()[..kc]);
            let j = self.j_c.rows(0, kc);
            let ok = self
                .predictor
                .force_change(model, q, &j, &self.residual, r_c_buf, df);
            // The force-controlled rows' share of δf (df[kc..] holds δf for every row).
            ok.map(|()| {
                self.out
                    .rows
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| !i.supporting)
                    .map(|(r, _)| self.df[kc + r].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
        };
        // Margins of every contact with a supporting row, from the forces of its rows.
        let cert = &mut self.out.certificate;
        cert.contacts.clear();
        for (ci, contact) in contacts.iter().enumerate() {
            let mut any = false;
            let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
            for info in self.out.rows.iter().filter(|i| i.contact == ci) {
                any |= info.supporting;
                let d = Vector3::from(info.direction);
                let x = info.force + info.correction;
                if info.row < 3 {
                    f += d * x;
                } else {
                    m += d * x;
                }
            }
            if any {
                let frame = contact.point.placement(model, data).rotation;
                cert.contacts.push(ContactCertificate {
                    contact: ci,
                    margins: contact.limits.margins(&frame, &f, &m),
                });
            }
        }
    }
}
