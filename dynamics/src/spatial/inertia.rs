//! Rigid-body spatial inertias, by centre of mass and by moments about the frame origin.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{rotate_symmetric, skew, Force, Motion, Se3};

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

#[cfg(test)]
mod tests {
    use super::super::fixtures::{sample_inertia, sample_se3};
    use super::*;

    #[test]
    fn inertia_product_matches_its_matrix_and_transforms() {
        let i = sample_inertia();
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
    fn moments_have_the_same_matrix_and_transform_and_add() {
        let i = sample_inertia();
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
}
