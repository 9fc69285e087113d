//! The partial force controller of Del Prete et al., "Partial Force Control of Constrained
//! Floating-Base Robots" (eq. 2), and the Zenoh node that serves it.
//!
//! ```text
//! τ* = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)                 N_s = I − J_s⁺J_s
//! q̈ᵢ = q̈ᵢ₊₁ + (Jᵢ N_p(i))⁺ (ẍᵢ* − J̇ᵢq̇ − Jᵢ q̈ᵢ₊₁)          J_N = J_c, ẍ_N* = 0
//! ```
//!
//! - [`Controller`]: the model, its data and state, and the parts it owns — the settings,
//!   the contact set (contacts whose rows are supporting, `J_s`, or force-controlled, `J_f`,
//!   with force feedback and smooth transitions), the task stack (motion tasks in strict
//!   priority) and the workspace of the step: the hierarchy for `q̈₁`, one RNEA call for
//!   `M q̈₁ + h`, the law for τ. No allocation in a step. A run-time change
//!   ([`Controller::apply`], [`Controller::apply_all`]) is all or nothing.
//! - Baselines: [`pfc_proto::config::ControlMode::Righetti`] (every row supporting) and
//!   [`pfc_proto::config::TransitionMode::Hard`] (contacts switched in one step).
//! - [`node`]: the Zenoh node serving the controller (feature `node`).
//!
//! The modules are private; what users need is re-exported here.
#![warn(missing_docs)]
// Row loops index several per-row arrays (modes, targets, support flags) at once.
#![allow(clippy::needless_range_loop)]

mod certificate;
mod contact;
mod controller;
mod error;
mod force_feedback;
mod frame_point;
mod hierarchy;
mod law;
mod limits;
#[cfg(feature = "node")]
pub mod node;
mod qp;
mod support;
mod task;
mod trajectory;

pub use certificate::{ContactCertificate, TorqueCertificate};
pub use contact::{Contact, Phase, RowMode};
pub use controller::validate::{check_gain, check_sizes, check_stack};
pub use controller::{
    check_force_gains, check_limits_within, check_settings, check_state, ControlOutput, Controller,
    RowInfo, MAX_CONTACTS, MAX_TASKS,
};
pub use error::{ControlError, NumericalError};
pub use force_feedback::RowFeedback;
pub use frame_point::sole_frame;
pub use hierarchy::{Hierarchy, LevelReport};
pub use law::{QpInfo, QpOutcome, SupportRow, TorqueSolver};
pub use limits::{Margins, WrenchLimits, WrenchRow, MAX_CONTACT_ROWS, MAX_FACES, MAX_SOLE_EDGES};
pub use qp::{ActiveSetQp, QpError, QpProblem, QpReport, QpStatus};
pub use task::{check_gains, Task, TaskSpec};
pub use trajectory::{MinJerk, MinJerk3, RotationRamp, Sample};
