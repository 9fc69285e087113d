//! Rigid transforms and their actions on motions and forces.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{rpy_to_matrix, skew, Force, Motion};

/// A rigid transform `a_m_b = (R, t)`: `p_a = R·p_b + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation `R` (the axes of B expressed in A).
    pub rotation: Matrix3<f64>,
    /// Translation `t` (the origin of B expressed in A), in metres.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from its rotation and translation.
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// The transform of a URDF `<origin xyz rpy>`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(rpy_to_matrix(rpy), Vector3::from(xyz))
    }

    /// `self · other`: `a_m_c = a_m_b · b_m_c`.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// `self⁻¹ · other`: `b_m_c = (a_m_b)⁻¹ · a_m_c`.
    #[inline]
    pub fn inverse_compose(&self, other: &Se3) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt * other.rotation,
            translation: rt * (other.translation - self.translation),
        }
    }

    /// The inverse transform `(R, t)⁻¹ = (Rᵀ, −Rᵀ·t)`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// A point of B in A: `R·p + t`.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// A motion of B expressed in A: `ω' = R·ω`, `v' = R·v + t × ω'`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        let linear = self.rotation * m.linear + self.translation.cross(&angular);
        Motion { linear, angular }
    }

    /// A motion of A expressed in B (the inverse action): `ω = Rᵀ·ω'`, `v = Rᵀ·(v' − t × ω')`.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
            angular: rt * m.angular,
        }
    }

    /// A force of B expressed in A: `f' = R·f`, `n' = R·n + t × f'`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        let angular = self.rotation * f.angular + self.translation.cross(&linear);
        Force { linear, angular }
    }

    /// A force of A expressed in B (the inverse action).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force {
            linear: rt * f.linear,
            angular: rt * (f.angular - self.translation.cross(&f.linear)),
        }
    }

    /// The 6×6 matrix of [`Se3::act_inv_motion`]: `[Rᵀ, −Rᵀ[t]×; 0, Rᵀ]`.
    ///
    /// Its transpose is the matrix of [`Se3::act_force`].
    #[inline]
    pub fn act_inv_motion_matrix(&self) -> Matrix6<f64> {
        let rt = self.rotation.transpose();
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-(rt * skew(&self.translation))));
        x
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::sample_se3;
    use super::*;

    #[test]
    fn motion_action_matches_its_matrix() {
        let m = sample_se3();
        let x = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.25, 2.0));
        let direct = m.act_inv_motion(&x).to_vector();
        let by_matrix = m.act_inv_motion_matrix() * x.to_vector();
        assert!((direct - by_matrix).norm() < 1e-14);
        let back = m.act_motion(&m.act_inv_motion(&x));
        assert!((back.to_vector() - x.to_vector()).norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_invariant() {
        let m = sample_se3();
        let v = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.1, -0.7));
        let f = Force::new(Vector3::new(-4.0, 1.0, 2.0), Vector3::new(0.2, 0.9, -1.5));
        let p_b = v.dot(&f);
        let p_a = m.act_motion(&v).dot(&m.act_force(&f));
        assert!((p_a - p_b).abs() < 1e-13);
    }
}
