//! Force feedback on the force-controlled rows (`f_f* = f_ref + K_p e + K_i ∫e`) on `coman23`
//! standing with the right hand on a wall:
//! - zero gains give the paper's law bit for bit, and so do gains without a measurement;
//! - against a plant whose links are off by up to ±10 % (the rigid-contact dynamics of a
//!   perturbed model, the force measured one period late), feed-forward leaves a force error
//!   that the feedback removes; a handover and a break under that error make no jump;
//! - gains beyond the settings' limits are refused naming the setting; a missing or
//!   non-finite measurement falls back to feed-forward, is reported, and never gives a
//!   non-finite torque;
//! - the measured wrench is mapped onto the rows at the contact point (an offset point takes
//!   the moment about itself).

use nalgebra::{DMatrix, DVector, Vector3};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_service::feedback::Feedback;
use pfc_service::{ControlError, Controller};

use pfc_tests::rng::SplitMix64 as Rng;

const DT: f64 = 1e-3;

/// Standing on both soles (soles at z = 0), knees bent a little.
fn standing(model: &Model) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    for (name, x) in [
        ("LHipSag", -0.25),
        ("LKneeSag", 0.5),
        ("LAnkSag", -0.25),
        ("RHipSag", -0.25),
        ("RKneeSag", 0.5),
        ("RAnkSag", -0.25),
        ("RElbj", -0.8),
    ] {
        let j = model.joint_id(name).unwrap_or_else(|| panic!("{name}"));
        q[model.joints[j].idx_q] = x;
    }
    let v = DVector::zeros(model.nv);
    let mut data = Data::new(model);
    kinematics_for_control(model, &mut data, &q, &v);
    let sole = model.frame_id("l_sole").unwrap();
    q[2] -= update_frame_placement(model, &mut data, sole).translation.z;
    (q, v)
}

fn hand(feedback: Option<ForceGains>) -> ContactConfig {
    ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: vec![
            ForceRow {
                row: 0,
                target: 20.0,
            },
            ForceRow {
                row: 1,
                target: 0.0,
            },
            ForceRow {
                row: 2,
                target: 0.0,
            },
        ],
        feedback,
    }
}

fn stack(feedback: Option<ForceGains>, settings: ControllerSettings) -> StackConfig {
    StackConfig {
        contacts: vec![
            ContactConfig::surface("l_foot", "l_sole"),
            ContactConfig::surface("r_foot", "r_sole"),
            hand(feedback),
        ],
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: ControllerSettings {
            clip_to_effort_limits: false,
            ..settings
        },
    }
}

const GAINS: ForceGains = ForceGains { kp: 0.2, ki: 200.0 };

/// `model` with each link's mass and rotational inertia scaled by a factor drawn in
/// `1 ± bound` (seeded).
fn perturbed(model: &Model, bound: f64, seed: u64) -> Model {
    let mut rng = Rng(seed);
    let mut m = model.clone();
    for inertia in m.inertias.iter_mut().skip(1) {
        let s = 1.0 + bound * rng.uniform();
        inertia.mass *= s;
        inertia.rotational *= s;
    }
    m
}

/// The plant: the rigid-contact dynamics of `plant` at `(q, v)` under the controller's τ,
/// `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇]`, with `J_c` the controller's rows. Returns
/// the measured wrench of each contact (force on the robot, moment about the frame origin),
/// built from the row forces along the rows' directions.
struct Plant {
    model: Model,
}

