//! The rank decision of the decompositions.

/// When a singular value (or, in [`Cod`](super::Cod), a pivot `|R_kk|` of the rank-revealing
/// QR, with `|R₀₀|` in the role of `σ_max`) counts as zero.
///
/// `σᵢ` is treated as zero when
///
/// ```text
/// σᵢ ≤ max(rtol·σ_max, atol)
/// ```
///
/// so the numerical rank is `r = #{ i : σᵢ > max(rtol·σ_max, atol) }` and every pseudo-inverse
/// built from the decomposition is the *truncated* one, `A⁺ = Σ_{i<r} vᵢ uᵢᵀ / σᵢ`.
///
/// Defaults ([`Tolerance::DEFAULT`]): `rtol = 1e-10`, `atol = 1e-12`.
///
/// - `rtol = 1e-10`. The singular values that are exactly zero in theory come out of a backward
///   stable computation at `≈ c·ε·σ_max`, with `ε = 2.2e-16` and `c` a modest factor (the
///   dimension, and the conditioning of whatever built the matrix, e.g. `N_s = I − J_s⁺J_s`):
///   `1e-16..1e-13·σ_max` in practice, e.g. the six ~1e-16 values of the 29×23 `N_sᵀSᵀ` in
///   double support. `1e-10` sits three or more orders of magnitude above that noise and three or
///   more below the genuine small values of well-scaled robot Jacobians (`σ ≳ 1e-6`, `σ_max ~ 1`),
///   which are kept.
/// - `atol = 1e-12` is an absolute floor for the matrices of the controller, whose entries are
///   `O(1)` (Jacobians in metres and radians, projectors). It matters only when the whole matrix
///   is noise, e.g. a task Jacobian projected into the null space of a task it fully conflicts
///   with (`J N_p ≈ 1e-16`): the relative rule alone would invert that noise. For a matrix of an
///   arbitrary scale use [`Tolerance::relative`].
///
/// The zero matrix has rank 0 under any tolerance (`0 ≤ 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance, a fraction of the largest singular value (dimensionless, ≥ 0).
    pub rtol: f64,
    /// Absolute tolerance, in the units of the matrix entries (≥ 0).
    pub atol: f64,
}

impl Tolerance {
    /// `rtol = 1e-10`, `atol = 1e-12`: see the type documentation for the reasons.
    pub const DEFAULT: Tolerance = Tolerance {
        rtol: 1e-10,
        atol: 1e-12,
    };

    /// A tolerance with both parts given.
    pub const fn new(rtol: f64, atol: f64) -> Self {
        Self { rtol, atol }
    }

    /// A purely relative tolerance (`atol = 0`), independent of the scale of the matrix.
    pub const fn relative(rtol: f64) -> Self {
        Self { rtol, atol: 0.0 }
    }

    /// The cut `max(rtol·σ_max, atol)`: singular values at or below it count as zero.
    pub fn threshold(&self, sigma_max: f64) -> f64 {
        (self.rtol * sigma_max).max(self.atol)
    }
}

impl Default for Tolerance {
    fn default() -> Self {
        Self::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::Tolerance;

    #[test]
    fn threshold_is_the_larger_of_the_two_parts() {
        let t = Tolerance::DEFAULT;
        assert_eq!(t, Tolerance::default());
        assert_eq!(t.threshold(2.0), 2e-10);
        assert_eq!(t.threshold(1e-5), 1e-12);
        assert_eq!(t.threshold(0.0), 1e-12);
        assert_eq!(Tolerance::relative(0.5).threshold(4.0), 2.0);
        assert_eq!(Tolerance::new(0.0, 1.0).threshold(1e9), 1.0);
    }
}
