//! The controller against the exact rigid-contact dynamics: for random states and stacks of
//! `coman23`, solving `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]` with the
//! controller's τ gives back `f_f = f_f*` and `q̈ = q̈₁`; τ equals the literal
//! `(N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)` of eq. (2); tasks are met in priority order.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::contact::{Phase, RowMode};
use pfc_service::{ControlError, Controller};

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

fn surface(name: &str, frame: &str) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind: ContactKind::Surface,
        directions: None,
        normal: None,
        force_control: vec![],
        feedback: None,
    }
}

fn hand(force_rows: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: force_rows
            .iter()
            .map(|&(row, target)| ForceRow { row, target })
            .collect(),
        feedback: None,
    }
}

fn tasks() -> Vec<TaskConfig> {
    vec![
        TaskConfig {
            name: "com".into(),
            kind: TaskKind::Com {
                axes: "xy".into(),
                target: Some([0.05, -0.02, 0.0]),
            },
            kp: 100.0,
            kd: None,
        },
        TaskConfig {
            name: "posture".into(),
            kind: TaskKind::Posture {
                joints_only: false,
                target: None,
            },
            kp: 10.0,
            kd: None,
        },
    ]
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
            s(vec![
                surface("l_foot", "l_sole"),
                r_foot_f.clone(),
                hand(&[]),
            ]),
        ),
        (
            "offset points: feet off their soles, hand 3 force rows off its frame",
            s(vec![
                offset(surface("l_foot", "l_sole"), [0.03, 0.01, -0.005]),
                offset(r_foot_f.clone(), [-0.02, 0.015, 0.0]),
                offset(hand(&[(0, 20.0), (1, 4.0), (2, -3.0)]), [0.05, -0.02, 0.1]),
            ]),
        ),
        (
            "tilted directions: right foot rotated rows with 3 force rows, hand on a tilted normal",
            s(vec![
                offset(surface("l_foot", "l_sole"), [0.02, 0.0, 0.0]),
                tilted(r_foot_f.clone()),
                ContactConfig {
                    normal: Some([0.3, 0.9, -0.2]),
                    ..offset(hand(&[(0, 15.0), (2, 2.0)]), [0.0, 0.03, 0.05])
                },
            ]),
        ),
        (
            "Righetti: every row supporting, the force rows' targets ignored",
            StackConfig {
                settings: ControllerSettings {
                    mode: ControlMode::Righetti,
                    ..settings.clone()
                },
                ..s(vec![
                    offset(surface("l_foot", "l_sole"), [0.01, 0.02, 0.0]),
                    tilted(r_foot_f),
                    hand(&[(0, 20.0)]),
                ])
            },
        ),
    ]
}

/// The contact moved to a point off its frame's origin.
fn offset(mut c: ContactConfig, offset: [f64; 3]) -> ContactConfig {
    c.frame = FrameRef::Offset {
        link: c.frame.base_name().to_string(),
        offset,
    };
    c
}

/// The contact's rows along directions rotated off the world axes (about z by 0.4 rad, then
/// about x by 0.2 rad).
fn tilted(mut c: ContactConfig) -> ContactConfig {
    let r = nalgebra::Rotation3::from_euler_angles(0.2, 0.0, 0.4);
    let m = r.matrix();
    c.directions = Some([0, 1, 2].map(|k| [m[(0, k)], m[(1, k)], m[(2, k)]]));
    c.normal = None;
    c
}

/// The rows of `J_c` and `J̇_c q̇` rebuilt from the output layout with the dynamics library's
/// frame primitives: for a point `p = o + r` (`r = R·offset`, world axes) of a frame with
/// origin `o`, `J_p = J_o + [J_ω × r]` column by column and `a_p = a_o + α × r + ω × (ω × r)`
/// (classical accelerations with `q̈ = 0`); moment rows take the frame's angular rows.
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
        let w = frame_velocity(model, &data, frame, ReferenceFrame::LocalWorldAligned).angular;
        let offset =
            update_frame_placement(model, &mut data, frame).rotation * contact.point.offset;
        let d = nalgebra::Vector3::from(info.direction);
        if info.row < 3 {
            for c in 0..model.nv {
                let lin = nalgebra::Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]);
                let ang = nalgebra::Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
                j_c[(r, c)] = d.dot(&(lin + ang.cross(&offset)));
            }
            let a_p = acc.linear + acc.angular.cross(&offset) + w.cross(&w.cross(&offset));
            drift[r] = d.dot(&a_p);
        } else {
            for c in 0..model.nv {
                j_c[(r, c)] = d.x * jac[(3, c)] + d.y * jac[(4, c)] + d.z * jac[(5, c)];
            }
            drift[r] = d.dot(&acc.angular);
        }
    }
    (j_c, drift)
}

