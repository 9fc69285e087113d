//! The preallocated workspace of a step: every buffer the step of eq. (2) writes, sized once
//! for [`MAX_CONTACTS`] contacts and [`MAX_TASKS`] tasks, so that a step allocates nothing.
//!
//! Here: the contact constraint `J_c q̈ = −J̇_c q̇ − K_d J_c q̇` (the first level of the
//! hierarchy), the task levels under it, whether `J_s` can hold the base, and the safety clip
//! of τ. The row layout (`J_s`, `J_f`, `f_f*`) and the torque solve are in `layout.rs`, the
//! certificate in `certify.rs`.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::linalg::Tolerance;
use pfc_dynamics::{Data, Model};
use pfc_proto::config::ControlMode;

use super::contact_set::ContactSet;
use super::output::ControlOutput;
use super::settings::Settings;
use super::{MAX_CONTACTS, MAX_ROWS, MAX_SUPPORT_ROWS, MAX_TASKS};
use crate::certificate::{ForcePredictor, TorqueCertificate};
use crate::contact::{Contact, RowMode};
use crate::error::{ControlError, NumericalError};
use crate::hierarchy::Hierarchy;
use crate::law::{SupportRow, TorqueSolver};
use crate::support::SupportForce;
use crate::task::{Task, TaskSpec};

/// Every buffer a step uses, and its output.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// A 6 × nv frame Jacobian.
    pub(super) jac: DMatrix<f64>,
    /// `J_c`, every contact row.
    pub(super) j_c: DMatrix<f64>,
    /// `−J̇_c q̇ − K_d J_c q̇`.
    pub(super) c_rhs: Vec<f64>,
    /// `J_s`, the supporting rows.
    pub(super) j_s: DMatrix<f64>,
    /// One task's `J`.
    pub(super) j_task: DMatrix<f64>,
    /// One task's `ẍ* − J̇ q̇`.
    pub(super) t_rhs: Vec<f64>,
    pub(super) hierarchy: Hierarchy,
    pub(super) torque: TorqueSolver,
    /// `b = M q̈₁ + h − J_fᵀ f_f*`.
    pub(super) b: DVector<f64>,
    /// `M q̈₁ + h`, from RNEA.
    pub(super) b_rnea: DVector<f64>,
    /// The torque of the layout before the handovers (blended into the new one).
    pub(super) tau_old: DVector<f64>,
    /// Its supporting forces.
    pub(super) f_s_old: Vec<f64>,
    /// The limit rows of the supporting forces of one layout.
    pub(super) support_rows: Vec<SupportRow>,
    /// The force of each contact row in one layout.
    pub(super) row_forces: [[SupportForce; 6]; MAX_CONTACTS],
    pub(super) predictor: ForcePredictor,
    /// The dynamics residual `r_d`.
    pub(super) residual: DVector<f64>,
    /// Per-row scratch (the forces `f̂`, then `r_c`).
    pub(super) row_buf: DVector<f64>,
    /// The force change `δf` of the certificate, and its right-hand side.
    pub(super) df: Vec<f64>,
    /// The output of the last successful step.
    pub(super) out: ControlOutput,
}

impl Workspace {
    /// The buffers for `model` (nv velocities, n = nv − 6 joints) with the tolerance `tol`.
    pub(super) fn new(model: &Model, tol: Tolerance) -> Self {
        let nv = model.nv;
        let n = nv - 6;
        Self {
            jac: DMatrix::zeros(6, nv),
            j_c: DMatrix::zeros(MAX_ROWS, nv),
            c_rhs: vec![0.0; MAX_ROWS],
            j_s: DMatrix::zeros(MAX_ROWS, nv),
            j_task: DMatrix::zeros(nv.max(6), nv),
            t_rhs: vec![0.0; nv.max(6)],
            hierarchy: Hierarchy::new(nv, MAX_ROWS, tol),
            torque: TorqueSolver::with_limits(nv, MAX_ROWS, MAX_SUPPORT_ROWS, tol),
            b: DVector::zeros(nv),
            b_rnea: DVector::zeros(nv),
            tau_old: DVector::zeros(n),
            f_s_old: Vec::with_capacity(MAX_ROWS),
            support_rows: Vec::with_capacity(MAX_SUPPORT_ROWS),
            row_forces: [[SupportForce::Fixed(0.0); 6]; MAX_CONTACTS],
            predictor: ForcePredictor::new(model, MAX_ROWS),
            residual: DVector::zeros(nv),
            row_buf: DVector::zeros(MAX_ROWS),
            df: vec![0.0; 2 * MAX_ROWS],
            out: ControlOutput {
                tau: DVector::zeros(n),
                qdd: DVector::zeros(nv),
                rows: Vec::with_capacity(MAX_ROWS),
                f_f_star: Vec::with_capacity(MAX_ROWS),
                f_s: Vec::with_capacity(MAX_ROWS),
                task_errors: Vec::with_capacity(MAX_TASKS),
                task_ranks: Vec::with_capacity(MAX_TASKS),
                clipped: 0,
                clipped_joints: Vec::with_capacity(n),
                feedback_missing: 0,
                certificate: TorqueCertificate::with_capacity(MAX_CONTACTS),
            },
        }
    }

