//! Articulated-body inertias: symmetric 6×6 blocks that are not rigid-body inertias.

use nalgebra::{Matrix3, Matrix6};

use super::{rotate_symmetric, skew, Force, Inertia, InertiaMoments, Motion, Se3};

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
    use super::super::fixtures::{sample_inertia, sample_se3};
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn articulated_inertia_acts_as_its_dense_matrix() {
        let m = sample_se3();
        let i = sample_inertia();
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
}
