//! Why the controller refused a configuration or a step.

use pfc_dynamics::linalg::LinalgError;

/// A refused configuration change, or a failed control step. On any of these the controller
/// keeps its previous configuration and publishes no torque from the failed step.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ControlError {
    /// A frame name the model does not have.
    #[error("unknown frame '{0}'")]
    UnknownFrame(String),
    /// A contact name not in the stack.
    #[error("unknown contact '{0}'")]
    UnknownContact(String),
    /// A task name not in the stack.
    #[error("unknown task '{0}'")]
    UnknownTask(String),
    /// Two contacts or two tasks with one name.
    #[error("the name '{0}' is used twice")]
    DuplicateName(String),
    /// A vector or index of the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    WrongDimension {
        /// What was wrong.
        what: String,
        /// Expected size.
        expected: usize,
        /// Size given.
        got: usize,
    },
    /// A state the controller cannot step: wrong sizes, a non-finite number, a base
    /// quaternion not of norm 1, a non-finite measured wrench (or, from the node, a time
    /// before the last state's).
    #[error("invalid state: {0}")]
    InvalidState(String),
    /// A NaN or infinite number in a request.
    #[error("non-finite number in {0}")]
    NonFinite(String),
    /// A negative (or otherwise invalid) gain or duration.
    #[error("invalid value for {what}: {value} ({why})")]
    InvalidValue {
        /// Which value.
        what: String,
        /// The value.
        value: f64,
        /// Why it is refused.
        why: String,
    },
    /// A target beyond the configured safety limits.
    #[error("{what} = {value} is beyond the limit {limit} (settings.{setting})")]
    AboveLimit {
        /// Which target.
        what: String,
        /// The value asked.
        value: f64,
        /// The configured limit.
        limit: f64,
        /// The setting that holds the limit (`max_force`, `com_bounds`, ...).
        setting: &'static str,
    },
    /// A new stack whose safety limits are looser than the ones the controller was built with.
    #[error("settings.{setting}: {why}; safety limits may be tightened at run time, not loosened")]
    LimitLoosened {
        /// The setting.
        setting: &'static str,
        /// What the new stack asks and what the limit is.
        why: String,
    },
    /// A malformed task or contact description.
    #[error("invalid {what}: {why}")]
    Invalid {
        /// What is invalid.
        what: String,
        /// Why.
        why: String,
    },
    /// The supporting rows cannot hold the floating base: `rank(J_s[:, 0..6]) < 6`, so
    /// `rank(N_sᵀSᵀ) < rank(N_s)` and eq. (2) has no solution.
    #[error("the supporting rows cannot hold the floating base: the base columns of J_s have rank {rank} < 6 (keep at least one foot, or three non-collinear points, supporting)")]
    CannotHoldBase {
        /// Rank of the base columns of `J_s`.
        rank: usize,
    },
    /// Too many contacts or rows for the preallocated workspace.
    #[error("{what} exceeds the controller's capacity of {capacity}")]
    Capacity {
        /// What overflowed.
        what: String,
        /// The capacity.
        capacity: usize,
    },
    /// A numerical failure in a step (a decomposition failed or a torque came out non-finite).
    #[error("numerical failure: {0}")]
    Numerical(#[from] NumericalError),
}

/// What failed numerically in a control step.
#[derive(Debug, thiserror::Error, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum NumericalError {
    /// A decomposition ([`Cod`](pfc_dynamics::linalg::Cod)) of the hierarchy or of the torque
    /// solve refused its input or failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The torque of a joint came out non-finite.
    #[error("non-finite torque on joint {joint}")]
    NonFiniteTorque {
        /// The joint (0-based, in joint order).
        joint: usize,
    },
}

impl From<LinalgError> for ControlError {
    fn from(e: LinalgError) -> Self {
        Self::Numerical(e.into())
    }
}
