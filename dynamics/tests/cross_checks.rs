//! Cross-checks between algorithms that need no outside reference: columns of `M` against
//! RNEA, ABA against RNEA, Jacobians and drifts against finite differences.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_tests::random_states::{all_joints, random_q, random_vector, rel_err, Rng};

fn models() -> Vec<Model> {
    let mut m = vec![models::coman23(), all_joints()];
    m.push(pfc_tests::random_states::coman_iit());
    m
}

#[test]
fn mass_matrix_columns_equal_rnea_of_unit_accelerations() {
    let mut rng = Rng::new(1);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let m = crba(&model, &mut data, &q).clone();
            assert!((&m - m.transpose()).norm() < 1e-12);
            let zero = DVector::zeros(model.nv);
            for k in 0..model.nv {
                let mut e = DVector::zeros(model.nv);
                e[k] = 1.0;
                let col = rnea_no_gravity(&model, &mut data, &q, &zero, &e);
                let err = rel_err(col.as_slice(), m.column(k).clone_owned().as_slice());
                assert!(err < 1e-12, "{}: column {k} off by {err}", model.name);
            }
            // M is positive definite.
            assert!(m.clone().cholesky().is_some());
        }
    }
}

#[test]
fn aba_inverts_rnea_and_agrees_with_mass_matrix() {
    let mut rng = Rng::new(2);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let v = random_vector(&mut rng, model.nv, 2.0);
            let a = random_vector(&mut rng, model.nv, 3.0);
            let tau = rnea(&model, &mut data, &q, &v, &a).clone();
            let qdd = aba(&model, &mut data, &q, &v, &tau).clone();
            let err = rel_err(qdd.as_slice(), a.as_slice());
            assert!(err < 1e-10, "{}: ABA off by {err}", model.name);
            // h = rnea(q, v, 0), and M·a + h = τ.
            let h = nonlinear_effects(&model, &mut data, &q, &v).clone();
            let m = crba(&model, &mut data, &q).clone();
            let err = rel_err((m * &a + h).as_slice(), tau.as_slice());
            assert!(err < 1e-12, "{}: M·a + h off by {err}", model.name);
        }
    }
}

#[test]
fn gravity_is_rnea_at_rest_and_the_base_carries_the_weight() {
    let mut rng = Rng::new(3);
    for model in models() {
        let mut data = Data::new(&model);
        let q = random_q(&model, &mut rng);
        let zero = DVector::zeros(model.nv);
        let g = generalized_gravity(&model, &mut data, &q).clone();
        let t = rnea(&model, &mut data, &q, &zero, &zero).clone();
        assert!(rel_err(g.as_slice(), t.as_slice()) < 1e-14);
        // The world-frame force on the base is m·g upwards: rotate the local base force.
        let r = data.o_m_i[1].rotation;
        let f_world = r * nalgebra::Vector3::new(g[0], g[1], g[2]);
        let weight = model.total_mass() * STANDARD_GRAVITY;
        assert!((f_world - nalgebra::Vector3::new(0.0, 0.0, weight)).norm() < 1e-10 * weight);
    }
}

/// Position of a frame and of the COM at `q ⊕ v·t`.
fn positions_along(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
    frame: usize,
) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let mut qt = q.clone();
    integrate(model, q, &(v * t), &mut qt);
    forward_kinematics(model, data, &qt);
    let p = update_frame_placement(model, data, frame).translation;
    let zero = DVector::zeros(model.nv);
    let com = center_of_mass(model, data, &qt, &zero, &zero);
    (p, com)
}

#[test]
fn jacobians_and_drifts_match_finite_differences() {
    let mut rng = Rng::new(4);
    for model in models() {
        let mut data = Data::new(&model);
        let frames: Vec<usize> = (0..model.frames.len()).step_by(3).collect();
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = random_vector(&mut rng, model.nv, 1.0);
            let zero = DVector::zeros(model.nv);
            compute_joint_jacobians(&model, &mut data, &q);
            forward_kinematics_acc(&model, &mut data, &q, &v, &zero);
            let mut j = DMatrix::zeros(6, model.nv);
            for &f in &frames {
                frame_jacobian(&model, &data, f, ReferenceFrame::LocalWorldAligned, &mut j);
                let jv = &j * &v;
                let vel = frame_velocity(&model, &data, f, ReferenceFrame::LocalWorldAligned);
                assert!(rel_err(jv.as_slice(), vel.to_vector().as_slice()) < 1e-12);
                let drift = frame_classical_acceleration(
                    &model,
                    &data,
                    f,
                    ReferenceFrame::LocalWorldAligned,
                )
                .linear;
                let h = 1e-4;
                let (pp, _) = positions_along(&model, &mut data, &q, &v, h, f);
                let (p0, _) = positions_along(&model, &mut data, &q, &v, 0.0, f);
                let (pm, _) = positions_along(&model, &mut data, &q, &v, -h, f);
                let fd_vel = (pp - pm) / (2.0 * h);
                let fd_acc = (pp - p0 * 2.0 + pm) / (h * h);
                let lin = jv.fixed_rows::<3>(0).clone_owned();
                assert!(
                    (fd_vel - lin).norm() < 1e-6 * (1.0 + lin.norm()),
                    "{}: frame {} velocity",
                    model.name,
                    model.frames[f].name
                );
                assert!(
                    (fd_acc - drift).norm() < 1e-4 * (1.0 + drift.norm()),
                    "{}: frame {} drift {} vs {}",
                    model.name,
                    model.frames[f].name,
                    drift,
                    fd_acc
                );
                // Restore the kinematics of q for the next frame.
                compute_joint_jacobians(&model, &mut data, &q);
                forward_kinematics_acc(&model, &mut data, &q, &v, &zero);
            }
            // COM velocity and drift.
            let jcom = jacobian_center_of_mass(&model, &mut data, &q).clone();
            center_of_mass(&model, &mut data, &q, &v, &zero);
            let (vcom, acom) = (data.vcom, data.acom);
            assert!((&jcom * &v - vcom).norm() < 1e-12);
            let h = 1e-4;
            let (_, cp) = positions_along(&model, &mut data, &q, &v, h, 0);
            let (_, c0) = positions_along(&model, &mut data, &q, &v, 0.0, 0);
            let (_, cm) = positions_along(&model, &mut data, &q, &v, -h, 0);
            assert!(((cp - cm) / (2.0 * h) - vcom).norm() < 1e-6);
            assert!(((cp - c0 * 2.0 + cm) / (h * h) - acom).norm() < 1e-4 * (1.0 + acom.norm()));
        }
    }
}

#[test]
fn integrate_and_difference_are_inverse() {
    let mut rng = Rng::new(5);
    for model in models() {
        for _ in 0..20 {
            let q0 = random_q(&model, &mut rng);
            let q1 = random_q(&model, &mut rng);
            let mut d = DVector::zeros(model.nv);
            difference(&model, &q0, &q1, &mut d);
            let mut back = DVector::zeros(model.nq);
            integrate(&model, &q0, &d, &mut back);
            let mut dd = DVector::zeros(model.nv);
            difference(&model, &q1, &back, &mut dd);
            assert!(
                dd.norm() < 1e-10,
                "{}: q0 ⊕ (q1 ⊖ q0) ≠ q1 ({})",
                model.name,
                dd.norm()
            );
        }
    }
}
