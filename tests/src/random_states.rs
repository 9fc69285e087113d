//! Random states of a model (from the shared generator [`crate::rng`]), the dynamics tests'
//! models, and the relative error they are compared by (feature `robot`).

use nalgebra::DVector;
use pfc_dynamics::{JointModel, Model};

pub use crate::rng::SplitMix64 as Rng;

/// `n` values uniform in `[−scale, scale)`.
pub fn random_vector(rng: &mut Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.symmetric() * scale)
}

/// A random configuration: base anywhere within a metre, random unit quaternion, joints in
/// ±1.5 (rad or m × 0.2 for prismatic joints).
pub fn random_q(model: &Model, rng: &mut Rng) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    for joint in &model.joints[1..] {
        let i = joint.idx_q;
        match joint.model {
            JointModel::FreeFlyer => {
                for k in 0..3 {
                    q[i + k] = rng.symmetric();
                }
                let mut quat = [0.0; 4];
                for x in &mut quat {
                    *x = rng.symmetric();
                }
                let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
                for k in 0..4 {
                    q[i + 3 + k] = quat[k] / n;
                }
            }
            JointModel::Revolute { .. } => q[i] = 1.5 * rng.symmetric(),
            JointModel::Prismatic { .. } => q[i] = 0.3 * rng.symmetric(),
        }
    }
    q
}

/// The all-joints test robot of `dynamics/tests/models/all_joints.urdf`.
pub fn all_joints() -> Model {
    pfc_dynamics::urdf::load_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dynamics/tests/models/all_joints.urdf"
    ))
    .expect("all_joints.urdf loads")
}

/// IIT's CoMan from `../shared/robots/coman/` (a test that needs it fails when it is absent).
pub fn coman_iit() -> Model {
    pfc_dynamics::urdf::load_urdf_file(crate::outside::coman_urdf()).expect("CoMan's URDF loads")
}

/// Max-norm distance relative to the size of `expected` (absolute below 1).
pub fn rel_err(actual: &[f64], expected: &[f64]) -> f64 {
    assert_eq!(actual.len(), expected.len(), "length mismatch");
    let scale = expected.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    actual
        .iter()
        .zip(expected)
        .map(|(a, e)| (a - e).abs())
        .fold(0.0, f64::max)
        / scale
}
