//! The partial force controller of Del Prete et al., "Partial Force Control of Constrained
//! Floating-Base Robots" (eq. 2), and the Zenoh node that serves it.
//!
//! ```text
//! τ* = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)                 N_s = I − J_s⁺J_s
//! q̈ᵢ = q̈ᵢ₊₁ + (Jᵢ N_p(i))⁺ (ẍᵢ* − J̇ᵢq̇ − Jᵢ q̈ᵢ₊₁)          J_N = J_c, ẍ_N* = 0
//! ```
//!
//! - [`Controller`]: contacts ([`contact`]) whose rows are supporting (`J_s`) or
//!   force-controlled (`J_f`), motion tasks ([`task`]) in strict priority, smooth transitions
//!   ([`trajectory`]), and the step: [`hierarchy`] for `q̈₁`, one RNEA call for
//!   `M q̈₁ + h`, [`law`] for τ. No allocation in a step.
//! - Baselines: [`pfc_proto::config::ControlMode::Righetti`] (every row supporting) and
//!   [`pfc_proto::config::TransitionMode::Hard`] (contacts switched in one step).
#![warn(missing_docs)]
// Row loops index several per-row arrays (modes, targets, support flags) at once.
#![allow(clippy::needless_range_loop)]

pub mod certificate;
pub mod contact;
pub mod controller;
pub mod error;
pub mod force_feedback;
pub mod frame_point;
pub mod hierarchy;
pub mod law;
pub mod limits;
#[cfg(feature = "node")]
pub mod node;
pub mod qp;
pub mod support;
pub mod task;
pub mod trajectory;

pub use controller::{ControlOutput, Controller, RowInfo, MAX_CONTACTS, MAX_TASKS};
pub use error::{ControlError, NumericalError};
