//! A compliant-contact simulator for floating-base robots, and the paper's scenarios.
//!
//! - [`Simulator`]: forward dynamics with spring-damper contacts (the paper's 2e5 N/m and
//!   1e3 N·s/m) and Coulomb friction against planes, implicit in the contact terms, torques
//!   held between control updates, force/torque sensors per contact group.
//! - [`scenario`]: the scenario file format (robot, environment, initial state, controller
//!   stack, timed events, pass thresholds) and the shipped `wall` and `switch` scenarios.
//! - [`runner`]: the closed loop with the controller in one process, and its summary.
//! - [`plant`]: how the simulated plant differs from the controller's model (other URDF,
//!   inertial errors, sensor noise and bias, encoder noise, delay, torque errors).
//! - [`sweep`]: a scenario on plants with growing model errors, for four controllers.
//! - [`template`]: the paper's tests generated for any biped from its URDF.
//! - [`fallback`]: the real-time safe fallback's joint damping, capped per joint.
//! - [`pacing`]: lock-step or real time, and the real-time settings.
#![warn(missing_docs)]

pub mod contact;
mod error;
pub mod fallback;
#[cfg(feature = "node")]
pub mod node;
pub mod pacing;
pub mod plant;
pub mod runner;
pub mod scenario;
mod simulator;
pub mod sweep;
pub mod template;
pub mod trace;

pub use contact::{ContactParams, ContactPoint, PairState, Plane, SensorGroup};
pub use error::SimError;
pub use simulator::{Simulator, DEFAULT_DT};