impl Plant {
    fn wrenches(
        &self,
        ctrl: &Controller,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Vec<ContactWrench> {
        let model = &self.model;
        let out = ctrl.output();
        let (nv, n) = (model.nv, model.nv - 6);
        let mut data = Data::new(model);
        compute_joint_jacobians(model, &mut data, q);
        forward_kinematics_acc(model, &mut data, q, v, &DVector::zeros(nv));
        let k = out.rows.len();
        let mut j_c = DMatrix::zeros(k, nv);
        let mut drift = DVector::zeros(k);
        let mut jac = DMatrix::zeros(6, nv);
        for (r, info) in out.rows.iter().enumerate() {
            let frame = ctrl.contacts()[info.contact].point.frame;
            frame_jacobian(
                model,
                &data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            );
            let a = frame_classical_acceleration(
                model,
                &data,
                frame,
                ReferenceFrame::LocalWorldAligned,
            );
            let d = Vector3::from(info.direction);
            let base = if info.row < 3 { 0 } else { 3 };
            for c in 0..nv {
                j_c[(r, c)] =
                    d.x * jac[(base, c)] + d.y * jac[(base + 1, c)] + d.z * jac[(base + 2, c)];
            }
            drift[r] = d.dot(if info.row < 3 { &a.linear } else { &a.angular });
        }
        let m = crba(model, &mut data, q).clone();
        let h = nonlinear_effects(model, &mut data, q, v).clone();
        let mut kkt = DMatrix::zeros(nv + k, nv + k);
        kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
        kkt.view_mut((0, nv), (nv, k))
            .copy_from(&(-j_c.transpose()));
        kkt.view_mut((nv, 0), (k, nv)).copy_from(&j_c);
        let mut rhs = DVector::zeros(nv + k);
        let mut st_tau = DVector::zeros(nv);
        st_tau.rows_mut(6, n).copy_from(&out.tau);
        rhs.rows_mut(0, nv).copy_from(&(st_tau - &h));
        rhs.rows_mut(nv, k).copy_from(&(-&drift));
        let f = kkt.lu().solve(&rhs).unwrap().rows(nv, k).clone_owned();
        ctrl.contacts()
            .iter()
            .enumerate()
            .map(|(ci, c)| {
                let mut w = ContactWrench {
                    name: c.name.clone(),
                    force: [0.0; 3],
                    moment: [0.0; 3],
                };
                for (r, info) in out.rows.iter().enumerate().filter(|(_, i)| i.contact == ci) {
                    let x = if info.row < 3 {
                        &mut w.force
                    } else {
                        &mut w.moment
                    };
                    for a in 0..3 {
                        x[a] += info.direction[a] * f[r];
                    }
                }
                w
            })
            .collect()
    }
}

/// The hand's normal row: (reference, measured) in the last step.
fn hand_normal(ctrl: &Controller) -> (f64, Option<f64>) {
    let r = ctrl
        .output()
        .rows
        .iter()
        .find(|r| ctrl.contacts()[r.contact].name == "r_hand" && r.row == 0)
        .unwrap();
    (r.force, r.measured)
}

/// Runs `steps` control steps against `plant` from `t0`, the force measured one period late;
/// returns the last wrenches and the hand's normal force error per step (measured − ref).
fn run(
    ctrl: &mut Controller,
    plant: &Plant,
    q: &DVector<f64>,
    v: &DVector<f64>,
    w: &mut Vec<ContactWrench>,
    t0: usize,
    steps: usize,
) -> Vec<f64> {
    let mut errors = Vec::with_capacity(steps);
    for k in t0..t0 + steps {
        ctrl.step(k as f64 * DT, q, v, w).unwrap();
        let (f_ref, meas) = hand_normal(ctrl);
        errors.push(meas.unwrap() - f_ref);
        *w = plant.wrenches(ctrl, q, v);
    }
    errors
}

#[test]
fn zero_gains_are_the_papers_law_bit_for_bit() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let plant = Plant {
        model: perturbed(&model, 0.1, 3),
    };
    let mut paper =
        Controller::new(model.clone(), &stack(None, Default::default()), &q, &v, 0.0).unwrap();
    let zero = Some(ForceGains { kp: 0.0, ki: 0.0 });
    let mut explicit =
        Controller::new(model.clone(), &stack(zero, Default::default()), &q, &v, 0.0).unwrap();
    // Gains set, but no measurement ever: feed-forward from a zero integral.
    let mut blind = Controller::new(
        model.clone(),
        &stack(Some(GAINS), Default::default()),
        &q,
        &v,
        0.0,
    )
    .unwrap();
    let mut w = Vec::new();
    for k in 0..50 {
        let t = k as f64 * DT;
        let a = paper.step(t, &q, &v, &w).unwrap().tau.clone();
        let b = explicit.step(t, &q, &v, &w).unwrap().tau.clone();
        let c = blind.step(t, &q, &v, &[]).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c.tau);
        assert_eq!(c.feed_forward_rows, 3);
        assert!(c
            .rows
            .iter()
            .filter(|r| !r.supporting)
            .all(|r| r.feedback == Feedback::FeedForward));
        assert!(paper
            .output()
            .rows
            .iter()
            .all(|r| r.feedback == Feedback::Off && r.correction == 0.0));
        w = plant.wrenches(&paper, &q, &v);
    }
}