/// The literal eq. (2) for one row layout: `τ = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)`, with the
/// supporting rows `sup` and the force rows `frc` (forces `f`) of `j_c`.
fn literal_tau(
    j_c: &DMatrix<f64>,
    sup: &[usize],
    frc: &[usize],
    f: &[f64],
    m_qdd_h: &DVector<f64>,
) -> DVector<f64> {
    let nv = j_c.ncols();
    let n = nv - 6;
    let j_s = j_c.select_rows(sup.iter());
    let j_f = j_c.select_rows(frc.iter());
    let b = m_qdd_h - j_f.transpose() * DVector::from_column_slice(f);
    let j_s_pinv = j_s.clone().pseudo_inverse(1e-10).unwrap();
    let n_s = DMatrix::identity(nv, nv) - &j_s_pinv * &j_s;
    let ns_st = n_s.transpose().columns(6, n).clone_owned();
    let svd = ns_st.clone().svd(true, true);
    let smax = svd.singular_values.max();
    svd.pseudo_inverse(1e-10 * smax).unwrap() * n_s.transpose() * b
}

/// The worst errors of one step: `|f_f − f_f*|` (N), `q̈` against `q̈₁` and τ against the
/// literal eq. (2) (relative).
#[derive(Clone, Copy, Debug, Default)]
struct Worst {
    force: f64,
    qdd: f64,
    tau: f64,
}

impl Worst {
    fn max(self, o: Worst) -> Worst {
        Worst {
            force: self.force.max(o.force),
            qdd: self.qdd.max(o.qdd),
            tau: self.tau.max(o.tau),
        }
    }
}

