//! The certificate of a torque: how exactly it realises eq. (2), and how far the supporting
//! contacts are from their limits.
//!
//! With `f̂ = [f_s; f_f*]` the forces the law assumes and τ the torque sent,
//!
//! ```text
//! r_d = M q̈₁ + h − J_cᵀ f̂ − Sᵀτ          (the dynamics residual: 0 unless τ was clipped)
//! r_c = J_c q̈₁ + J̇_c q̇ + K_d J_c q̇        (the constraint level's residual)
//! ```
//!
//! and the rigid-contact dynamics `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]`
//! give `f = f̂ + δf` with `δf = (J_c M⁻¹ J_cᵀ)⁻¹ (J_c M⁻¹ r_d − r_c)`: the predicted
//! `‖f_f − f_f*‖` is the norm of δf over the force-controlled rows. Both residuals cost a
//! product with `J_c`; δf needs the mass matrix, so it is evaluated only when a residual is
//! above round-off (a clipped torque, an unreachable constraint level), by [`ForcePredictor`].

use nalgebra::{DMatrix, DMatrixView, DVector};
use pfc_dynamics::linalg::Cod;
use pfc_dynamics::{crba, tree_cholesky, Data, Model};
#[cfg(feature = "node")]
use pfc_proto::messages::{Certificate as CertificateView, ContactMargin};

#[cfg(feature = "node")]
use crate::contact::Contact;
use crate::law::QpInfo;
use crate::limits::Margins;

/// One supporting contact's margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactCertificate {
    /// Index of the contact in `Controller::contacts`.
    pub contact: usize,
    /// Its margins (from the forces of the torque sent).
    pub margins: Margins,
}

/// The certificate of one control step (buffers reused from step to step).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TorqueCertificate {
    /// Predicted `‖f_f − f_f*‖`, N (0 when both residuals are at round-off; `None` when the
    /// rigid-contact solve could not be done).
    pub force_error: Option<f64>,
    /// `‖r_d‖`.
    pub dynamics_residual: f64,
    /// `‖r_c‖`.
    pub constraint_residual: f64,
    /// Rank of `J_s[:, 0..6]`.
    pub base_rank: usize,
    /// What the QP did (for the current row layout).
    pub qp: QpInfo,
    /// Every contact with a supporting row.
    pub contacts: Vec<ContactCertificate>,
}

impl TorqueCertificate {
    /// An empty certificate with room for `max_contacts`.
    pub fn with_capacity(max_contacts: usize) -> Self {
        Self {
            contacts: Vec::with_capacity(max_contacts),
            ..Self::default()
        }
    }
}

/// Workspace of the rigid-contact force prediction (its own [`Data`], so the controller's
/// kinematics are left as they are). `M` is factorised with the tree's sparsity
/// ([`tree_cholesky`]); `Λ = J M⁻¹ Jᵀ` is solved by the least-squares [`Cod`] (exact when `J`
/// has full row rank).
#[derive(Clone, Debug)]
pub struct ForcePredictor {
    data: Data,
    l: DMatrix<f64>,
    y: DMatrix<f64>,
    lam: DMatrix<f64>,
    cod: Cod,
    col: DVector<f64>,
    z: DVector<f64>,
    rhs: DVector<f64>,
    x: DVector<f64>,
}

impl ForcePredictor {
    /// A workspace for `model` and up to `max_rows` contact rows.
    pub fn new(model: &Model, max_rows: usize) -> Self {
        let nv = model.nv;
        Self {
            data: Data::new(model),
            l: DMatrix::zeros(nv, nv),
            y: DMatrix::zeros(nv, max_rows),
            lam: DMatrix::zeros(max_rows, max_rows),
            cod: Cod::new(max_rows, max_rows),
            col: DVector::zeros(nv),
            z: DVector::zeros(nv),
            rhs: DVector::zeros(max_rows),
            x: DVector::zeros(max_rows),
        }
    }

    /// `δf = (J M⁻¹ Jᵀ)⁻¹ (J M⁻¹ r_d − r_c)` into `out[..kc]` (`J` the kc × nv rows of `J_c`).
    /// None if `M` is not positive definite or `J` has not full row rank.
    pub fn force_change(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        j: &DMatrixView<f64>,
        r_d: &DVector<f64>,
        r_c: &[f64],
        out: &mut [f64],
    ) -> Option<()> {
        let kc = j.nrows();
        self.l.copy_from(crba(model, &mut self.data, q));
        tree_cholesky::factor(&mut self.l, &model.parent_dof).ok()?;
        for b in 0..kc {
            for (c, x) in self.col.iter_mut().enumerate() {
                *x = j[(b, c)];
            }
            tree_cholesky::solve(&self.l, &model.parent_dof, &mut self.col);
            self.y.column_mut(b).copy_from(&self.col);
        }
        for a in 0..kc {
            for b in 0..kc {
                self.lam[(a, b)] = j.row(a).tr_dot(&self.y.column(b));
            }
        }
        self.z.copy_from(r_d);
        tree_cholesky::solve(&self.l, &model.parent_dof, &mut self.z);
        for a in 0..kc {
            self.rhs[a] = j.row(a).tr_dot(&self.z) - r_c[a];
        }
        self.cod.compute(&self.lam.view((0, 0), (kc, kc))).ok()?;
        if self.cod.rank() < kc {
            return None;
        }
        let mut x = self.x.rows_mut(0, kc);
        self.cod
            .solve_min_norm(&self.rhs.rows(0, kc), &mut x)
            .ok()?;
        out[..kc].copy_from_slice(self.x.rows(0, kc).as_slice());
        Some(())
    }
}

/// The wire form of a certificate, naming the contacts of `contacts` (what the node sends).
#[cfg(feature = "node")]
pub fn view(cert: &TorqueCertificate, contacts: &[Contact]) -> CertificateView {
    CertificateView {
        force_error: cert.force_error,
        dynamics_residual: cert.dynamics_residual,
        constraint_residual: cert.constraint_residual,
        base_rank: cert.base_rank as u32,
        qp: cert.qp.outcome,
        qp_iterations: cert.qp.iterations as u32,
        qp_active: cert.qp.active as u32,
        violation: cert.qp.violation,
        contacts: cert
            .contacts
            .iter()
            .map(|k| ContactMargin {
                contact: contacts[k.contact].name.clone(),
                normal_force: k.margins.normal,
                friction_margin: k.margins.friction,
                cop_margin: k.margins.cop,
            })
            .collect(),
    }
}
