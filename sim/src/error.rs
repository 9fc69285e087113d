//! Errors of the simulator and of scenario files.

/// Why the simulator or a scenario refused, or a step failed.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// An invalid parameter (step, stiffness, plane, contact point).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// A vector of the wrong size.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimension {
        /// What was wrong.
        what: String,
        /// Expected size.
        expected: usize,
        /// Size given.
        got: usize,
    },
    /// The model computes but cannot be simulated: a warning of the loader that
    /// [prevents simulation](pfc_dynamics::ModelWarning::prevents_simulation) (a negative
    /// mass, a body that is not positive semi-definite, a singular joint).
    #[error("the model cannot be simulated: {}", .0.join("; "))]
    NotSimulable(Vec<String>),
    /// A NaN or infinite number.
    #[error("non-finite {0}")]
    NonFinite(String),
    /// A numerical failure (the system matrix was not positive definite).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A scenario that cannot be run.
    #[error("scenario: {0}")]
    Scenario(String),
    /// The controller refused a change or a step.
    #[error("controller: {0}")]
    Control(String),
}
