//! Contacts: named frames whose rows are supporting (`J_s`) or force-controlled (`J_f`).

use nalgebra::{DMatrix, Matrix3, Vector3};
use pfc_dynamics::{Data, Model};
use pfc_proto::config::{ContactConfig, ContactKind, ForceGains};

use crate::error::ControlError;
use crate::force_feedback::RowFeedback;
use crate::frame_point::FramePoint;
use crate::limits::WrenchLimits;
use crate::trajectory::MinJerk;

/// The mode of one contact row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowMode {
    /// In `J_s`: projected out of the dynamics, its force left to the law (min-norm τ).
    Supporting,
    /// In `J_f`: its force regulated to the target trajectory `f_f*(t)`.
    Force(MinJerk),
    /// Becoming supporting: the torque is blended from the one holding `force` on this row to
    /// the supporting one, with a minimum-jerk weight over `duration` from `t0`.
    Handover {
        /// The force held on the row when the handover began.
        force: f64,
        /// Start, s.
        t0: f64,
        /// Duration, s.
        duration: f64,
    },
}

impl RowMode {
    /// The force a handed-over row held (0 for other modes).
    pub fn held_force(&self) -> f64 {
        match self {
            RowMode::Handover { force, .. } => *force,
            _ => 0.0,
        }
    }
}

/// What a contact is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// In contact, rows as configured.
    Active,
    /// Being broken: every row ramps to zero; removed at `end`.
    Breaking {
        /// When the force reaches zero and the contact is removed, s.
        end: f64,
    },
    /// Being made: every row ramps from the measured force to its target; at `end` the rows
    /// marked in `support` become supporting.
    Making {
        /// End of the ramp, s.
        end: f64,
        /// Rows that support once the ramp ends.
        support: [bool; 6],
    },
}

/// One contact of the controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Unique name.
    pub name: String,
    /// The name of the pose-holding task added when this contact is removed.
    pub hold_task_name: String,
    /// The contact point (frame origin plus offset).
    pub point: FramePoint,
    /// Point (3 rows) or surface (6 rows).
    pub kind: ContactKind,
    /// Row directions in world axes: row `k` of the force is `directions.row(k)·f`, and for a
    /// surface row `3 + k` of the moment likewise.
    pub directions: Matrix3<f64>,
    /// Mode of each row (the first `kind.rows()` are used).
    pub rows: [RowMode; 6],
    /// Transition phase.
    pub phase: Phase,
    /// The force-feedback gains of this contact (`None`: the settings' defaults).
    pub gains: Option<ForceGains>,
    /// The force feedback of each row (used while it is force-controlled).
    pub feedback: [RowFeedback; 6],
    /// What the contact can transmit (friction, minimum normal force, sole).
    pub limits: WrenchLimits,
}

impl Contact {
    /// Builds a contact from its configuration (rows listed in `force_control` hold their
    /// targets, the others support).
    pub fn from_config(model: &Model, c: &ContactConfig) -> Result<Self, ControlError> {
        if c.name.is_empty() {
            return Err(ControlError::Invalid {
                what: "contact".into(),
                why: "empty name".into(),
            });
        }
        let point = crate::frame_point::resolve(model, &c.frame)?;
        let directions = directions(c)?;
        let limits = WrenchLimits::from_config(&c.name, c.kind, &c.limits, c.normal)?;
        let mut rows = [RowMode::Supporting; 6];
        let mut feedback = [RowFeedback::default(); 6];
        for fr in &c.force_control {
            if fr.row >= c.kind.rows() {
                return Err(ControlError::WrongDimension {
                    what: format!("row index of contact '{}'", c.name),
                    expected: c.kind.rows(),
                    got: fr.row,
                });
            }
            if !fr.target.is_finite() {
                return Err(ControlError::NonFinite(format!(
                    "the force target of '{}' row {}",
                    c.name, fr.row
                )));
            }
            rows[fr.row] = RowMode::Force(MinJerk::hold(fr.target));
            feedback[fr.row] = RowFeedback::start();
        }
        Ok(Self {
            name: c.name.clone(),
            hold_task_name: format!("{}_hold", c.name),
            point,
            kind: c.kind,
            directions,
            rows,
            phase: Phase::Active,
            gains: c.force_gains,
            feedback,
            limits,
        })
    }

