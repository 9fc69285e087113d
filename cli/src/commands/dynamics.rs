//! `pfc dynamics`: every rigid-body algorithm on a batch of states, as JSON, so that anyone can
//! compare this library with another (Pinocchio: `scripts/check_pfc_dynamics.py`).
//!
//! Input: `{"states": [{"q": [...], "v": [...], "a": [...], "tau": [...]}]}` (`tau` optional),
//! the free-flyer first in `q`/`v` as in Pinocchio, the joints in `joint_names` order; a
//! continuous joint takes one angle in `q` (not Pinocchio's cos/sin pair).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::{
    aba, center_of_mass, compute_joint_jacobians, crba, forward_kinematics_acc,
    frame_classical_acceleration, frame_jacobian, generalized_gravity, jacobian_center_of_mass,
    nonlinear_effects, rnea, update_frame_placement, Data, Model, ReferenceFrame,
};
use serde::{Deserialize, Serialize};

use crate::input::{check_state_vector, rows, InputError};

/// The input document.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsInput {
    /// The states to evaluate.
    pub states: Vec<StateInput>,
}

/// One state: configuration, velocity, acceleration and (optionally) generalized forces.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateInput {
    /// Configuration (nq).
    pub q: Vec<f64>,
    /// Velocity (nv).
    pub v: Vec<f64>,
    /// Acceleration (nv).
    pub a: Vec<f64>,
    /// Generalized forces (nv), for ABA.
    #[serde(default)]
    pub tau: Option<Vec<f64>>,
}

/// The output document.
#[derive(Debug, Serialize)]
pub struct DynamicsOutput {
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// The movable joints in `q`/`v` order (after the free-flyer).
    pub joint_names: Vec<String>,
    /// The frames reported for each state.
    pub frames: Vec<String>,
    /// One result per input state.
    pub results: Vec<StateResult>,
}

/// Every algorithm's result for one state.
#[derive(Debug, Serialize)]
pub struct StateResult {
    /// `RNEA(q, v, a)` (nv).
    pub rnea: Vec<f64>,
    /// Bias forces `h(q, v)` (nv).
    pub h: Vec<f64>,
    /// Generalized gravity `g(q)` (nv).
    pub g: Vec<f64>,
    /// Mass matrix, as rows.
    pub mass_matrix: Vec<Vec<f64>>,
    /// `ABA(q, v, tau)` when `tau` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aba: Option<Vec<f64>>,
    /// Centre of mass (3).
    pub com: Vec<f64>,
    /// COM Jacobian, 3 rows.
    pub com_jacobian: Vec<Vec<f64>>,
    /// `J̇_com·q̇`: the COM acceleration with `a = 0` (3).
    pub com_drift: Vec<f64>,
    /// Per requested frame.
    pub frames: BTreeMap<String, FrameResult>,
}

/// Kinematics of one frame.
#[derive(Debug, Serialize)]
pub struct FrameResult {
    /// Position in the world (3).
    pub translation: Vec<f64>,
    /// Rotation matrix, as rows.
    pub rotation: Vec<Vec<f64>>,
    /// Jacobian in LOCAL_WORLD_ALIGNED, linear rows first (6 rows).
    pub jacobian: Vec<Vec<f64>>,
    /// `J̇·q̇`: the frame origin's classical linear acceleration with `a = 0` (3).
    pub classical_acceleration: Vec<f64>,
}

/// Runs every algorithm on every state. `frames` are URDF link or joint names.
pub fn run(
    model: &Model,
    input: &DynamicsInput,
    frames: &[String],
) -> Result<DynamicsOutput, InputError> {
    let frame_ids = frames
        .iter()
        .map(|name| {
            model
                .frame_id(name)
                .ok_or_else(|| InputError::UnknownFrame(name.clone()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut data = Data::new(model);
    let mut jac = DMatrix::zeros(6, model.nv);
    let zero = DVector::zeros(model.nv);
    let mut results = Vec::with_capacity(input.states.len());
    for (k, st) in input.states.iter().enumerate() {
        let q = check_state_vector(model, k, "q", &st.q, model.nq)?;
        let v = check_state_vector(model, k, "v", &st.v, model.nv)?;
        let a = check_state_vector(model, k, "a", &st.a, model.nv)?;
        let tau = st
            .tau
            .as_ref()
            .map(|t| check_state_vector(model, k, "tau", t, model.nv))
            .transpose()?;
        let rnea_out = rnea(model, &mut data, &q, &v, &a).as_slice().to_vec();
        let h = nonlinear_effects(model, &mut data, &q, &v)
            .as_slice()
            .to_vec();
        let g = generalized_gravity(model, &mut data, &q)
            .as_slice()
            .to_vec();
        let mass_matrix = rows(crba(model, &mut data, &q));
        let aba_out = tau.map(|t| aba(model, &mut data, &q, &v, &t).as_slice().to_vec());
        let com_jacobian = rows(jacobian_center_of_mass(model, &mut data, &q));
        center_of_mass(model, &mut data, &q, &v, &zero);
        let (com, com_drift) = (data.com.as_slice().to_vec(), data.acom.as_slice().to_vec());
        compute_joint_jacobians(model, &mut data, &q);
        forward_kinematics_acc(model, &mut data, &q, &v, &zero);
        let mut frames_out = BTreeMap::new();
        for (name, &id) in frames.iter().zip(&frame_ids) {
            let o_m_f = update_frame_placement(model, &mut data, id);
            frame_jacobian(
                model,
                &data,
                id,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            );
            let acc =
                frame_classical_acceleration(model, &data, id, ReferenceFrame::LocalWorldAligned);
            frames_out.insert(
                name.clone(),
                FrameResult {
                    translation: o_m_f.translation.as_slice().to_vec(),
                    rotation: (0..3)
                        .map(|r| (0..3).map(|c| o_m_f.rotation[(r, c)]).collect())
                        .collect(),
                    jacobian: rows(&jac),
                    classical_acceleration: acc.linear.as_slice().to_vec(),
                },
            );
        }
        results.push(StateResult {
            rnea: rnea_out,
            h,
            g,
            mass_matrix,
            aba: aba_out,
            com,
            com_jacobian,
            com_drift,
            frames: frames_out,
        });
    }
    Ok(DynamicsOutput {
        nq: model.nq,
        nv: model.nv,
        joint_names: model
            .actuated_joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        frames: frames.to_vec(),
        results,
    })
}