#[test]
fn feedback_removes_the_force_error_of_a_wrong_model() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let plant = Plant {
        model: perturbed(&model, 0.1, 7),
    };
    let mut results = Vec::new();
    for gains in [None, Some(GAINS)] {
        let mut ctrl = Controller::new(
            model.clone(),
            &stack(gains, Default::default()),
            &q,
            &v,
            0.0,
        )
        .unwrap();
        let mut w = Vec::new();
        let errors = run(&mut ctrl, &plant, &q, &v, &mut w, 0, 300);
        let last = errors[errors.len() - 100..]
            .iter()
            .map(|e| e * e)
            .sum::<f64>()
            / 100.0;
        results.push(last.sqrt());
        assert!(ctrl.output().tau.iter().all(|x| x.is_finite()));
    }
    eprintln!(
        "hand normal force RMSE over the last 100 ms, ±10 % links: feed-forward {:.4} N, feedback {:.2e} N",
        results[0], results[1]
    );
    assert!(
        results[0] > 0.05,
        "the model error must show without feedback: {}",
        results[0]
    );
    assert!(results[1] < 1e-6, "feedback leaves {} N", results[1]);
}

#[test]
fn handover_and_break_under_model_error_make_no_jump() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let plant = Plant {
        model: perturbed(&model, 0.1, 7),
    };
    for gains in [None, Some(GAINS)] {
        let mut ctrl = Controller::new(
            model.clone(),
            &stack(gains, Default::default()),
            &q,
            &v,
            0.0,
        )
        .unwrap();
        let mut w = Vec::new();
        run(&mut ctrl, &plant, &q, &v, &mut w, 0, 300);
        let force = |w: &[ContactWrench], name: &str| {
            let x = w.iter().find(|x| x.name == name).unwrap();
            Vector3::from(x.force)
        };
        let mut largest = 0.0f64;
        let mut last = (force(&w, "r_hand"), force(&w, "r_foot"));
        // Hand over the tangential rows at 0.3 s, break the hand at 0.7 s.
        for k in 300..1200 {
            let t = k as f64 * DT;
            if k == 300 {
                for row in [1, 2] {
                    ctrl.apply(
                        &ConfigChange::SupportRow {
                            contact: "r_hand".into(),
                            row,
                        },
                        t,
                    )
                    .unwrap();
                }
            }
            if k == 700 {
                ctrl.apply(
                    &ConfigChange::RemoveContact {
                        contact: "r_hand".into(),
                        duration: 0.4,
                    },
                    t,
                )
                .unwrap();
            }
            if ctrl.contacts().len() < 3 {
                break;
            }
            ctrl.step(t, &q, &v, &w).unwrap();
            w = plant.wrenches(&ctrl, &q, &v);
            let now = (force(&w, "r_hand"), force(&w, "r_foot"));
            largest = largest
                .max((now.0 - last.0).amax())
                .max((now.1 - last.1).amax());
            last = now;
        }
        eprintln!("{gains:?}: largest force change per step through the handover and the break: {largest:.4} N");
        assert!(largest < 0.5, "{gains:?}: a jump of {largest} N");
    }
}

