//! The controller against the exact rigid-contact dynamics: for random states and stacks of
//! `coman23`, solving `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]` with the
//! controller's τ gives back `f_f = f_f*` and `q̈ = q̈₁`; τ equals the literal
//! `(N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)` of eq. (2); tasks are met in priority order.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::{ControlError, Controller};

use pfc_tests::fixtures::{com_and_posture, surface, wall_hand};
use pfc_tests::rng::SplitMix64 as Rng;

/// A random state near standing: joints within ±0.4 rad, a tilted base, random velocities.
fn random_state(model: &Model, rng: &mut Rng) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.6;
    let (ax, ay, az) = (
        0.2 * rng.uniform(),
        0.2 * rng.uniform(),
        0.5 * rng.uniform(),
    );
    let quat = nalgebra::UnitQuaternion::from_euler_angles(ax, ay, az);
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    for k in 7..model.nq {
        q[k] = 0.4 * rng.uniform();
    }
    let v = DVector::from_fn(model.nv, |_, _| 0.5 * rng.uniform());
    (q, v)
}

fn hand(force_rows: &[(usize, f64)]) -> ContactConfig {
    wall_hand(force_rows)
}

fn tasks() -> Vec<TaskConfig> {
    com_and_posture(Some([0.05, -0.02, 0.0]))
}

fn stacks() -> Vec<(&'static str, StackConfig)> {
    let settings = ControllerSettings {
        clip_to_effort_limits: false,
        ..ControllerSettings::default()
    };
    let mut r_foot_f = surface("r_foot", "r_sole");
    r_foot_f.force_control = vec![
        ForceRow {
            row: 0,
            target: 3.0,
        },
        ForceRow {
            row: 1,
            target: -2.0,
        },
        ForceRow {
            row: 2,
            target: 80.0,
        },
    ];
    let mut r_foot_all = surface("r_foot", "r_sole");
    r_foot_all.force_control = (0..6)
        .map(|row| ForceRow {
            row,
            target: [1.0, -1.0, 60.0, 0.5, -0.3, 0.1][row],
        })
        .collect();
    let mut l_foot_f = surface("l_foot", "l_sole");
    l_foot_f.force_control = vec![ForceRow {
        row: 2,
        target: 120.0,
    }];
    let s = |contacts: Vec<ContactConfig>| StackConfig {
        contacts,
        tasks: tasks(),
        settings: settings.clone(),
    };
    vec![
        ("one foot", s(vec![surface("l_foot", "l_sole")])),
        (
            "two feet",
            s(vec![
                surface("l_foot", "l_sole"),
                surface("r_foot", "r_sole"),
            ]),
        ),
        (
            "two feet, right foot 3 force rows",
            s(vec![surface("l_foot", "l_sole"), r_foot_f.clone()]),
        ),
        (
            "two feet, right foot 6 force rows",
            s(vec![surface("l_foot", "l_sole"), r_foot_all]),
        ),
        (
            "two feet, left foot normal force",
            s(vec![l_foot_f, surface("r_foot", "r_sole")]),
        ),
        (
            "two feet + hand, 1 force row",
            s(vec![
                surface("l_foot", "l_sole"),
                surface("r_foot", "r_sole"),
                hand(&[(0, 20.0)]),
            ]),
        ),
        (
            "two feet + hand, 3 force rows",
            s(vec![
                surface("l_foot", "l_sole"),
                surface("r_foot", "r_sole"),
                hand(&[(0, 20.0), (1, 0.0), (2, 0.0)]),
            ]),
        ),
        (
            "two feet + hand, hand supporting",
            s(vec![surface("l_foot", "l_sole"), r_foot_f, hand(&[])]),
        ),
    ]
}

