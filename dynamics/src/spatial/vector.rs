//! Spatial motions (twists) and forces (wrenches), linear part first.

use nalgebra::{Vector3, Vector6};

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
