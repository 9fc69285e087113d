//! The constrained choice of the internal forces (the QP of `law.rs`, on by default) against
//! the exact rigid-contact dynamics. For random states and stacks of `coman23`:
//! - `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]` with the controller's τ still
//!   gives `f_f = f_f*` and `q̈ = q̈₁` to round-off, and the predicted `f_s` are its forces;
//! - when the QP is optimal, every limit holds on those rigid-contact forces, recomputed here
//!   from the contact frames (friction cone, minimum normal force, CoP inside the sole, torque
//!   bounds), and the certificate's margins are the recomputed ones;
//! - with no active limit τ is the least-norm τ; with active limits its norm is not below it;
//! - an infeasible QP is flagged, with the largest violation; f_f and q̈ stay exact;
//! - the same state twice: the warm start finds the optimum with no search.

use nalgebra::{DMatrix, DVector, Vector3};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::law::QpOutcome;
use pfc_service::Controller;

use pfc_tests::rng::SplitMix64 as Rng;

fn random_state(model: &Model, rng: &mut Rng) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.6;
    let quat = nalgebra::UnitQuaternion::from_euler_angles(
        0.1 * rng.uniform(),
        0.1 * rng.uniform(),
        0.5 * rng.uniform(),
    );
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    for k in 7..model.nq {
        q[k] = 0.3 * rng.uniform();
    }
    let v = DVector::from_fn(model.nv, |_, _| 0.3 * rng.uniform());
    (q, v)
}

fn limits(mu: f64, min_normal: f64, sole: Option<([f64; 2], [f64; 2])>) -> ContactLimits {
    ContactLimits {
        friction: mu,
        friction_faces: 4,
        min_normal_force: min_normal,
        sole: sole.map(|(x, y)| Sole::Rectangle(SoleRectangle { x, y })),
    }
}

fn foot(name: &str, frame: &str, l: ContactLimits, force: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind: ContactKind::Surface,
        directions: None,
        limits: l,
        normal: None,
        force_control: force
            .iter()
            .map(|&(row, target)| ForceRow { row, target })
            .collect(),
    }
}

fn hand(l: ContactLimits, force: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        limits: l,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: force
            .iter()
            .map(|&(row, target)| ForceRow { row, target })
            .collect(),
    }
}

const SOLE: ([f64; 2], [f64; 2]) = ([-0.07, 0.13], [-0.05, 0.05]);
const SMALL_SOLE: ([f64; 2], [f64; 2]) = ([-0.02, 0.05], [-0.02, 0.02]);

fn stacks() -> Vec<(&'static str, StackConfig)> {
    let settings = ControllerSettings {
        clip_to_effort_limits: false,
        ..ControllerSettings::default()
    };
    let tasks = vec![
        TaskConfig {
            name: "com".into(),
            kind: TaskKind::Com {
                axes: "xy".into(),
                target: Some([0.05, -0.02, 0.0]),
            },
            kp: 100.0,
            kd: None,
        },
        TaskConfig::posture("posture", 10.0),
    ];
    let s = |contacts: Vec<ContactConfig>, settings: &ControllerSettings| StackConfig {
        contacts,
        tasks: tasks.clone(),
        settings: settings.clone(),
    };
    let bounded = ControllerSettings {
        max_torque: Some(TorqueLimit::All(25.0)),
        ..settings.clone()
    };
    let sole = limits(0.8, 10.0, Some(SOLE));
    let tight = limits(0.3, 60.0, Some(SMALL_SOLE));
    vec![
        (
            "two feet with soles + hand, 1 force row",
            s(
                vec![
                    foot("l_foot", "l_sole", sole.clone(), &[]),
                    foot("r_foot", "r_sole", sole.clone(), &[]),
                    hand(limits(0.8, 0.0, None), &[(0, 20.0)]),
                ],
                &settings,
            ),
        ),
        (
            "tight limits + hand, 1 force row",
            s(
                vec![
                    foot("l_foot", "l_sole", tight.clone(), &[]),
                    foot("r_foot", "r_sole", tight.clone(), &[]),
                    hand(limits(0.3, 0.0, None), &[(0, 20.0)]),
                ],
                &settings,
            ),
        ),
        (
            "two feet with soles + hand supporting, 5 N minimum",
            s(
                vec![
                    foot("l_foot", "l_sole", sole.clone(), &[]),
                    foot("r_foot", "r_sole", sole.clone(), &[]),
                    hand(limits(0.8, 5.0, None), &[]),
                ],
                &settings,
            ),
        ),
        (
            "right foot 3 force rows, its moments supporting in the sole",
            s(
                vec![
                    foot("l_foot", "l_sole", sole.clone(), &[]),
                    foot(
                        "r_foot",
                        "r_sole",
                        sole.clone(),
                        &[(0, 3.0), (1, -2.0), (2, 80.0)],
                    ),
                ],
                &settings,
            ),
        ),
        (
            "two feet with soles, torques within 25 N·m",
            s(
                vec![
                    foot("l_foot", "l_sole", sole.clone(), &[]),
                    foot("r_foot", "r_sole", sole, &[]),
                ],
                &bounded,
            ),
        ),
    ]
}

