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

/// What motions and forces share: the pair `[linear; angular]` of 3-vectors, built from parts
/// or from a 6-vector (linear first), added and accumulated.
macro_rules! six_vector {
    ($t:ident, $what:literal) => {
        impl $t {
            #[doc = concat!("The zero ", $what, ".")]
            #[inline]
            pub fn zero() -> Self {
                Self {
                    linear: Vector3::zeros(),
                    angular: Vector3::zeros(),
                }
            }

            #[doc = concat!("A ", $what, " from its linear and angular parts.")]
            #[inline]
            pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
                Self { linear, angular }
            }

            #[doc = concat!("A ", $what, " from a 6-vector, linear part first.")]
            #[inline]
            pub fn from_vector(x: &Vector6<f64>) -> Self {
                Self {
                    linear: x.fixed_rows::<3>(0).into(),
                    angular: x.fixed_rows::<3>(3).into(),
                }
            }

            /// The 6-vector, linear part first.
            #[inline]
            pub fn to_vector(&self) -> Vector6<f64> {
                let (l, a) = (&self.linear, &self.angular);
                Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
            }
        }

        impl std::ops::Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t {
                    linear: self.linear + o.linear,
                    angular: self.angular + o.angular,
                }
            }
        }

        impl std::ops::AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.linear += o.linear;
                self.angular += o.angular;
            }
        }
    };
}

six_vector!(Motion, "motion");
six_vector!(Force, "force");

/// A spatial motion (twist, spatial velocity or acceleration) `[v; ω]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear part `v` (the velocity of the point at the frame origin), m/s.
    pub linear: Vector3<f64>,
    /// Angular part `ω`, rad/s.
    pub angular: Vector3<f64>,
}

impl Motion {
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

impl std::ops::Mul<f64> for Force {
    type Output = Force;
    #[inline]
    fn mul(self, s: f64) -> Force {
        Force {
            linear: self.linear * s,
            angular: self.angular * s,
        }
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
            rotational: rotate_symmetric(&a_m_b.rotation, &self.rotational),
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

/// A rigid-body inertia by its moments about the frame origin: mass `m`, first moment
/// `h = m·c` and second moment `I_o = I_c − m·[c]×²` (the rotational inertia about the origin).
///
/// As a 6×6 matrix (linear first): `[m·E, −[h]×; [h]×, I_o]`, the same matrix as
/// [`Inertia::matrix`]. Unlike `(m, c, I_c)`, the moments of bodies expressed in one frame
/// simply add, so composite inertias cost ten additions each: the form the world-frame CRBA and
/// ABA accumulate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaMoments {
    /// Mass `m`, kg.
    pub mass: f64,
    /// First moment `h = m·c`, kg·m.
    pub first: Vector3<f64>,
    /// Second moment `I_o` about the frame origin (symmetric), kg·m².
    pub second: Matrix3<f64>,
}

impl Default for InertiaMoments {
    fn default() -> Self {
        Self::zero()
    }
}

impl InertiaMoments {
    /// The moments of nothing.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first: Vector3::zeros(),
            second: Matrix3::zeros(),
        }
    }

    /// The moments of `inertia`: `h = m·c`, `I_o = I_c + m·(|c|²·E − c·cᵀ)` (parallel axes).
    #[inline]
    pub fn from_inertia(inertia: &Inertia) -> Self {
        let (m, c) = (inertia.mass, &inertia.lever);
        let h = c * m;
        let mut second = inertia.rotational - h * c.transpose();
        let shift = h.dot(c);
        second.m11 += shift;
        second.m22 += shift;
        second.m33 += shift;
        Self {
            mass: m,
            first: h,
            second,
        }
    }

