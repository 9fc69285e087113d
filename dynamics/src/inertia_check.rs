//! Physical validity of rigid-body inertias, with a round-off tolerance relative to the
//! inertia's scale.
//!
//! # The rule
//! For a body of mass `m` (kg) and rotational inertia `I_c` about its centre of mass (kg·m²),
//! with principal moments `λ₁ ≤ λ₂ ≤ λ₃` (the eigenvalues of the symmetric part of `I_c`), the
//! scale of the inertia is the 2-norm of its spatial inertia at the centre of mass,
//! `blockdiag(m·E₃, I_c)`, in SI units:
//!
//! ```text
//! s = max(m · (1 m)², |λ₁|, |λ₃|)          tol = 1e-9 · s      (kg·m²)
//! ```
//!
//! and a moment within `tol` of zero *is* zero (round-off). Then:
//!
//! - **refused** ([`check_inertia`], a [`ModelError::BadInertia`]), because nothing can be
//!   computed with it: a non-finite number, or `‖I_c − I_cᵀ‖_F > tol` (a URDF cannot write an
//!   asymmetric inertia; a model built in code can).
//! - **warned** ([`inertia_warnings`], a [`ModelWarning`]), because Pinocchio loads the model
//!   and the algorithms (RNEA, CRBA, the controller) compute with it, but no mass distribution
//!   has it. Stated as a rule: *what Pinocchio accepts and physics does not is a warning*.
//!   - A negative mass, `m < 0`, or a principal moment below zero beyond round-off, `λ₁ < −tol`:
//!     some motion has a negative kinetic energy, so `M` can be indefinite. These
//!     [prevent simulation](ModelWarning::prevents_simulation): the simulator refuses the
//!     model up front, with a typed error.
//!   - The triangle inequality of the principal moments violated beyond round-off,
//!     `λ₃ > λ₁ + λ₂ + tol`, and a rotational inertia without mass, `m = 0` and `λ₃ > 0` (as a
//!     body with mass, its tolerance would be zero). `M` stays positive definite.
//!
//! The URDF loader applies the rule to each link and to each body (the links welded together
//! by fixed joints, which is what moves): a link that is not positive semi-definite inside a
//! body that is gives [`ModelWarning::LinkNotPositiveSemiDefinite`], a body that is not gives
//! [`ModelWarning::NotPositiveSemiDefinite`] naming its links. Beyond single inertias it warns
//! ([`ModelWarning::SingularJoint`], [`crate::Model::singular_joints`]) for a joint that moves
//! nothing with inertia about its axis (`Sᵀ·I_sub·S ≤ 1e-12` for the composite inertia
//! `I_sub` of its subtree at `q = 0`): `M` is singular, so the model computes (RNEA, CRBA, the
//! controller) but cannot be simulated. Examples: iCub's `l_ankle_2` (0.2675 kg,
//! `ixz = 1.35e-20`, the rest 0) has `λ₁ = −1.4e-20`, far inside `tol = 2.7e-10`: a point
//! mass, no warning. Romeo's `romeo_laas_small` base body (5.1 kg) has `λ₁ = −0.021 kg·m²`,
//! 4·10⁶ times its tolerance: it loads with a `NotPositiveSemiDefinite` warning, as in
//! Pinocchio, and the simulator refuses it.

use nalgebra::Matrix3;

use crate::error::{ModelError, ModelWarning};
use crate::spatial::Inertia;

/// The relative round-off tolerance of the inertia checks (see the module documentation).
pub const INERTIA_RTOL: f64 = 1e-9;

/// The principal moments (ascending) of the symmetric part of `i` and the tolerance
/// `INERTIA_RTOL · max(m·(1 m)², |λ₁|, |λ₃|)`, in kg·m².
fn moments_and_tolerance(mass: f64, i: &Matrix3<f64>) -> ([f64; 3], f64) {
    let sym = (i + i.transpose()) * 0.5;
    let e = sym.symmetric_eigenvalues();
    let mut l = [e[0], e[1], e[2]];
    l.sort_by(f64::total_cmp);
    let scale = mass.abs().max(l[0].abs()).max(l[2].abs());
    (l, INERTIA_RTOL * scale)
}

/// Checks what the algorithms need of a rigid-body inertia (see the module documentation for
/// the exact rule): finite numbers and a symmetric rotational inertia, up to round-off.
///
/// # Errors
/// [`ModelError::BadInertia`] naming `body`, saying why.
pub fn check_inertia(body: &str, inertia: &Inertia) -> Result<(), ModelError> {
    let bad = |why: String| ModelError::BadInertia {
        body: body.to_string(),
        why,
    };
    let i = &inertia.rotational;
    if !inertia.mass.is_finite() || !inertia.lever.iter().all(|x| x.is_finite()) {
        return Err(bad("non-finite mass or centre of mass".into()));
    }
    if !i.iter().all(|x| x.is_finite()) {
        return Err(bad("non-finite rotational inertia".into()));
    }
    let (_, tol) = moments_and_tolerance(inertia.mass, i);
    if (i - i.transpose()).norm() > tol {
        return Err(bad("rotational inertia is not symmetric".into()));
    }
    Ok(())
}

/// `Some((λ₁, tol))` if the principal moments of `inertia` are not non-negative up to
/// round-off (`λ₁ < −tol`).
pub(crate) fn negative_moment(inertia: &Inertia) -> Option<(f64, f64)> {
    let (l, tol) = moments_and_tolerance(inertia.mass, &inertia.rotational);
    (l[0] < -tol).then_some((l[0], tol))
}

/// What is computable but not physical in a rigid-body inertia that passed [`check_inertia`]
/// (see the module documentation for the exact rule), the gravest first: a negative mass;
/// the triangle inequality of the principal moments violated; a rotational inertia without
/// mass. Pinocchio accepts all three. A negative principal moment is not reported here, since
/// for a link it depends on the body it is welded into: see [`negative_moment`].
pub fn inertia_warnings(body: &str, inertia: &Inertia) -> Option<ModelWarning> {
    if inertia.mass < 0.0 {
        return Some(ModelWarning::NegativeMass {
            link: body.to_string(),
            mass: inertia.mass,
        });
    }
    let (l, tol) = moments_and_tolerance(inertia.mass, &inertia.rotational);
    if inertia.mass == 0.0 && l[2] > 0.0 {
        return Some(ModelWarning::InertiaWithoutMass {
            body: body.to_string(),
            largest_moment: l[2],
        });
    }
    let excess = l[2] - (l[0] + l[1]);
    if excess > tol {
        return Some(ModelWarning::TriangleInequality {
            body: body.to_string(),
            moments: l,
            excess,
        });
    }
    None
}
