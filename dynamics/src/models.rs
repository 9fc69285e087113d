//! Built-in robot models.

use crate::error::ModelError;
use crate::model::Model;
use crate::urdf::load_urdf_str;

/// The URDF of `coman23`, the project's own 23-joint humanoid with CoMan's structure
/// (3 torso joints, 4 per arm, 6 per leg), shipped in `dynamics/models/coman23.urdf`.
pub const COMAN23_URDF: &str = include_str!("../models/coman23.urdf");

/// The built-in `coman23` humanoid with a free-flyer root (nq = 30, nv = 29).
///
/// Frames: `l_sole`, `r_sole` (sole centres, z up), their corners `l_sole_front_left`,
/// `l_sole_front_right`, `l_sole_back_left`, `l_sole_back_right` (and `r_…`), and the hands
/// `l_hand`, `r_hand`.
pub fn coman23() -> Model {
    load_urdf_str(COMAN23_URDF).expect("the built-in coman23 URDF is valid")
}

/// A built-in model by name (`coman23`), or else a URDF file path, with a free-flyer root.
pub fn load(name_or_path: &str) -> Result<Model, ModelError> {
    match name_or_path {
        "coman23" => Ok(coman23()),
        path => crate::urdf::load_urdf_file(path),
    }
}
