//! Rotation matrices: symmetric congruence, roll-pitch-yaw and quaternions.

use nalgebra::{Matrix3, UnitQuaternion};

/// `R·S·Rᵀ` for a symmetric `S`: `R·S`, then the six distinct entries of the product by `Rᵀ`
/// (45 products instead of 54).
#[inline]
pub fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let rs = r * s;
    let e = |i: usize, j: usize| rs.row(i).dot(&r.row(j));
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`, the URDF and ROS convention.
pub fn rpy_to_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The rotation of a unit quaternion given as `[x, y, z, w]` (Pinocchio's order in `q`).
#[inline]
pub fn quaternion_to_matrix(xyzw: [f64; 4]) -> Matrix3<f64> {
    let [x, y, z, w] = xyzw;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    Matrix3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

/// The quaternion `[x, y, z, w]` of a rotation matrix, with `w ≥ 0`.
pub fn matrix_to_quaternion(r: &Matrix3<f64>) -> [f64; 4] {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    let q = UnitQuaternion::from_rotation_matrix(&rot);
    let c = q.coords; // [x, y, z, w]
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_round_trip() {
        let r = rpy_to_matrix([0.3, -0.4, 2.9]);
        let q = matrix_to_quaternion(&r);
        assert!((quaternion_to_matrix(q) - r).norm() < 1e-14);
    }
}