/// `J_c` and `J̇_c q̇` rebuilt from the output layout with the dynamics library.
fn constraint_rows(
    model: &Model,
    ctrl: &Controller,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    compute_joint_jacobians(model, data, q);
    forward_kinematics_acc(model, data, q, v, &DVector::zeros(model.nv));
    let rows = &ctrl.output().rows;
    let mut j_c = DMatrix::zeros(rows.len(), model.nv);
    let mut drift = DVector::zeros(rows.len());
    let mut jac = DMatrix::zeros(6, model.nv);
    for (r, info) in rows.iter().enumerate() {
        let frame = ctrl.contacts()[info.contact].point.frame;
        frame_jacobian(
            model,
            data,
            frame,
            ReferenceFrame::LocalWorldAligned,
            &mut jac,
        );
        let acc =
            frame_classical_acceleration(model, data, frame, ReferenceFrame::LocalWorldAligned);
        let d = Vector3::from(info.direction);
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

/// The rigid-contact `(q̈, f)` for the controller's τ.
fn rigid_contact(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    j_c: &DMatrix<f64>,
    drift: &DVector<f64>,
    damping: f64,
) -> (DVector<f64>, DVector<f64>) {
    let (nv, k) = (model.nv, j_c.nrows());
    let m = crba(model, data, q).clone();
    let h = nonlinear_effects(model, data, q, v).clone();
    let mut kkt = DMatrix::zeros(nv + k, nv + k);
    kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
    kkt.view_mut((0, nv), (nv, k))
        .copy_from(&(-j_c.transpose()));
    kkt.view_mut((nv, 0), (k, nv)).copy_from(j_c);
    let mut rhs = DVector::zeros(nv + k);
    let mut st_tau = DVector::zeros(nv);
    st_tau.rows_mut(6, nv - 6).copy_from(tau);
    rhs.rows_mut(0, nv).copy_from(&(st_tau - &h));
    rhs.rows_mut(nv, k).copy_from(&(-drift - j_c * v * damping));
    let sol = kkt.lu().solve(&rhs).expect("J_c has full row rank");
    (sol.rows(0, nv).clone_owned(), sol.rows(nv, k).clone_owned())
}

/// Per contact: (normal force, friction margin, CoP margin) from the rigid-contact row forces,
/// computed from the configuration (not from the controller's limit rows).
fn recomputed_margins(
    model: &Model,
    data: &Data,
    ctrl: &Controller,
    cfg: &StackConfig,
    f: &DVector<f64>,
) -> Vec<(usize, f64, f64, Option<f64>)> {
    let rows = &ctrl.output().rows;
    let mut out = Vec::new();
    for (ci, contact) in ctrl.contacts().iter().enumerate() {
        let lim = &cfg
            .contacts
            .iter()
            .find(|c| c.name == contact.name)
            .unwrap()
            .limits;
        let (mut fw, mut mw) = (Vector3::zeros(), Vector3::zeros());
        let mut any_support = false;
        for (r, info) in rows.iter().enumerate().filter(|(_, i)| i.contact == ci) {
            any_support |= info.supporting;
            let d = Vector3::from(info.direction);
            if info.row < 3 {
                fw += d * f[r];
            } else {
                mw += d * f[r];
            }
        }
        if !any_support {
            continue;
        }
        let rot = contact.point.placement(model, data).rotation;
        let n = match contact.kind {
            ContactKind::Point => Vector3::new(0.0, 1.0, 0.0),
            ContactKind::Surface => rot.column(2).into_owned(),
        };
        let fn_ = n.dot(&fw);
        let ft = (fw - n * fn_).norm();
        let cop = lim.sole.as_ref().and_then(|s| {
            let Sole::Rectangle(r) = s else {
                unreachable!()
            };
            let fz = rot.column(2).dot(&fw);
            (fz > 0.0).then(|| {
                let px = -rot.column(1).dot(&mw) / fz;
                let py = rot.column(0).dot(&mw) / fz;
                (px - r.x[0])
                    .min(r.x[1] - px)
                    .min(py - r.y[0])
                    .min(r.y[1] - py)
            })
        });
        out.push((ci, fn_, lim.friction * fn_ - ft, cop));
    }
    out
}

#[test]
fn the_qp_keeps_the_limits_and_eq_2_stays_exact() {
    let model = models::coman23();
    let mut rng = Rng(21);
    let mut data = Data::new(&model);
    let mut counts = std::collections::BTreeMap::<String, [usize; 3]>::new();
    let mut worst = (0.0f64, 0.0f64);
    for (name, stack) in stacks() {
        let mut off = stack.clone();
        off.settings.internal_forces.constrained = false;
        for damping in [0.0, 50.0] {
            let mut stack = stack.clone();
            stack.settings.constraint_damping = damping;
            off.settings.constraint_damping = damping;
            for trial in 0..12 {
                let what = format!("{name}, K_d {damping}, trial {trial}");
                let (q, v) = random_state(&model, &mut rng);
                let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
                let out = ctrl.step(0.0, &q, &v, &[]).unwrap().clone();
                let cert = out.certificate.clone();
                let (j_c, drift) = constraint_rows(&model, &ctrl, &mut data, &q, &v);
                let (qdd, f) =
                    rigid_contact(&model, &mut data, &q, &v, &out.tau, &j_c, &drift, damping);
                if out.clipped > 0 {
                    // Only where the QP could not keep the torque bounds: eq. (2) is broken by
                    // the clipping, and the certificate predicts by how much.
                    assert_eq!(cert.qp.outcome, QpOutcome::Infeasible, "{what}");
                    let mut err2 = 0.0;
                    let mut fi = 0;
                    for (r, info) in out.rows.iter().enumerate() {
                        if !info.supporting {
                            err2 += (f[r] - out.f_f_star[fi]).powi(2);
                            fi += 1;
                        }
                    }
                    let predicted = cert.force_error.expect("evaluated when clipped");
                    assert!(
                        (predicted - err2.sqrt()).abs() <= 1e-6 * (1.0 + err2.sqrt()),
                        "{what}: predicted ‖f_f − f_f*‖ {predicted} vs {}",
                        err2.sqrt()
                    );
                    assert!(cert.dynamics_residual > 1e-6, "{what}");
                    counts.entry(format!("{name} (clipped)")).or_default()[2] += 1;
                    continue;
                }
                // Eq. (2) exact, whatever y the QP chose.
                let qdd_err = (&qdd - &out.qdd).amax() / out.qdd.amax().max(1.0);
                assert!(qdd_err < 1e-8, "{what}: q̈ ≠ q̈₁ ({qdd_err:e})");
                let mut fi = 0;
                for (r, info) in out.rows.iter().enumerate() {
                    if info.supporting {
                        let e = (f[r] - info.force).abs() / f.amax().max(1.0);
                        assert!(e < 1e-8, "{what}: f_s prediction off by {e:e}");
                    } else {
                        let e = (f[r] - out.f_f_star[fi]).abs();
                        worst.0 = worst.0.max(e);
                        assert!(e < 1e-8, "{what}: |f_f − f_f*| = {e:e}");
                        fi += 1;
                    }
                }
                // The certificate's residuals are round-off, its force error zero.
                let scale = 1.0 + out.tau.amax() + f.amax();
                assert!(cert.dynamics_residual < 1e-9 * scale, "{what}: {cert:?}");
                assert!(
                    cert.constraint_residual < 1e-9 * (1.0 + drift.amax()),
                    "{what}"
                );
                assert_eq!(cert.force_error, Some(0.0), "{what}");
                assert_eq!(cert.base_rank, 6);
                // The margins, recomputed from the rigid-contact forces.
                forward_kinematics(&model, &mut data, &q);
                let mine = recomputed_margins(&model, &data, &ctrl, &stack, &f);
                assert_eq!(mine.len(), cert.contacts.len(), "{what}");
                for ((ci, fn_, fr, cop), c) in mine.iter().zip(&cert.contacts) {
                    assert_eq!(*ci, c.contact);
                    assert!((fn_ - c.margins.normal).abs() < 1e-7 * scale, "{what}");
                    assert!((fr - c.margins.friction).abs() < 1e-7 * scale, "{what}");
                    match (cop, c.margins.cop) {
                        (Some(a), Some(b)) => {
                            assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{what}: {a} {b}")
                        }
                        (None, None) => {}
                        other => panic!("{what}: CoP margins {other:?}"),
                    }
                }
                let entry = counts.entry(name.to_string()).or_default();
                match cert.qp.outcome {
                    QpOutcome::Optimal => {
                        entry[0] += 1;
                        if cert.qp.active > 0 {
                            entry[1] += 1;
                        }
                        assert!(cert.qp.violation < 1e-8 * scale, "{what}: {cert:?}");
                        let cfg_of = |ci: usize| {
                            let n = &ctrl.contacts()[ci].name;
                            stack.contacts.iter().find(|c| &c.name == n).unwrap()
                        };
                        for (ci, fn_, fr, cop) in &mine {
                            let lim = &cfg_of(*ci).limits;
                            let tol = 1e-7 * scale;
                            assert!(*fn_ >= lim.min_normal_force - tol, "{what}: f_n {fn_}");
                            assert!(*fr >= -tol, "{what}: outside the friction cone by {fr}");
                            if let Some(c) = cop {
                                assert!(*c >= -1e-9, "{what}: CoP outside the sole by {c} m");
                            }
                            worst.1 = worst.1.max(-fr.min(0.0));
                        }
                        if let Some(TorqueLimit::All(m)) = stack.settings.max_torque {
                            assert!(out.tau.amax() <= m * (1.0 + 1e-9), "{what}");
                        }
                        // Against the least-norm τ.
                        let mut c_off = Controller::new(model.clone(), &off, &q, &v, 0.0).unwrap();
                        let tau_ln = c_off.step(0.0, &q, &v, &[]).unwrap().tau.clone();
                        if cert.qp.active == 0 {
                            let e = (&out.tau - &tau_ln).amax() / tau_ln.amax().max(1.0);
                            assert!(
                                e < 1e-8,
                                "{what}: no active limit, τ off least-norm by {e:e}"
                            );
                        } else {
                            assert!(out.tau.norm() >= tau_ln.norm() * (1.0 - 1e-12), "{what}");
                        }
                        // The same state again: warm-started at the optimum, no search.
                        let again = ctrl.step(0.0, &q, &v, &[]).unwrap();
                        let e = (&again.tau - &out.tau).amax() / out.tau.amax().max(1.0);
                        assert!(e < 1e-10, "{what}: warm start moved τ by {e:e}");
                        let qp = again.certificate.qp;
                        assert_eq!(qp.iterations, qp.active, "{what}: warm start searched");
                    }
                    QpOutcome::Infeasible => {
                        entry[2] += 1;
                        assert!(cert.qp.violation > 0.0, "{what}");
                    }
                    other => panic!("{what}: QP {other:?}"),
                }
            }
        }
    }
    eprintln!("per stack [optimal, optimal with active limits, infeasible]: {counts:?}");
    eprintln!("worst |f_f − f_f*| = {:e} N", worst.0);
    // Not vacuous: the limits bind at optimal steps of most stacks (these random states, with
    // tilted bases and random velocities, make many QPs infeasible: those are checked too).
    let active: usize = counts.values().map(|c| c[1]).sum();
    assert!(active >= 15, "{counts:?}");
    assert!(
        counts.values().filter(|c| c[1] > 0).count() >= 4,
        "{counts:?}"
    );
    let infeasible: usize = counts.values().map(|c| c[2]).sum();
    assert!(infeasible >= 50, "{counts:?}");
}

#[test]
fn an_infeasible_qp_takes_the_least_violating_forces_and_says_so() {
    // The hand must push 400 N into the wall with 20 N... a minimum normal force no internal
    // force can reach: the hand supporting, its minimum far above what the feet can oppose
    // with μ = 0.05.
    let model = models::coman23();
    let mut q = model.neutral();
    q[2] = 0.6;
    let v = DVector::zeros(model.nv);
    let stack = StackConfig {
        contacts: vec![
            foot("l_foot", "l_sole", limits(0.05, 10.0, Some(SOLE)), &[]),
            foot("r_foot", "r_sole", limits(0.05, 10.0, Some(SOLE)), &[]),
            hand(limits(0.8, 400.0, None), &[]),
        ],
        tasks: vec![TaskConfig::posture("posture", 10.0)],
        settings: ControllerSettings {
            clip_to_effort_limits: false,
            ..ControllerSettings::default()
        },
    };
    let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
    let out = ctrl.step(0.0, &q, &v, &[]).unwrap().clone();
    let cert = &out.certificate;
    assert_eq!(cert.qp.outcome, QpOutcome::Infeasible);
    assert!(cert.qp.violation > 1.0, "{cert:?}");
    // The least-violating choice still pushes the hand harder than the least-norm one.
    let hand_normal = |o: &pfc_service::ControlOutput| {
        o.rows
            .iter()
            .find(|r| r.contact == 2 && r.row == 0)
            .unwrap()
            .force
    };
    let mut off = stack.clone();
    off.settings.internal_forces.constrained = false;
    let mut c_off = Controller::new(model, &off, &q, &v, 0.0).unwrap();
    let ln = c_off.step(0.0, &q, &v, &[]).unwrap().clone();
    assert_eq!(ln.certificate.qp.outcome, QpOutcome::Off);
    assert!(hand_normal(&out) > hand_normal(&ln) + 1.0);
}
