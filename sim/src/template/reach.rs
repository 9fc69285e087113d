//! Where the wall templates' hand goes, and how hard it may push there.
//!
//! The hand's target is beside and in front of its shoulder, at a fraction of the arm's length
//! along `(0.35, −0.55, −0.55)` in the robot's forward, left and up axes (0.85 of the length;
//! less when the arm's joints do not reach it or do not hold the push there). The push is coman23's 20 N scaled by the mass, capped at what the arm's joints
//! hold there: at the reached pose (the arm's joints alone moved, by damped least squares),
//! each joint `j` spends `|g_j|` on the arm's weight and `|J_y,j|·F` on a push `F` along the
//! wall's normal, and may spend half its URDF effort limit.

use nalgebra::{DMatrix, DVector, Vector3};
use pfc_dynamics::{compute_joint_jacobians, generalized_gravity, Data, FramePoint};

use super::{RobotSetup, TemplateError};

/// The hand's target and push.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// Where the hand goes (it stops there, short of the wall), m.
    pub target: Vector3<f64>,
    /// The fraction of the arm's length it is from the shoulder.
    pub fraction: f64,
    /// The force it pushes with along the wall's normal, N.
    pub force: f64,
    /// The largest push the arm's joints hold there, N.
    pub capacity: f64,
}

/// The direction of the reach from the shoulder, per arm's length (norm 0.85), along the
/// robot's forward, left and up.
const DIRECTION: [f64; 3] = [0.35 / 0.85, -0.55 / 0.85, -0.55 / 0.85];

/// The hand's target and push for `setup` (see the module).
pub fn reach(setup: &RobotSetup) -> Result<Reach, TemplateError> {
    let model = &setup.model;
    let hand = FramePoint::origin(model.frame_id(&setup.hand).expect("measured"));
    let mut data = Data::new(model);
    let wanted = 20.0 * setup.mass / pfc_dynamics::models::coman23().total_mass();
    let mut best: Option<Reach> = None;
    // From 0.85 of the arm's length down to half, the first that pushes the scaled 20 N, else
    // the one that pushes most.
    for step in 0..8 {
        let fraction = 0.85 - 0.05 * step as f64;
        let [f, l, u] = DIRECTION;
        let direction = setup.forward * f + setup.left * l + Vector3::z() * u;
        let target = setup.shoulder + direction * (fraction * setup.arm_length);
        let Some(q) = solve_arm(setup, &hand, &mut data, &target) else {
            continue;
        };
        let (lo, hi) = capacity(setup, &hand, &mut data, &q);
        let force = wanted.min(0.5 * hi);
        if force < lo.max(1.0) || best.as_ref().is_some_and(|b| b.force >= force) {
            continue;
        }
        best = Some(Reach {
            target,
            fraction,
            force,
            capacity: hi,
        });
        if force >= wanted {
            break;
        }
    }
    best.ok_or_else(|| {
        TemplateError::NoHand(format!(
            "the hand '{}' reaches no point from half to 0.85 of its arm's length from the \
             shoulder where its joints, within their limits, push a wall with 1 N (at 80 % of \
             their effort limits, their weight included); pass --hand FRAME",
            setup.hand
        ))
    })
}

/// The arm's joints' configuration that puts the hand at `target` (to 0.1 mm) within their
/// limits, from the standing pose, if any.
fn solve_arm(
    setup: &RobotSetup,
    hand: &FramePoint,
    data: &mut Data,
    target: &Vector3<f64>,
) -> Option<DVector<f64>> {
    let model = &setup.model;
    let mut q = setup.standing.q.clone();
    // Off a straight arm's singularity: each arm joint 0.3 rad towards the middle of its
    // range (a finite one).
    for &j in &setup.arm_joints {
        let joint = &model.joints[j];
        let l = &joint.limits;
        let mid = 0.5 * (l.lower + l.upper);
        if mid.is_finite() {
            let x = q[joint.idx_q];
            q[joint.idx_q] = x + (mid - x).clamp(-0.3, 0.3);
        }
    }
    let mut jac = DMatrix::zeros(6, model.nv);
    let cols: Vec<usize> = setup
        .arm_joints
        .iter()
        .map(|&j| model.joints[j].idx_v)
        .collect();
    for _ in 0..500 {
        compute_joint_jacobians(model, data, &q);
        let e = target - hand.placement(model, data).translation;
        if e.norm() < 1e-4 {
            return Some(q);
        }
        hand.jacobian(model, data, &mut jac);
        let j_arm = DMatrix::from_fn(3, cols.len(), |r, c| jac[(r, cols[c])]);
        let damped = &j_arm * j_arm.transpose() + DMatrix::identity(3, 3) * 1e-4;
        let step = j_arm.transpose()
            * damped
                .lu()
                .solve(&DVector::from_column_slice(e.as_slice()))?;
        for (k, &j) in setup.arm_joints.iter().enumerate() {
            let joint = &model.joints[j];
            let l = &joint.limits;
            let x = q[joint.idx_q] + step[k].clamp(-0.2, 0.2);
            q[joint.idx_q] = x.clamp(l.lower, l.upper);
        }
    }
    None
}

/// The range `[lo, hi]` of pushes `F` on the wall (to the robot's right, the wall pushing the
/// hand to its left) the arm's joints hold at `q` (see the module): `|g_j − J_y,j·F| ≤ 0.8·e_j`
/// for every arm joint `j` of effort limit `e_j` (the rest left for the motion).
fn capacity(
    setup: &RobotSetup,
    hand: &FramePoint,
    data: &mut Data,
    q: &DVector<f64>,
) -> (f64, f64) {
    let model = &setup.model;
    let g = generalized_gravity(model, data, q).clone();
    compute_joint_jacobians(model, data, q);
    let mut jac = DMatrix::zeros(6, model.nv);
    hand.jacobian(model, data, &mut jac);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for &j in &setup.arm_joints {
        let joint = &model.joints[j];
        let column = jac.fixed_view::<3, 1>(0, joint.idx_v);
        let (lever, g) = (column.dot(&setup.left), g[joint.idx_v]);
        let e = 0.8 * joint.limits.effort;
        if lever.abs() < 1e-9 {
            if g.abs() > e {
                return (f64::INFINITY, 0.0);
            }
            continue;
        }
        let (a, b) = ((g - e) / lever, (g + e) / lever);
        lo = lo.max(a.min(b));
        hi = hi.min(a.max(b));
    }
    (lo, hi)
}
