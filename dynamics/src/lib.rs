//! Floating-base rigid-body dynamics with a Pinocchio-style `Model` / `Data` split.
//!
//! A [`Model`] is the constant description of a robot (kinematic tree, inertias, frames); a
//! [`Data`] built from it with [`Data::new`] holds every buffer the algorithms need, so no
//! algorithm allocates. Conventions are Pinocchio's, so results compare one to one:
//!
//! - `q = [p (3), quaternion x y z w (4), joints]` (nq = n + 7) for a free-flyer root,
//!   `v = [linear (3), angular (3), joint rates]` (nv = n + 6), the base twist in the base's
//!   local frame; a continuous joint takes one angle in `q`.
//! - 6-vectors and Jacobian rows are linear first. Contact quantities are usually wanted in
//!   [`ReferenceFrame::LocalWorldAligned`].
//! - `J̇·q̇` is the *classical* acceleration of a point ([`frame_classical_acceleration`]).
//! - SI units; gravity `[0, 0, −9.81]`.
//!
//! ```
//! use pfc_dynamics::{models, rnea, Data};
//! let model = models::coman23();
//! let mut data = Data::new(&model);
//! let q = model.neutral();
//! let zero = nalgebra::DVector::zeros(model.nv);
//! let tau = rnea(&model, &mut data, &q, &zero, &zero);
//! // Standing still, the base must carry the whole weight: τ_z = m·g.
//! assert!((tau[2] - model.total_mass() * 9.81).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

mod aba;
pub mod collision;
mod com;
mod configuration;
mod crba;
mod data;
mod error;
pub mod feet;
mod frame_point;
mod frames;
mod inertia_check;
mod joint;
mod kinematics;
pub mod linalg;
mod model;
pub mod models;
mod rnea;
pub mod spatial;
pub mod srdf;
pub mod stand;
pub mod tree_cholesky;
pub mod urdf;
pub mod visual;

pub use aba::aba;
pub use com::{center_of_mass, com_from_kinematics, jacobian_center_of_mass, update_com_jacobian};
pub use configuration::{
    difference, integrate, non_unit_base_quaternion, normalize, UNIT_QUATERNION_TOLERANCE,
};
pub use crba::crba;
pub use data::Data;
pub use error::{ModelError, ModelWarning};
pub use frame_point::FramePoint;
pub use frames::{
    compute_joint_jacobians, frame_acceleration, frame_classical_acceleration, frame_jacobian,
    frame_velocity, kinematics_for_control, update_frame_placement, update_frame_placements,
    update_joint_jacobians, ReferenceFrame,
};
pub use inertia_check::{check_inertia, inertia_warnings, INERTIA_RTOL};
pub use joint::{axis_angle, JointKind, JointLimits, JointModel};
pub use kinematics::{forward_kinematics, forward_kinematics_acc, forward_kinematics_vel};
pub use model::{Frame, FrameKind, Joint, Model, STANDARD_GRAVITY};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea, rnea_no_gravity};
pub use spatial::{Force, Inertia, Motion, Se3};
