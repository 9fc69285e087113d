//! The workspace of the algorithms: every buffer they need, allocated once.

use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};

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
    pub(crate) ycrb: Vec<Inertia>,
    pub(crate) yaba: Vec<Matrix6<f64>>,
    pub(crate) pa: Vec<Vector6<f64>>,
    pub(crate) c: Vec<Motion>,
    pub(crate) u: Vec<Vector6<f64>>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u_tau: Vec<f64>,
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
            ycrb: vec![Inertia::zero(); nj],
            yaba: vec![Matrix6::zeros(); nj],
            pa: vec![Vector6::zeros(); nj],
            c: vec![Motion::zero(); nj],
            u: vec![Vector6::zeros(); nj],
            d_inv: vec![0.0; nj],
            u_tau: vec![0.0; nj],
            sub_mass: vec![0.0; nj],
            sub_mc: vec![Vector3::zeros(); nj],
        }
    }
}