    /// These moments, given in frame B, expressed in frame A by `a_m_b = (R, t)`
    /// (Pinocchio's `InertiaTpl::se3Action` in moment form): with `h_R = R·h`,
    /// `h' = h_R + m·t` and `I_o' = R·I_o·Rᵀ − t·h_Rᵀ − h_R·tᵀ − m·t·tᵀ + (2·h_R·t + m·|t|²)·E`,
    /// which is `R·I_o·Rᵀ − [h_R]×[t]× − [t]×[h_R]× − m·[t]×²`.
    #[inline]
    pub fn transformed(&self, a_m_b: &Se3) -> InertiaMoments {
        let (r, t, m) = (&a_m_b.rotation, &a_m_b.translation, self.mass);
        let h_r = r * self.first;
        let first = h_r + t * m;
        // `t·h'ᵀ + h_R·tᵀ` = `t·h_Rᵀ + h_R·tᵀ + m·t·tᵀ`.
        let mut second =
            rotate_symmetric(r, &self.second) - t * first.transpose() - h_r * t.transpose();
        let shift = 2.0 * h_r.dot(t) + m * t.norm_squared();
        second.m11 += shift;
        second.m22 += shift;
        second.m33 += shift;
        InertiaMoments {
            mass: m,
            first,
            second,
        }
    }

    /// `I·m`: the momentum of a body with these moments moving with `m`:
    /// `f = m·v − h × ω`, `n = I_o·ω + h × v`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            linear: m.linear * self.mass - self.first.cross(&m.angular),
            angular: self.second * m.angular + self.first.cross(&m.linear),
        }
    }

    /// The 6×6 spatial inertia matrix `[m·E, −[h]×; [h]×, I_o]` (linear first).
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let (m, h, i) = (self.mass, &self.first, &self.second);
        #[rustfmt::skip]
        let out = Matrix6::new(
            m,    0.0,  0.0,  0.0,   h.z,  -h.y,
            0.0,  m,    0.0,  -h.z,  0.0,  h.x,
            0.0,  0.0,  m,    h.y,   -h.x, 0.0,
            0.0,  -h.z, h.y,  i.m11, i.m12, i.m13,
            h.z,  0.0,  -h.x, i.m21, i.m22, i.m23,
            -h.y, h.x,  0.0,  i.m31, i.m32, i.m33,
        );
        out
    }
}

impl std::ops::AddAssign for InertiaMoments {
    #[inline]
    fn add_assign(&mut self, o: InertiaMoments) {
        self.mass += o.mass;
        self.first += o.first;
        self.second += o.second;
    }
}

/// A symmetric 6×6 spatial inertia in 3×3 blocks, `Y = [A, B; Bᵀ, C]` (linear first): the
/// articulated inertias of the ABA, which are not rigid-body inertias (the projection
/// `IA − U·D⁻¹·Uᵀ` removes the joint's direction).
///
/// A rigid-body inertia has `A = m·E`, `B = −[h]×`, `C = I_o` ([`InertiaMoments`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArticulatedInertia {
    /// `A` (symmetric): the linear-linear block, kg.
    pub a: Matrix3<f64>,
    /// `B`: the linear-angular block, kg·m.
    pub b: Matrix3<f64>,
    /// `C` (symmetric): the angular-angular block, kg·m².
    pub c: Matrix3<f64>,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            c: Matrix3::zeros(),
        }
    }
}

impl ArticulatedInertia {
    /// The spatial inertia of a rigid body: `[m·E, −[h]×; [h]×, I_o]`.
    #[inline]
    pub fn from_rigid(inertia: &Inertia) -> Self {
        let m = InertiaMoments::from_inertia(inertia);
        Self {
            a: Matrix3::from_diagonal_element(m.mass),
            b: -skew(&m.first),
            c: m.second,
        }
    }