/// Checks the controller's last step at `(t, q, v)` against the rigid-contact dynamics
/// `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]`: `q̈ = q̈₁`, `f_f = f_f*` on the
/// force rows, the predicted forces on the supporting rows; and τ against the literal eq. (2).
/// During a handover τ is the minimum-jerk blend `s·τ(new layout) + (1 − s)·τ(old layout)`,
/// the old layout holding the handed-over rows' forces, and so is the literal reference.
fn check_exact(
    name: &str,
    model: &Model,
    ctrl: &Controller,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Worst {
    let out = ctrl.output().clone();
    let damping = ctrl.settings().constraint_damping;
    let mut data = Data::new(model);
    let (nv, n) = (model.nv, model.nv - 6);
    assert_eq!(out.clipped, 0, "{name}: a torque was clipped");
    let (j_c, drift) = constraint_rows(model, ctrl, q, v);
    let k = j_c.nrows();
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
    rhs.rows_mut(nv, k)
        .copy_from(&(-&drift - &j_c * v * damping));
    let sol = kkt.lu().solve(&rhs).expect("J_c has full row rank");
    let (qdd, f) = (sol.rows(0, nv).clone_owned(), sol.rows(nv, k).clone_owned());
    let mut worst = Worst {
        qdd: (&qdd - &out.qdd).amax() / out.qdd.amax().max(1.0),
        ..Worst::default()
    };
    assert!(worst.qdd < 1e-8, "{name}: q̈ ≠ q̈₁ ({:e})", worst.qdd);
    let mut fi = 0;
    for (r, info) in out.rows.iter().enumerate() {
        if !info.supporting {
            let e = (f[r] - out.f_f_star[fi]).abs();
            worst.force = worst.force.max(e);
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
            assert!(e < 1e-8, "{name}: f_s prediction of row {r} off by {e:e}");
        }
    }
    assert_eq!(fi, out.f_f_star.len());

    let m_qdd_h = &m * &out.qdd + &h;
    let sup: Vec<usize> = (0..k).filter(|&r| out.rows[r].supporting).collect();
    let frc: Vec<usize> = (0..k).filter(|&r| !out.rows[r].supporting).collect();
    let mut tau_ref = literal_tau(&j_c, &sup, &frc, &out.f_f_star, &m_qdd_h);
    // Rows in a handover: the old layout holds their force.
    let mut blend = 1.0f64;
    let (mut sup_old, mut frc_old, mut f_old) = (vec![], vec![], vec![]);
    let mut fi = 0;
    for (r, info) in out.rows.iter().enumerate() {
        let mode = ctrl.contacts()[info.contact].rows[info.row];
        if let RowMode::Handover {
            force,
            t0,
            duration,
        } = mode
        {
            let x = ((t - t0) / duration).clamp(0.0, 1.0);
            blend = blend.min(x * x * x * (10.0 - 15.0 * x + 6.0 * x * x));
            frc_old.push(r);
            f_old.push(force);
        } else if info.supporting {
            sup_old.push(r);
        } else {
            frc_old.push(r);
            f_old.push(out.f_f_star[fi]);
        }
        if !info.supporting {
            fi += 1;
        }
    }
    if blend < 1.0 {
        let tau_old = literal_tau(&j_c, &sup_old, &frc_old, &f_old, &m_qdd_h);
        tau_ref = &tau_ref * blend + tau_old * (1.0 - blend);
    }
    worst.tau = (&tau_ref - &out.tau).amax() / tau_ref.amax().max(1.0);
    assert!(
        worst.tau < 1e-8,
        "{name}: τ differs from the literal eq. (2) by {:e}",
        worst.tau
    );
    worst
}

#[test]
fn torques_give_the_force_targets_and_the_accelerations_under_rigid_contacts() {
    let model = models::coman23();
    let mut rng = Rng(11);
    let mut worst = Worst::default();
    for (name, stack) in stacks() {
        for damping in [0.0, 50.0] {
            let mut stack = stack.clone();
            stack.settings.constraint_damping = damping;
            for _ in 0..10 {
                let (q, v) = random_state(&model, &mut rng);
                let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                ctrl.step(0.0, &q, &v, &[])
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                worst = worst.max(check_exact(name, &model, &ctrl, 0.0, &q, &v));
            }
        }
    }
    eprintln!(
        "worst |f_f − f_f*| = {:e} N, q̈ error = {:e}, τ vs literal eq. (2) = {:e}",
        worst.force, worst.qdd, worst.tau
    );
}

/// What a case of [`exact_during_ramps_makes_breaks_and_handovers`] must be in when checked.
#[derive(Clone, Copy, Debug)]
enum During {
    /// A force ramp not at its end.
    Ramp,
    /// A contact being broken.
    Break,
    /// A contact being made.
    Make,
    /// A row handed over, its blend strictly between 0 and 1.
    Handover,
}

#[test]
fn exact_during_ramps_makes_breaks_and_handovers() {
    let model = models::coman23();
    let mut rng = Rng(13);
    let settings = ControllerSettings {
        clip_to_effort_limits: false,
        ..ControllerSettings::default()
    };
    let feet = vec![
        offset(surface("l_foot", "l_sole"), [0.02, 0.0, 0.0]),
        tilted(surface("r_foot", "r_sole")),
    ];
    let with_hand = {
        let mut c = feet.clone();
        c.push(offset(hand(&[(0, 20.0), (2, 1.5)]), [0.0, 0.03, 0.05]));
        c
    };
    let make_hand = ConfigChange::AddContact {
        contact: offset(hand(&[(0, 12.0)]), [0.01, 0.0, 0.04]),
        duration: 0.2,
        release_task: None,
        immediate: true,
    };
    let set_force =
        |contact: &str, row: usize, target: f64, duration: f64| ConfigChange::SetForce {
            contact: contact.into(),
            row,
            target,
            duration,
        };
    // (name, contacts, changes at t = 0, step times (the last one checked), what it is in).
    let cases: Vec<(
        &str,
        &Vec<ContactConfig>,
        Vec<ConfigChange>,
        Vec<f64>,
        During,
    )> = vec![
        (
            "a force ramp",
            &with_hand,
            vec![set_force("r_hand", 0, 35.0, 1.0)],
            vec![0.37],
            During::Ramp,
        ),
        (
            "a supporting row turned force-controlled, mid-ramp",
            &with_hand,
            vec![set_force("r_foot", 0, 6.0, 0.8)],
            vec![0.0, 0.5],
            During::Ramp,
        ),
        (
            "a break, mid-ramp",
            &with_hand,
            vec![ConfigChange::RemoveContact {
                contact: "r_hand".into(),
                duration: 1.0,
            }],
            vec![0.0, 0.6],
            During::Break,
        ),
        (
            "a make, mid-ramp",
            &feet,
            vec![make_hand.clone()],
            vec![0.1],
            During::Make,
        ),
        (
            "a handover",
            &with_hand,
            vec![ConfigChange::SupportRow {
                contact: "r_hand".into(),
                row: 0,
            }],
            vec![0.12],
            During::Handover,
        ),
        (
            "the handover at the end of a make",
            &feet,
            vec![make_hand],
            vec![0.1, 0.25, 0.4],
            During::Handover,
        ),
    ];
    let mut worst = Worst::default();
    for (name, contacts, changes, times, during) in cases {
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let stack = StackConfig {
                contacts: contacts.clone(),
                tasks: tasks(),
                settings: settings.clone(),
            };
            let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
            for change in &changes {
                ctrl.apply(change, 0.0)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            for &t in &times {
                ctrl.step(t, &q, &v, &[])
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            let t = *times.last().unwrap();
            let rows = || {
                ctrl.contacts()
                    .iter()
                    .flat_map(|c| c.rows[..c.nrows()].iter())
            };
            let is = match during {
                During::Ramp => rows().any(|r| matches!(r, RowMode::Force(m) if !m.done(t) && m.from != m.to)),
                During::Break => ctrl.contacts().iter().any(|c| matches!(c.phase, Phase::Breaking { end } if end > t)),
                During::Make => ctrl.contacts().iter().any(|c| matches!(c.phase, Phase::Making { end, .. } if end > t)),
                During::Handover => rows().any(|r| {
                    matches!(r, RowMode::Handover { t0, duration, .. } if t > *t0 && t < t0 + duration)
                }),
            };
            assert!(is, "{name}: not {during:?} at t = {t}");
            worst = worst.max(check_exact(name, &model, &ctrl, t, &q, &v));
        }
    }
    eprintln!(
        "during ramps, makes, breaks and handovers: worst |f_f − f_f*| = {:e} N, q̈ error = {:e}, τ vs literal eq. (2) = {:e}",
        worst.force, worst.qdd, worst.tau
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
    let zeros = DVector::zeros(model.nv);
    let mut worst = [0.0f64; 3];
    for _ in 0..10 {
        let (q, v) = random_state(&model, &mut rng);
        let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
        let qdd = ctrl.step(0.0, &q, &v, &[]).unwrap().qdd.clone();
        let mut data = Data::new(&model);
        // Level 0, the contacts (K_d = 0): J_c q̈ = −J̇_c q̇.
        let (j_c, drift) = constraint_rows(&model, &ctrl, &q, &v);
        let e = (&j_c * &qdd + &drift).amax() / drift.amax().max(1.0);
        worst[0] = worst[0].max(e);
        assert!(e < 1e-9, "constraint level not met: {e:e}");

        // Level 1, the COM on x, y (target held at [0.03, 0.01], Kp 100, Kd 2√Kp = 20):
        // J q̈ = ẍ* − J̇q̇ with ẍ* = Kp (x_ref − x) − Kd ẋ.
        center_of_mass(&model, &mut data, &q, &v, &zeros);
        let (x, xd, com_drift) = (data.com, data.vcom, data.acom);
        let jcom = jacobian_center_of_mass(&model, &mut data, &q).clone();
        assert_close_to_fd(&model, &q, &v, &com_drift, |q| {
            jacobian_center_of_mass(&model, &mut Data::new(&model), q).clone()
        });
        for (k, target) in [0.03, 0.01].into_iter().enumerate() {
            let xdd_star = 100.0 * (target - x[k]) - 20.0 * xd[k];
            let got = (jcom.row(k) * &qdd)[0] + com_drift[k];
            let e = (got - xdd_star).abs() / xdd_star.abs().max(1.0);
            worst[1] = worst[1].max(e);
            assert!(
                e < 1e-9,
                "COM row {k}: J q̈ + J̇q̇ = {got} ≠ ẍ* = {xdd_star} ({e:e})"
            );
        }

        // Level 2, the hand's position (target held at [0.3, −0.3, 0.9], Kp 50, Kd 2√50).
        let hand = model.frame_id("r_hand").unwrap();
        let (jac, p, pd, a) = frame_point_kinematics(&model, hand, &q, &v);
        assert_close_to_fd(&model, &q, &v, &a, |q| {
            frame_point_kinematics(&model, hand, q, &DVector::zeros(model.nv)).0
        });
        let (kp, kd) = (50.0, 2.0 * 50f64.sqrt());
        for (k, target) in [0.3, -0.3, 0.9].into_iter().enumerate() {
            let xdd_star = kp * (target - p[k]) - kd * pd[k];
            let got = (jac.row(k) * &qdd)[0] + a[k];
            let e = (got - xdd_star).abs() / xdd_star.abs().max(1.0);
            worst[2] = worst[2].max(e);
            assert!(
                e < 1e-9,
                "hand row {k}: J q̈ + J̇q̇ = {got} ≠ ẍ* = {xdd_star} ({e:e})"
            );
        }

        // The ranks: every feasible level got what it asked; the posture (23 rows) only the
        // DoFs left.
        let ranks = &ctrl.output().task_ranks;
        assert_eq!(ranks[0], 2);
        assert_eq!(ranks[1], 3);
        assert_eq!(ranks[2], 29 - 12 - 2 - 3);
    }
    eprintln!(
        "worst relative residual of J q̈ = ẍ* − J̇q̇: contacts {:e}, COM {:e}, hand {:e}",
        worst[0], worst[1], worst[2]
    );
}

/// A frame origin's linear Jacobian (3 × nv), position, velocity and classical acceleration
/// with `q̈ = 0` (`J̇q̇`), world axes.
fn frame_point_kinematics(
    model: &Model,
    frame: usize,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (
    DMatrix<f64>,
    nalgebra::Vector3<f64>,
    nalgebra::Vector3<f64>,
    nalgebra::Vector3<f64>,
) {
    let mut data = Data::new(model);
    compute_joint_jacobians(model, &mut data, q);
    forward_kinematics_acc(model, &mut data, q, v, &DVector::zeros(model.nv));
    let mut jac = DMatrix::zeros(6, model.nv);
    frame_jacobian(
        model,
        &data,
        frame,
        ReferenceFrame::LocalWorldAligned,
        &mut jac,
    );
    let p = update_frame_placement(model, &mut data, frame).translation;
    let pd = frame_velocity(model, &data, frame, ReferenceFrame::LocalWorldAligned).linear;
    let a =
        frame_classical_acceleration(model, &data, frame, ReferenceFrame::LocalWorldAligned).linear;
    (jac.rows(0, 3).clone_owned(), p, pd, a)
}

/// Checks a drift `J̇q̇` against the central difference `(J(q ⊕ hv) − J(q ⊖ hv)) v / 2h`
/// (along `q(s) = q ⊕ s·v` the generalised acceleration is zero).
fn assert_close_to_fd(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    drift: &nalgebra::Vector3<f64>,
    mut jacobian: impl FnMut(&DVector<f64>) -> DMatrix<f64>,
) {
    let h = 1e-6;
    let (mut qp, mut qm) = (q.clone(), q.clone());
    integrate(model, q, &(v * h), &mut qp);
    integrate(model, q, &(v * -h), &mut qm);
    let fd = (jacobian(&qp) * v - jacobian(&qm) * v) / (2.0 * h);
    let e = (fd.rows(0, 3) - drift).amax();
    assert!(
        e < 1e-5 * drift.amax().max(1.0),
        "J̇q̇ {drift:?} vs finite differences {fd:?}"
    );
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
