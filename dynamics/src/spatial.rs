//! Spatial algebra: rigid transforms, motions (twists), forces (wrenches) and rigid-body inertias.
//!
//! Conventions follow Pinocchio: a 6-vector is stored **linear part first**, `[v; ω]` for a
//! motion and `[f; n]` for a force. A motion or force "in frame A" is expressed in A's axes and
//! taken at A's origin. `a_m_b` (an [`Se3`]) maps coordinates in frame B to coordinates in frame A:
//! `p_a = R·p_b + t`.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// The skew-symmetric matrix `[x]×` with `[x]×·y = x × y`.
#[inline]
pub fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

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

/// A spatial motion (twist, spatial velocity or acceleration) `[v; ω]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear part `v` (the velocity of the point at the frame origin), m/s.
    pub linear: Vector3<f64>,
    /// Angular part `ω`, rad/s.
    pub angular: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// A motion from its linear and angular parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// A motion from a 6-vector `[v; ω]`.
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            linear: x.fixed_rows::<3>(0).into(),
            angular: x.fixed_rows::<3>(3).into(),
        }
    }

    /// The 6-vector `[v; ω]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// The motion cross product `self ×ₘ m = [ω × v_m + v × ω_m; ω × ω_m]`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// The force cross product `self ×* f = [ω × f; ω × n + v × f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// The power `fᵀ·m` of a force on this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion {
            linear: self.linear * s,
            angular: self.angular * s,
        }
    }
}

/// A spatial force (wrench) `[f; n]`, the moment `n` taken at the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Linear part `f`, N.
    pub linear: Vector3<f64>,
    /// Angular part `n` (moment about the frame origin), N·m.
    pub angular: Vector3<f64>,
}

impl Force {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// A force from its linear and angular parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// A force from a 6-vector `[f; n]`.
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            linear: x.fixed_rows::<3>(0).into(),
            angular: x.fixed_rows::<3>(3).into(),
        }
    }

    /// The 6-vector `[f; n]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            linear: self.linear - o.linear,
            angular: self.angular - o.angular,
        }
    }
}

/// A rigid-body spatial inertia: mass `m`, centre of mass `c` and rotational inertia `I_c`
/// about the centre of mass, all in the body frame.
///
/// As a 6×6 matrix (linear first): `[m·E, −m[c]×; m[c]×, I_c − m[c]×[c]×]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass `m`, kg.
    pub mass: f64,
    /// Centre of mass `c` in the body frame, m.
    pub lever: Vector3<f64>,
    /// Rotational inertia `I_c` about the centre of mass, in the body frame's axes, kg·m².
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of nothing.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            lever: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// An inertia from its mass, centre of mass and rotational inertia about the centre of mass.
    pub fn new(mass: f64, lever: Vector3<f64>, rotational: Matrix3<f64>) -> Self {
        Self {
            mass,
            lever,
            rotational,
        }
    }

    /// `I·m`: the momentum of a body with this inertia moving with motion `m`.
    ///
    /// `f = m·(v − c × ω)`, `n = I_c·ω + c × f`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        let linear = (m.linear - self.lever.cross(&m.angular)) * self.mass;
        let angular = self.rotational * m.angular + self.lever.cross(&linear);
        Force { linear, angular }
    }

    /// This inertia, given in frame B, expressed in frame A by `a_m_b`: `(m, R·c + t, R·I_c·Rᵀ)`.
    #[inline]
    pub fn transformed(&self, a_m_b: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            lever: a_m_b.act_point(&self.lever),
            rotational: a_m_b.rotation * self.rotational * a_m_b.rotation.transpose(),
        }
    }

    /// The inertia of two bodies rigidly joined, both expressed in the same frame
    /// (parallel-axis theorem about the joint centre of mass).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia {
                mass: 0.0,
                lever: Vector3::zeros(),
                rotational: self.rotational + other.rotational,
            };
        }
        let lever = (self.lever * self.mass + other.lever * other.mass) / mass;
        let shift = |i: &Inertia| {
            let d = i.lever - lever;
            let sd = skew(&d);
            i.rotational - sd * sd * i.mass
        };
        Inertia {
            mass,
            lever,
            rotational: shift(self) + shift(other),
        }
    }

    /// The 6×6 spatial inertia matrix about the frame origin (linear first).
    pub fn matrix(&self) -> Matrix6<f64> {
        let m = self.mass;
        let sc = skew(&self.lever);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sc * m));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(sc * m));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.rotational - sc * sc * m));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> Se3 {
        Se3::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -1.1, 2.0])
    }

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

    #[test]
    fn inertia_product_matches_its_matrix_and_transforms() {
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        );
        let v = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.1, -0.7));
        let f = i.mul_motion(&v).to_vector();
        assert!((f - i.matrix() * v.to_vector()).norm() < 1e-14);
        // Expressing the inertia in A: I_A = X*·I_B·X⁻¹.
        let m = sample_se3();
        let x_inv = m.act_inv_motion_matrix();
        let expected = x_inv.transpose() * i.matrix() * x_inv;
        assert!((i.transformed(&m).matrix() - expected).norm() < 1e-13);
    }

    #[test]
    fn combined_inertia_is_the_sum_of_matrices() {
        let a = Inertia::new(1.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 0.01);
        let b = Inertia::new(
            3.0,
            Vector3::new(-0.2, 0.3, 0.1),
            Matrix3::identity() * 0.02,
        );
        let sum = a.matrix() + b.matrix();
        assert!((a.combined(&b).matrix() - sum).norm() < 1e-14);
    }

    #[test]
    fn quaternion_round_trip() {
        let r = rpy_to_matrix([0.3, -0.4, 2.9]);
        let q = matrix_to_quaternion(&r);
        assert!((quaternion_to_matrix(q) - r).norm() < 1e-14);
    }
}
