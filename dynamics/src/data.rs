//! The workspace of the algorithms: every buffer they need, allocated once.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::model::Model;
use crate::spatial::{ArticulatedInertia, Force, InertiaMoments, Motion, Se3};

/// Preallocated results and scratch memory of the algorithms for one [`Model`], as Pinocchio's
/// `Data`. Build it once with [`Data::new`]; no algorithm allocates afterwards.
///
/// Per-joint vectors are indexed by joint (0 is the universe). Names say the frames:
/// `o_m_i` is the placement of joint frame `i` in the world, `li_m_i` relative to its parent.
#[derive(Clone, Debug)]
pub struct Data {
    /// `λ(i)_m_i`: placement of each joint frame in its parent's frame.
    pub li_m_i: Vec<Se3>,
    /// `o_m_i`: placement of each joint frame in the world.
    pub o_m_i: Vec<Se3>,
    /// Spatial velocity of each body, in its joint frame.
    pub v: Vec<Motion>,
    /// Spatial acceleration of each body, in its joint frame (without gravity).
    pub a: Vec<Motion>,
    /// Spatial acceleration of each body with gravity as a fictitious base acceleration.
    pub a_gf: Vec<Motion>,
    /// Spatial force each body receives from its parent (RNEA), in its joint frame.
    pub f: Vec<Force>,
    /// `o_m_f`: placement of each frame in the world (see [`crate::update_frame_placements`]).
    pub o_m_f: Vec<Se3>,
    /// Generalized forces of [`crate::rnea`] (nv).
    pub tau: DVector<f64>,
    /// Bias forces `h(q, v)` of [`crate::nonlinear_effects`] (nv).
    pub nle: DVector<f64>,
    /// Generalized gravity `g(q)` of [`crate::generalized_gravity`] (nv).
    pub g: DVector<f64>,
    /// Joint-space inertia matrix `M(q)` of [`crate::crba`] (nv × nv, both triangles filled).
    ///
    /// [`crate::crba`] writes only the entries that can be non-zero (DoF pairs where one is an
    /// ancestor of the other); the others are zero from `Data::new`. Copy `M` before
    /// modifying it in place.
    pub m: DMatrix<f64>,
    /// Accelerations of [`crate::aba`] (nv).
    pub ddq: DVector<f64>,
    /// Joint Jacobians in the world frame, linear rows first (6 × nv), from
    /// [`crate::compute_joint_jacobians`]: column `k` is the world-frame spatial motion of DoF `k`.
    pub j: DMatrix<f64>,
    /// Centre of mass in the world, m.
    pub com: Vector3<f64>,
    /// Velocity of the centre of mass in the world, m/s.
    pub vcom: Vector3<f64>,
    /// Acceleration of the centre of mass in the world, m/s².
    pub acom: Vector3<f64>,
    /// Jacobian of the centre of mass (3 × nv).
    pub jcom: DMatrix<f64>,
    /// Total mass of the model, kg.
    pub mass: f64,
    /// Composite inertias of the CRBA, moments about the world origin.
    pub(crate) ycrb: Vec<InertiaMoments>,
    /// CRBA force columns `F_k = Ic·J_k` (world frame), one per DoF.
    pub(crate) crb_f: Vec<Force>,
    /// ABA: articulated inertias `IA_i` (joint frames).
    pub(crate) yaba: Vec<ArticulatedInertia>,
    /// ABA: articulated bias forces `pA_i` (joint frames).
    pub(crate) pa: Vec<Force>,
    /// ABA: bias accelerations `c_i = v_i ×ₘ S_i q̇_i` (joint frames).
    pub(crate) c: Vec<Motion>,
    /// ABA: `U_i = IA_i S_i`.
    pub(crate) u: Vec<Force>,
    /// ABA: `D_i⁻¹`.
    pub(crate) d_inv: Vec<f64>,
    /// ABA: `u_i = τ_i − S_iᵀ pA_i`.
    pub(crate) u_tau: Vec<f64>,
    /// Generalized gravity: forces on each subtree in the world frame.
    pub(crate) of: Vec<Force>,
    pub(crate) sub_mass: Vec<f64>,
    pub(crate) sub_mc: Vec<Vector3<f64>>,
}

impl Data {
    /// Allocates every buffer the algorithms need for `model`.
    pub fn new(model: &Model) -> Self {
        let nj = model.njoints();
        let nv = model.nv;
        let mut o_m_i = vec![Se3::identity(); nj];
        o_m_i[0] = Se3::identity();
        Self {
            li_m_i: vec![Se3::identity(); nj],
            o_m_i,
            v: vec![Motion::zero(); nj],
            a: vec![Motion::zero(); nj],
            a_gf: vec![Motion::zero(); nj],
            f: vec![Force::zero(); nj],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            g: DVector::zeros(nv),
            m: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            j: DMatrix::zeros(6, nv),
            com: Vector3::zeros(),
            vcom: Vector3::zeros(),
            acom: Vector3::zeros(),
            jcom: DMatrix::zeros(3, nv),
            mass: model.total_mass(),
            ycrb: vec![InertiaMoments::zero(); nj],
            crb_f: vec![Force::zero(); nv],
            yaba: vec![ArticulatedInertia::default(); nj],
            pa: vec![Force::zero(); nj],
            c: vec![Motion::zero(); nj],
            u: vec![Force::zero(); nj],
            d_inv: vec![0.0; nj],
            u_tau: vec![0.0; nj],
            of: vec![Force::zero(); nj],
            sub_mass: vec![0.0; nj],
            sub_mc: vec![Vector3::zeros(); nj],
        }
    }
}