    /// `Y·m = (A·v + B·ω, Bᵀ·v + C·ω)`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            linear: self.a * m.linear + self.b * m.angular,
            angular: self.b.tr_mul(&m.linear) + self.c * m.angular,
        }
    }

    /// `Y − u·uᵀ·s`, the rank-one update of the ABA's projection (`u` as a 6-vector).
    #[inline]
    pub fn sub_outer(&mut self, u: &Force, s: f64) {
        let (ul, ua) = (&u.linear, &u.angular);
        self.a.ger(-s, ul, ul, 1.0);
        self.b.ger(-s, ul, ua, 1.0);
        self.c.ger(-s, ua, ua, 1.0);
    }

    /// This inertia, given in frame B, expressed in frame A by `a_m_b = (R, t)`:
    /// `X*·Y·X⁻¹`, with `X⁻¹` the matrix of [`Se3::act_inv_motion`] (Pinocchio's `SE3::act` on
    /// a symmetric 6×6).
    ///
    /// The blocks are first turned into A's axes (`A_R = R·A·Rᵀ`, and `B`, `C` alike), then
    /// the reference point moves from B's origin to A's by `T = [t]×`: `A' = A_R`,
    /// `B' = B_R − A_R·T`, `C' = C_R + T·B_R + (T·B_R)ᵀ − T·A_R·T`. The products by `T` are
    /// cross products (`T·X` crosses `t` with each column of `X`, and `A_R·T = −(T·A_R)ᵀ`):
    /// about 220 products instead of the 430 of two dense 6×6 products.
    #[inline]
    pub fn transformed(&self, a_m_b: &Se3) -> ArticulatedInertia {
        let (r, t) = (&a_m_b.rotation, &a_m_b.translation);
        let a = rotate_symmetric(r, &self.a);
        let b = r * self.b * r.transpose();
        let c = rotate_symmetric(r, &self.c);
        let t_cross = |x: &Matrix3<f64>| {
            Matrix3::from_columns(&[
                t.cross(&x.column(0)),
                t.cross(&x.column(1)),
                t.cross(&x.column(2)),
            ])
        };
        let at = -t_cross(&a).transpose();
        let tb = t_cross(&b);
        let tat = t_cross(&at);
        ArticulatedInertia {
            a,
            b: b - at,
            c: c + tb + tb.transpose() - tat,
        }
    }

    /// The 6×6 matrix `[A, B; Bᵀ, C]`.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.b);
        out.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.b.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.c);
        out
    }
}

impl std::ops::AddAssign for ArticulatedInertia {
    #[inline]
    fn add_assign(&mut self, o: ArticulatedInertia) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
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
    fn articulated_inertia_acts_as_its_dense_matrix() {
        let m = sample_se3();
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        );
        let mut y = ArticulatedInertia::from_rigid(&i);
        assert!((y.matrix() - i.matrix()).norm() < 1e-14);
        // An articulated inertia: the rigid one minus the projection along a joint axis.
        let s = Motion::new(Vector3::zeros(), Vector3::new(0.6, 0.0, 0.8));
        let u = y.mul_motion(&s);
        assert!((u.to_vector() - i.matrix() * s.to_vector()).norm() < 1e-14);
        let d_inv = 1.0 / s.dot(&u);
        y.sub_outer(&u, d_inv);
        let dense = i.matrix() - u.to_vector() * u.to_vector().transpose() * d_inv;
        assert!((y.matrix() - dense).norm() < 1e-14);
        let x = m.act_inv_motion_matrix();
        let expected = x.transpose() * dense * x;
        assert!((y.transformed(&m).matrix() - expected).norm() < 1e-13);
    }

    #[test]
    fn moments_have_the_same_matrix_and_transform_and_add() {
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        );
        let mo = InertiaMoments::from_inertia(&i);
        assert!((mo.matrix() - i.matrix()).norm() < 1e-14);
        let m = sample_se3();
        let moved = mo.transformed(&m);
        assert!((moved.matrix() - i.transformed(&m).matrix()).norm() < 1e-13);
        let v = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.1, -0.7));
        let f = moved.mul_motion(&v).to_vector();
        assert!((f - moved.matrix() * v.to_vector()).norm() < 1e-13);
        let mut sum = mo;
        sum += moved;
        assert!((sum.matrix() - mo.matrix() - moved.matrix()).norm() < 1e-14);
    }

    #[test]
    fn quaternion_round_trip() {
        let r = rpy_to_matrix([0.3, -0.4, 2.9]);
        let q = matrix_to_quaternion(&r);
        assert!((quaternion_to_matrix(q) - r).norm() < 1e-14);
    }
}