/// The rows of `J_c` and `J̇_c q̇` rebuilt from the output layout with the dynamics library.
fn constraint_rows(
    model: &Model,
    ctrl: &Controller,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    let mut data = Data::new(model);
    compute_joint_jacobians(model, &mut data, q);
    forward_kinematics_acc(model, &mut data, q, v, &DVector::zeros(model.nv));
    let rows = &ctrl.output().rows;
    let mut j_c = DMatrix::zeros(rows.len(), model.nv);
    let mut drift = DVector::zeros(rows.len());
    let mut jac = DMatrix::zeros(6, model.nv);
    for (r, info) in rows.iter().enumerate() {
        let contact = &ctrl.contacts()[info.contact];
        let frame = contact.point.frame;
        frame_jacobian(
            model,
            &data,
            frame,
            ReferenceFrame::LocalWorldAligned,
            &mut jac,
        );
        let acc =
            frame_classical_acceleration(model, &data, frame, ReferenceFrame::LocalWorldAligned);
        let d = nalgebra::Vector3::from(info.direction);
        let (base, a) = if info.row < 3 {
            (0, acc.linear)
        } else {
            (3, acc.angular)
        };
        for c in 0..model.nv {
            j_c[(r, c)] =
                d.x * jac[(base, c)] + d.y * jac[(base + 1, c)] + d.z * jac[(base + 2, c)];
        }
        drift[r] = d.dot(&a);
    }
    (j_c, drift)
}

