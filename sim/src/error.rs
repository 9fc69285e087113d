//! Errors of the simulator and of scenario files.

use pfc_dynamics::linalg::LinalgError;
use pfc_service::ControlError;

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
    /// A numerical failure: the factorisation of the implicit step's system matrix failed
    /// (it was not positive definite), with the state the step started from.
    #[error(
        "numerical failure: factorising the step's system matrix at t = {t:.4} s (q finite: \
         {q_finite}, |v|∞ = {v_max:.3e}, τ finite: {tau_finite}, |τ|∞ = {tau_max:.3e}): {source}"
    )]
    Numerical {
        /// What the factorisation reported.
        source: LinalgError,
        /// The sim time of the step, s.
        t: f64,
        /// Whether every number of `q` was finite.
        q_finite: bool,
        /// The largest velocity magnitude, `|v|∞`.
        v_max: f64,
        /// Whether every torque was finite.
        tau_finite: bool,
        /// The largest torque magnitude, `|τ|∞`, N·m.
        tau_max: f64,
    },
    /// A scenario that cannot be run.
    #[error("scenario: {0}")]
    Scenario(String),
    /// The controller refused a change or a step.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
}
