//! Every algorithm against Pinocchio: reference values written by
//! `scripts/pinocchio_reference.py` (PyPI `pin`) into `tests/fixtures/*.json`, compared to 1e-9
//! (relative to the size of the reference, absolute below 1).

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_tests::random_states::rel_err;
use serde_json::Value;

const TOL: f64 = 1e-9;

fn fixture(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("fixture is JSON")
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn rows_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("rows")
        .iter()
        .flat_map(vec_of)
        .collect()
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

struct Checker {
    name: String,
    worst: f64,
    checked: usize,
}

impl Checker {
    fn check(&mut self, what: &str, state: usize, actual: &[f64], expected: &[f64]) {
        let err = rel_err(actual, expected);
        self.worst = self.worst.max(err);
        self.checked += 1;
        assert!(
            err <= TOL,
            "{}: state {state}: {what} differs from Pinocchio by {err:e}",
            self.name
        );
    }
}

fn compare_model(model: &Model, fx: &Value) {
    let mut c = Checker {
        name: model.name.clone(),
        worst: 0.0,
        checked: 0,
    };
    assert_eq!(fx["nq"].as_u64().unwrap() as usize, model.nq, "nq");
    assert_eq!(fx["nv"].as_u64().unwrap() as usize, model.nv, "nv");
    let names: Vec<&str> = fx["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(
        model.actuated_joint_names(),
        names,
        "joint order differs from Pinocchio's"
    );
    assert!((model.total_mass() - fx["total_mass"].as_f64().unwrap()).abs() < 1e-12);
    let mut data = Data::new(model);
    let mut jac = DMatrix::zeros(6, model.nv);
    let states = fx["states"].as_array().unwrap();
    assert!(states.len() >= 50, "at least 50 states");
    for (s, st) in states.iter().enumerate() {
        let q = DVector::from_vec(vec_of(&st["q"]));
        let v = DVector::from_vec(vec_of(&st["v"]));
        let a = DVector::from_vec(vec_of(&st["a"]));
        let tau = DVector::from_vec(vec_of(&st["tau"]));
        let zero = DVector::zeros(model.nv);

        c.check(
            "rnea",
            s,
            rnea(model, &mut data, &q, &v, &a).as_slice(),
            &vec_of(&st["rnea"]),
        );
        c.check(
            "h",
            s,
            nonlinear_effects(model, &mut data, &q, &v).as_slice(),
            &vec_of(&st["h"]),
        );
        c.check(
            "g",
            s,
            generalized_gravity(model, &mut data, &q).as_slice(),
            &vec_of(&st["g"]),
        );
        c.check(
            "mass matrix",
            s,
            &row_major(crba(model, &mut data, &q)),
            &rows_of(&st["mass_matrix"]),
        );
        c.check(
            "aba",
            s,
            aba(model, &mut data, &q, &v, &tau).as_slice(),
            &vec_of(&st["aba"]),
        );

        center_of_mass(model, &mut data, &q, &v, &zero);
        c.check("com", s, data.com.as_slice(), &vec_of(&st["com"]));
        c.check(
            "com velocity",
            s,
            data.vcom.as_slice(),
            &vec_of(&st["com_velocity"]),
        );
        c.check(
            "com drift",
            s,
            data.acom.as_slice(),
            &vec_of(&st["com_drift"]),
        );
        c.check(
            "com jacobian",
            s,
            &row_major(jacobian_center_of_mass(model, &mut data, &q)),
            &rows_of(&st["com_jacobian"]),
        );

        let mut out = DVector::zeros(model.nq);
        integrate(model, &q, &(&v * 0.1), &mut out);
        let expected = vec_of(&st["integrate"]);
        // A quaternion and its negative are the same rotation.
        let base = if model.has_free_flyer() { 3..7 } else { 0..0 };
        let dot: f64 = base.clone().map(|k| out[k] * expected[k]).sum();
        if dot < 0.0 {
            for k in base {
                out[k] = -out[k];
            }
        }
        c.check("integrate", s, out.as_slice(), &expected);
        let q2 = DVector::from_vec(vec_of(&st["q2"]));
        let mut d = DVector::zeros(model.nv);
        difference(model, &q, &q2, &mut d);
        c.check("difference", s, d.as_slice(), &vec_of(&st["difference"]));

        compute_joint_jacobians(model, &mut data, &q);
        forward_kinematics_acc(model, &mut data, &q, &v, &zero);
        let frames = st["frames"].as_object().unwrap();
        let mut drifts = Vec::new();
        for (name, fr) in frames {
            let id = model
                .frame_id(name)
                .unwrap_or_else(|| panic!("frame {name} not in the model"));
            let o_m_f = update_frame_placement(model, &mut data, id);
            c.check(
                &format!("{name} translation"),
                s,
                o_m_f.translation.as_slice(),
                &vec_of(&fr["translation"]),
            );
            c.check(
                &format!("{name} rotation"),
                s,
                &row_major(&DMatrix::from_column_slice(3, 3, o_m_f.rotation.as_slice())),
                &rows_of(&fr["rotation"]),
            );
            for (key, rf) in [
                ("jacobian", ReferenceFrame::LocalWorldAligned),
                ("jacobian_local", ReferenceFrame::Local),
                ("jacobian_world", ReferenceFrame::World),
            ] {
                if fr.get(key).is_some() {
                    frame_jacobian(model, &data, id, rf, &mut jac);
                    c.check(
                        &format!("{name} {key}"),
                        s,
                        &row_major(&jac),
                        &rows_of(&fr[key]),
                    );
                }
            }
            let vel = frame_velocity(model, &data, id, ReferenceFrame::Local);
            c.check(
                &format!("{name} local velocity"),
                s,
                vel.to_vector().as_slice(),
                &vec_of(&fr["velocity_local"]),
            );
            let acc =
                frame_classical_acceleration(model, &data, id, ReferenceFrame::LocalWorldAligned);
            c.check(
                &format!("{name} classical acceleration"),
                s,
                acc.linear.as_slice(),
                &vec_of(&fr["classical_acceleration"]),
            );
            drifts.push((id, vec_of(&fr["classical_acceleration_full"])));
        }
        forward_kinematics_acc(model, &mut data, &q, &v, &a);
        for (id, expected) in drifts {
            let acc =
                frame_classical_acceleration(model, &data, id, ReferenceFrame::LocalWorldAligned);
            c.check(
                "classical acceleration with a",
                s,
                acc.linear.as_slice(),
                &expected,
            );
        }
    }
    eprintln!(
        "{}: {} comparisons with Pinocchio, worst relative error {:e}",
        c.name, c.checked, c.worst
    );
}

#[test]
fn coman23_matches_pinocchio() {
    compare_model(&models::coman23(), &fixture("coman23.json"));
}

#[test]
fn all_joint_types_match_pinocchio() {
    compare_model(
        &pfc_tests::random_states::all_joints(),
        &fixture("all_joints.json"),
    );
}

#[test]
fn iit_coman_matches_pinocchio() {
    compare_model(
        &pfc_tests::random_states::coman_iit(),
        &fixture("coman_iit.json"),
    );
}