#[test]
fn torques_give_the_force_targets_and_the_accelerations_under_rigid_contacts() {
    let model = models::coman23();
    let mut rng = Rng(11);
    let mut data = Data::new(&model);
    let (nv, n) = (model.nv, model.nv - 6);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for (name, stack) in stacks() {
        for damping in [0.0, 50.0] {
            let mut stack = stack.clone();
            stack.settings.constraint_damping = damping;
            for _ in 0..10 {
                let (q, v) = random_state(&model, &mut rng);
                let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                let out = ctrl
                    .step(0.0, &q, &v, &[])
                    .unwrap_or_else(|e| panic!("{name}: {e}"))
                    .clone();
                assert_eq!(out.clipped, 0);
                let (j_c, drift) = constraint_rows(&model, &ctrl, &q, &v);
                let k = j_c.nrows();
                let m = crba(&model, &mut data, &q).clone();
                let h = nonlinear_effects(&model, &mut data, &q, &v).clone();
                // KKT: [M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇].
                let mut kkt = DMatrix::zeros(nv + k, nv + k);
                kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
                kkt.view_mut((0, nv), (nv, k))
                    .copy_from(&(-j_c.transpose()));
                kkt.view_mut((nv, 0), (k, nv)).copy_from(&j_c);
                let mut rhs = DVector::zeros(nv + k);
                let mut st_tau = DVector::zeros(nv);
                st_tau.rows_mut(6, n).copy_from(&out.tau);
                rhs.rows_mut(0, nv).copy_from(&(st_tau - &h));
                rhs.rows_mut(nv, k)
                    .copy_from(&(-&drift - &j_c * &v * damping));
                let sol = kkt.lu().solve(&rhs).expect("J_c has full row rank");
                let (qdd, f) = (sol.rows(0, nv).clone_owned(), sol.rows(nv, k).clone_owned());
                let qdd_err = (&qdd - &out.qdd).amax() / out.qdd.amax().max(1.0);
                assert!(qdd_err < 1e-8, "{name}: q̈ ≠ q̈₁ ({qdd_err:e})");
                let mut fi = 0;
                for (r, info) in out.rows.iter().enumerate() {
                    if !info.supporting {
                        let e = (f[r] - out.f_f_star[fi]).abs();
                        worst.0 = worst.0.max(e);
                        assert!(
                            e < 1e-8,
                            "{name}: f_f = {} ≠ f_f* = {} ({e:e})",
                            f[r],
                            out.f_f_star[fi]
                        );
                        fi += 1;
                    } else {
                        // The controller's predicted supporting forces are the rigid-contact ones.
                        let e = (f[r] - info.force).abs() / f.amax().max(1.0);
                        assert!(e < 1e-8, "{name}: f_s prediction off by {e:e}");
                    }
                }
                assert_eq!(fi, out.f_f_star.len());
                worst.1 = worst.1.max(qdd_err);

                // The literal eq. (2): τ = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*).
                let sup: Vec<usize> = (0..k).filter(|&r| out.rows[r].supporting).collect();
                let frc: Vec<usize> = (0..k).filter(|&r| !out.rows[r].supporting).collect();
                let j_s = j_c.select_rows(sup.iter());
                let j_f = j_c.select_rows(frc.iter());
                let f_star = DVector::from_vec(out.f_f_star.clone());
                let b = &m * &out.qdd + &h - j_f.transpose() * f_star;
                let j_s_pinv = j_s.clone().pseudo_inverse(1e-10).unwrap();
                let n_s = DMatrix::identity(nv, nv) - &j_s_pinv * &j_s;
                let ns_st = n_s.transpose().columns(6, n).clone_owned();
                let svd = ns_st.clone().svd(true, true);
                let smax = svd.singular_values.max();
                let tau_ref = svd.pseudo_inverse(1e-10 * smax).unwrap() * n_s.transpose() * b;
                let tau_err = (&tau_ref - &out.tau).amax() / tau_ref.amax().max(1.0);
                worst.2 = worst.2.max(tau_err);
                assert!(
                    tau_err < 1e-8,
                    "{name}: τ differs from the literal eq. (2) by {tau_err:e}"
                );
            }
        }
    }
    eprintln!(
        "worst |f_f − f_f*| = {:e} N, q̈ error = {:e}, τ vs literal eq. (2) = {:e}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn tasks_are_met_in_priority_order() {
    let model = models::coman23();
    let mut rng = Rng(12);
    let stack = StackConfig {
        contacts: vec![surface("l_foot", "l_sole"), surface("r_foot", "r_sole")],
        tasks: vec![
            TaskConfig {
                name: "com".into(),
                kind: TaskKind::Com {
                    axes: "xy".into(),
                    target: Some([0.03, 0.01, 0.0]),
                },
                kp: 100.0,
                kd: None,
            },
            TaskConfig {
                name: "hand".into(),
                kind: TaskKind::Frame {
                    frame: FrameRef::Named("r_hand".into()),
                    rows: "xyz".into(),
                    position: Some([0.3, -0.3, 0.9]),
                    rpy: None,
                },
                kp: 50.0,
                kd: None,
            },
            TaskConfig {
                name: "posture".into(),
                kind: TaskKind::Posture {
                    joints_only: true,
                    target: None,
                },
                kp: 10.0,
                kd: None,
            },
        ],
        settings: ControllerSettings::default(),
    };
    for _ in 0..10 {
        let (q, v) = random_state(&model, &mut rng);
        let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
        let qdd_all = ctrl.step(0.0, &q, &v, &[]).unwrap().qdd.clone();
        // Each task's own rows: J q̈ = ẍ* − J̇q̇, evaluated through the controller's own fill.
        let mut only_com = stack.clone();
        only_com.tasks.truncate(1);
        let mut c1 = Controller::new(model.clone(), &only_com, &q, &v, 0.0).unwrap();
        let qdd_com = c1.step(0.0, &q, &v, &[]).unwrap().qdd.clone();
        let mut data = Data::new(&model);
        let jcom = jacobian_center_of_mass(&model, &mut data, &q).clone();
        // The COM task (feasible: 2 rows in the 17 left by the feet) is met exactly, whatever
        // the tasks below it ask.
        let a_all = (jcom.rows(0, 2) * &qdd_all).clone_owned();
        let a_com = (jcom.rows(0, 2) * &qdd_com).clone_owned();
        assert!(
            (&a_all - &a_com).amax() < 1e-9,
            "a lower task disturbed the COM task"
        );
        // And the ranks say every level got what it asked while DoFs remained.
        let ranks = &ctrl.output().task_ranks;
        assert_eq!(ranks[0], 2);
        assert_eq!(ranks[1], 3);
        assert_eq!(ranks[2], 29 - 12 - 2 - 3);
    }
}

#[test]
fn refused_configurations_keep_the_previous_one() {
    let model = models::coman23();
    let q = {
        let mut q = model.neutral();
        q[2] = 0.6;
        q
    };
    let v = DVector::zeros(model.nv);
    let stack = StackConfig {
        contacts: vec![surface("l_foot", "l_sole"), surface("r_foot", "r_sole")],
        tasks: tasks(),
        settings: ControllerSettings::default(),
    };
    let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
    let before = ctrl.step(0.0, &q, &v, &[]).unwrap().tau.clone();
    let mut only_hand = stack.clone();
    only_hand.contacts = vec![hand(&[])];
    // A single point cannot hold the base.
    match Controller::new(model.clone(), &only_hand, &q, &v, 0.0) {
        Err(ControlError::CannotHoldBase { rank: 3 }) => {}
        other => panic!("expected CannotHoldBase {{ rank: 3 }}, got {other:?}"),
    }
    let refusals: Vec<(ConfigChange, &str)> = vec![
        (
            ConfigChange::SetStack { stack: only_hand },
            "cannot hold the floating base",
        ),
        (
            ConfigChange::SetForce {
                contact: "l_foot".into(),
                row: 2,
                target: 50.0,
                duration: 1.0,
            },
            "",
        ),
        (
            ConfigChange::SetForce {
                contact: "nope".into(),
                row: 2,
                target: 50.0,
                duration: 1.0,
            },
            "unknown contact 'nope'",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 7,
                target: 50.0,
                duration: 1.0,
            },
            "row index",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 2,
                target: 5000.0,
                duration: 1.0,
            },
            "beyond the limit",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 2,
                target: f64::NAN,
                duration: 1.0,
            },
            "non-finite",
        ),
        (
            ConfigChange::SetGains {
                task: "com".into(),
                kp: -1.0,
                kd: None,
                duration: 0.0,
            },
            "must not be negative",
        ),
        (
            ConfigChange::SetGains {
                task: "nope".into(),
                kp: 1.0,
                kd: None,
                duration: 0.0,
            },
            "unknown task",
        ),
        (
            ConfigChange::SetCom {
                task: None,
                target: [5.0, 0.0, 0.5],
                duration: 1.0,
            },
            "beyond the limit",
        ),
        (
            ConfigChange::SetPosture {
                task: "posture".into(),
                target: vec![0.0; 3],
                duration: 1.0,
            },
            "expected 23",
        ),
        (
            ConfigChange::RemoveContact {
                contact: "l_foot".into(),
                duration: 0.0,
            },
            "",
        ),
        (
            ConfigChange::AddContact {
                contact: surface("l_foot", "l_sole"),
                duration: 1.0,
                release_task: None,
                immediate: true,
            },
            "used twice",
        ),
        (
            ConfigChange::AddContact {
                contact: surface("x", "no_frame"),
                duration: 1.0,
                release_task: None,
                immediate: true,
            },
            "unknown frame",
        ),
    ];
    // Removing the left foot leaves the right foot: allowed. Everything else here is refused
    // or, for the first SetForce (the left foot's normal row force-controlled), allowed.
    let mut refused = 0;
    for (change, expect) in refusals {
        let mut probe = ctrl.clone();
        match probe.apply(&change, 0.0) {
            Ok(()) => assert!(expect.is_empty(), "{change:?} should have been refused"),
            Err(e) => {
                assert!(!expect.is_empty(), "{change:?} refused: {e}");
                assert!(
                    e.to_string().contains(expect),
                    "'{e}' should say '{expect}'"
                );
                // Nothing changed.
                let after = probe.step(0.0, &q, &v, &[]).unwrap().tau.clone();
                assert_eq!(after, before);
                refused += 1;
            }
        }
    }
    assert_eq!(refused, 11);
    // Breaking both feet leaves nothing to hold the base: the second is refused.
    ctrl.apply(
        &ConfigChange::RemoveContact {
            contact: "l_foot".into(),
            duration: 1.0,
        },
        0.0,
    )
    .unwrap();
    let err = ctrl
        .apply(
            &ConfigChange::RemoveContact {
                contact: "r_foot".into(),
                duration: 1.0,
            },
            0.0,
        )
        .unwrap_err();
    assert!(matches!(err, ControlError::CannotHoldBase { .. }), "{err}");
    // Non-finite state is refused by the step, with no torque.
    let mut bad = q.clone();
    bad[10] = f64::NAN;
    assert!(matches!(
        ctrl.step(0.0, &bad, &v, &[]),
        Err(ControlError::InvalidState(_))
    ));
}