    /// Changes the pseudo-inverse tolerance of the hierarchy and of the torque solve.
    pub(super) fn set_tolerance(&mut self, tol: Tolerance) {
        self.hierarchy.set_tolerance(tol);
        self.torque.set_tolerance(tol);
    }

    /// Fills `j_c` and `c_rhs` (`−J̇_c q̇ − K_d J_c q̇`, `kd` the constraint damping) for
    /// every row of `contacts`; returns the number of rows.
    pub(super) fn fill_constraints(
        &mut self,
        contacts: &[Contact],
        model: &Model,
        data: &Data,
        v: &DVector<f64>,
        kd: f64,
    ) -> usize {
        let mut r0 = 0;
        for contact in contacts {
            contact.point.jacobian(model, data, &mut self.jac);
            contact.fill_jacobian(&self.jac, &mut self.j_c, r0);
            contact.fill_drift(model, data, &mut self.c_rhs, r0);
            for k in 0..contact.nrows() {
                let jv = self.j_c.row(r0 + k).tr_dot(v);
                self.c_rhs[r0 + k] = -self.c_rhs[r0 + k] - kd * jv;
            }
            r0 += contact.nrows();
        }
        r0
    }

    /// The hierarchy into `out.qdd`: the `kc` constraint rows first, then `tasks` in priority
    /// order (their errors and ranks into `out`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_hierarchy(
        &mut self,
        kc: usize,
        tasks: &[Task],
        t: f64,
        model: &Model,
        data: &Data,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Result<(), ControlError> {
        self.hierarchy.reset(&mut self.out.qdd);
        self.hierarchy
            .push(&self.j_c.rows(0, kc), &self.c_rhs, &mut self.out.qdd)?;
        self.out.task_errors.clear();
        self.out.task_ranks.clear();
        for task in tasks {
            let dim = task.dim(model);
            let err = task.fill(
                t,
                model,
                data,
                q,
                v,
                &mut self.jac,
                &mut self.j_task,
                &mut self.t_rhs,
            );
            let identity = matches!(
                task.spec,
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
        Ok(())
    }

    /// Whether the supporting rows of `contacts` (every row under
    /// [`ControlMode::Righetti`]) can hold the floating base at the state of `data` and `v`:
    /// the rank of the base columns of `J_s` is 6.
    pub(super) fn check_support(
        &mut self,
        contacts: &ContactSet,
        settings: &Settings,
        model: &Model,
        data: &Data,
        v: &DVector<f64>,
    ) -> Result<(), ControlError> {
        let kd = settings.current.constraint_damping;
        let ks = self.fill_constraints(contacts.as_slice(), model, data, v, kd);
        if settings.current.mode == ControlMode::Righetti {
            // Every row supports.
            let rank = self.torque.base_rank(&self.j_c.rows(0, ks))?;
            return if rank < 6 {
                Err(ControlError::CannotHoldBase { rank })
            } else {
                Ok(())
            };
        }
        let mut r = 0;
        for (ci, contact) in contacts.as_slice().iter().enumerate() {
            for k in 0..contact.nrows() {
                let row = contacts.row_base(ci) + k;
                if contact.rows[k] == RowMode::Supporting {
                    for c in 0..model.nv {
                        self.j_s[(r, c)] = self.j_c[(row, c)];
                    }
                    r += 1;
                }
            }
        }
        let rank = self.torque.base_rank(&self.j_s.rows(0, r))?;
        if rank < 6 {
            return Err(ControlError::CannotHoldBase { rank });
        }
        Ok(())
    }

    /// Safety: clips `out.tau` to `bounds` (one per joint), counting the joints clipped;
    /// refuses a torque that is not finite.
    pub(super) fn clip(&mut self, bounds: &[f64]) -> Result<(), ControlError> {
        self.out.clipped = 0;
        self.out.clipped_joints.clear();
        for (k, tau) in self.out.tau.iter_mut().enumerate() {
            if !tau.is_finite() {
                return Err(NumericalError::NonFiniteTorque { joint: k }.into());
            }
            let limit = bounds[k];
            if tau.abs() > limit {
                *tau = tau.clamp(-limit, limit);
                self.out.clipped += 1;
                self.out.clipped_joints.push(k);
            }
        }
        Ok(())
    }
}
