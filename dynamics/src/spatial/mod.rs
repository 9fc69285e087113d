//! Spatial algebra: rigid transforms, motions (twists), forces (wrenches) and rigid-body inertias.
//!
//! Conventions follow Pinocchio: a 6-vector is stored **linear part first**, `[v; ω]` for a
//! motion and `[f; n]` for a force. A motion or force "in frame A" is expressed in A's axes and
//! taken at A's origin. `a_m_b` (an [`Se3`]) maps coordinates in frame B to coordinates in frame A:
//! `p_a = R·p_b + t`.
//!
//! One concept per file: [`Se3`] (`se3.rs`), [`Motion`] and [`Force`] (`vector.rs`), the
//! rigid-body inertias [`Inertia`] and [`InertiaMoments`] (`inertia.rs`), the ABA's
//! [`ArticulatedInertia`] (`articulated.rs`), and the rotation helpers (`rotation.rs`).

mod articulated;
mod inertia;
mod rotation;
mod se3;
mod vector;

pub use articulated::ArticulatedInertia;
pub use inertia::{Inertia, InertiaMoments};
pub use rotation::{matrix_to_quaternion, quaternion_to_matrix, rotate_symmetric, rpy_to_matrix};
pub use se3::Se3;
pub use vector::{Force, Motion};

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix `[x]×` with `[x]×·y = x × y`.
#[inline]
pub fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// Fixtures shared by the tests of the spatial types.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::{Inertia, Se3};
    use nalgebra::{Matrix3, Vector3};

    pub fn sample_se3() -> Se3 {
        Se3::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -1.1, 2.0])
    }

    pub fn sample_inertia() -> Inertia {
        Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        )
    }
}