#[test]
fn gains_beyond_the_limits_are_refused_naming_the_setting() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let s = ControllerSettings::default();
    let refuse = |stack: StackConfig, needle: &str| {
        let e = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap_err();
        assert!(
            e.to_string().contains(needle),
            "'{e}' should name '{needle}'"
        );
    };
    refuse(
        stack(Some(ForceGains { kp: 0.8, ki: 0.0 }), s.clone()),
        "settings.max_force_kp",
    );
    refuse(
        stack(Some(ForceGains { kp: 0.1, ki: 5e3 }), s.clone()),
        "settings.max_force_ki",
    );
    refuse(
        stack(Some(ForceGains { kp: -0.1, ki: 0.0 }), s.clone()),
        "must not be negative",
    );
    refuse(
        stack(
            Some(ForceGains {
                kp: f64::NAN,
                ki: 0.0,
            }),
            s.clone(),
        ),
        "non-finite",
    );
    refuse(
        stack(
            None,
            ControllerSettings {
                force_ki: 600.0,
                ..s.clone()
            },
        ),
        "settings.max_force_ki",
    );
    refuse(
        stack(
            None,
            ControllerSettings {
                max_force_kp: 1.0,
                ..s.clone()
            },
        ),
        "max_force_kp",
    );
    // At run time, like the other gains; a refusal changes nothing.
    let mut c =
        Controller::new(model.clone(), &stack(Some(GAINS), s.clone()), &q, &v, 0.0).unwrap();
    let before = c.contacts()[2].clone();
    for (kp, ki, needle) in [
        (0.6, 10.0, "settings.max_force_kp"),
        (0.1, 501.0, "settings.max_force_ki"),
    ] {
        let e = c
            .apply(
                &ConfigChange::SetForceGains {
                    contact: "r_hand".into(),
                    kp,
                    ki,
                    duration: 0.0,
                },
                0.0,
            )
            .unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
        assert_eq!(c.contacts()[2], before);
    }
    c.apply(
        &ConfigChange::SetForceGains {
            contact: "r_hand".into(),
            kp: 0.3,
            ki: 100.0,
            duration: 0.5,
        },
        0.0,
    )
    .unwrap();
    let g = c.contacts()[2].gains(0.5);
    assert_eq!((g.kp, g.ki), (0.3, 100.0));
    let g = c.contacts()[2].gains(0.25);
    assert!(g.kp > 0.2 && g.kp < 0.3, "ramped: {g:?}");
    // A later stack may not loosen the ceiling.
    let e = c
        .apply(
            &ConfigChange::SetStack {
                stack: stack(
                    None,
                    ControllerSettings {
                        max_force_ki: 800.0,
                        ..s.clone()
                    },
                ),
            },
            0.0,
        )
        .unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::LimitLoosened {
                setting: "max_force_ki",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_missing_or_non_finite_measurement_falls_back_to_feed_forward() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let plant = Plant {
        model: perturbed(&model, 0.1, 7),
    };
    let mut ctrl = Controller::new(
        model.clone(),
        &stack(Some(GAINS), Default::default()),
        &q,
        &v,
        0.0,
    )
    .unwrap();
    let mut w = Vec::new();
    run(&mut ctrl, &plant, &q, &v, &mut w, 0, 200);
    let closed = ctrl.output().f_f_star.clone();
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let mut broken = w.clone();
        let hand = broken.iter_mut().find(|x| x.name == "r_hand").unwrap();
        hand.moment[1] = bad;
        let out = ctrl.step((200 + k) as f64 * DT, &q, &v, &broken).unwrap();
        assert!(out.tau.iter().all(|x| x.is_finite()));
        assert_eq!(out.non_finite_wrenches, 1);
        assert_eq!(out.feed_forward_rows, 3);
        // Feed-forward keeps the integral's correction: no jump from the closed loop.
        for (a, b) in out.f_f_star.iter().zip(&closed) {
            assert!((a - b).abs() < 0.05, "{a} vs {b}");
        }
    }
    // The wrench left out: the same fallback.
    let without: Vec<_> = w.iter().filter(|x| x.name != "r_hand").cloned().collect();
    let out = ctrl.step(0.21, &q, &v, &without).unwrap();
    assert_eq!((out.non_finite_wrenches, out.feed_forward_rows), (0, 3));
    // Back to closed loop when it returns.
    let out = ctrl.step(0.211, &q, &v, &w).unwrap();
    assert_eq!(out.feed_forward_rows, 0);
}

#[test]
fn the_measured_wrench_is_taken_at_the_contact_point() {
    let model = models::coman23();
    let (q, v) = standing(&model);
    let offset = [0.05, -0.02, 0.1];
    let mut s = stack(None, Default::default());
    let mut foot = ContactConfig::surface("r_foot", "r_sole");
    foot.frame = FrameRef::Offset {
        link: "r_sole".into(),
        offset,
    };
    let rot = nalgebra::Rotation3::from_euler_angles(0.1, -0.2, 0.3);
    let m = rot.matrix();
    foot.directions = Some([0, 1, 2].map(|k| [m[(0, k)], m[(1, k)], m[(2, k)]]));
    s.contacts[1] = foot;
    let mut ctrl = Controller::new(model.clone(), &s, &q, &v, 0.0).unwrap();
    let (f, mo) = ([3.0, -4.0, 150.0], [1.5, -2.0, 0.7]);
    let w = vec![ContactWrench {
        name: "r_foot".into(),
        force: f,
        moment: mo,
    }];
    let out = ctrl.step(0.0, &q, &v, &w).unwrap().clone();
    // Independently: the point p = o + R·offset; the moment about p is m_o − (p − o) × f.
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q);
    let pose = update_frame_placement(&model, &mut data, model.frame_id("r_sole").unwrap());
    let r = pose.rotation * Vector3::from(offset);
    let (f, mo) = (Vector3::from(f), Vector3::from(mo));
    let m_p = mo - r.cross(&f);
    let mut seen = 0;
    for info in out.rows.iter().filter(|i| i.contact == 1) {
        let d = Vector3::from(info.direction);
        let expect = if info.row < 3 { d.dot(&f) } else { d.dot(&m_p) };
        let got = info.measured.unwrap();
        assert!(
            (got - expect).abs() < 1e-12,
            "row {}: {got} vs {expect}",
            info.row
        );
        seen += 1;
    }
    assert_eq!(seen, 6);
}