    /// Makes row `k` force-controlled along `ramp`: its feedback starts afresh, with no
    /// integral (a force-controlled row that is only retargeted keeps its feedback).
    pub fn start_force(&mut self, k: usize, ramp: MinJerk) {
        self.rows[k] = RowMode::Force(ramp);
        self.feedback[k] = RowFeedback::start();
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.kind.rows()
    }

    /// The unit direction of row `k` (force rows 0..3, moment rows 3..6 about the same axes).
    pub fn direction(&self, k: usize) -> Vector3<f64> {
        self.directions.row(k % 3).transpose()
    }

    /// Row `k` of a wrench `[force; moment]` (world axes, moment about the contact point).
    pub fn row_of_wrench(&self, k: usize, wrench: &[f64; 6]) -> f64 {
        let d = self.direction(k);
        let base = if k < 3 { 0 } else { 3 };
        d.x * wrench[base] + d.y * wrench[base + 1] + d.z * wrench[base + 2]
    }

    /// Writes this contact's rows of `J_c` into `out` starting at row `r0`, from the point's
    /// 6 × nv LOCAL_WORLD_ALIGNED Jacobian `jac`.
    pub fn fill_jacobian(&self, jac: &DMatrix<f64>, out: &mut DMatrix<f64>, r0: usize) {
        for k in 0..self.nrows() {
            let d = self.direction(k);
            let base = if k < 3 { 0 } else { 3 };
            for c in 0..jac.ncols() {
                out[(r0 + k, c)] =
                    d.x * jac[(base, c)] + d.y * jac[(base + 1, c)] + d.z * jac[(base + 2, c)];
            }
        }
    }

    /// The drift `J̇·q̇` of each row into `out[r0..]`.
    pub fn fill_drift(&self, model: &Model, data: &Data, out: &mut [f64], r0: usize) {
        let a = self.point.drift(model, data);
        for k in 0..self.nrows() {
            let d = self.direction(k);
            out[r0 + k] = if k < 3 {
                d.dot(&a.linear)
            } else {
                d.dot(&a.angular)
            };
        }
    }
}

/// The orthonormal row directions of a contact configuration (rows of the matrix).
fn directions(c: &ContactConfig) -> Result<Matrix3<f64>, ControlError> {
    let invalid = |why: &str| ControlError::Invalid {
        what: format!("directions of contact '{}'", c.name),
        why: why.into(),
    };
    match (&c.directions, &c.normal) {
        (Some(_), Some(_)) => Err(invalid("give either 'directions' or 'normal', not both")),
        (None, None) => Ok(Matrix3::identity()),
        (Some(d), None) => {
            if !d.iter().flatten().all(|x| x.is_finite()) {
                return Err(ControlError::NonFinite(format!(
                    "the directions of contact '{}'",
                    c.name
                )));
            }
            let m = Matrix3::from_row_slice(&[d[0], d[1], d[2]].concat());
            if (m * m.transpose() - Matrix3::identity()).norm() > 1e-6 {
                return Err(invalid("the three directions must be orthonormal"));
            }
            Ok(m)
        }
        (None, Some(n)) => {
            let n = Vector3::from(*n);
            if !n.iter().all(|x| x.is_finite()) {
                return Err(ControlError::NonFinite(format!(
                    "the normal of contact '{}'",
                    c.name
                )));
            }
            let norm = n.norm();
            if norm < 1e-9 {
                return Err(invalid("the normal is zero"));
            }
            let n = n / norm;
            // A tangent: the world axis least aligned with the normal, made orthogonal.
            let axis = if n.x.abs() < 0.6 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let t1 = (axis - n * n.dot(&axis)).normalize();
            let t2 = n.cross(&t1);
            Ok(Matrix3::from_rows(&[
                n.transpose(),
                t1.transpose(),
                t2.transpose(),
            ]))
        }
    }
}
