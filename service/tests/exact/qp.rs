//! The constrained choice of the internal forces (`settings.internal_forces.constrained`, on by
//! default: the QP of `law/internal_forces.rs`) against the exact rigid-contact dynamics, for
//! random states and stacks of `coman23` whose contacts have limits (friction pyramids,
//! minimum normal forces, rectangular and polygonal soles, a tilted hand normal, torque bounds):
//! - under the controller's τ the rigid-contact dynamics still give `f_f = f_f*`, `q̈ = q̈₁` and
//!   the predicted `f_s` ([`Worst::check`]), whatever internal forces the QP chose;
//! - the certificate's residuals are round-off and its margins are the ones recomputed here
//!   from the rigid-contact forces and the contact configurations (normal force, exact friction
//!   cone, distance of the CoP from the sole's edges);
//! - when the QP is optimal every limit the supporting rows can change holds on those forces
//!   (a limit on force-controlled rows alone is left out of the QP: `support.rs`), and
//!   `|τ| ≤ max_torque`; with no active limit τ is the literal eq. (2) and the least-norm τ
//!   (`constrained = false`), with active limits its norm is not below the least-norm one; the
//!   same state again is solved from the warm start with no search, to the same τ bit for bit;
//! - an infeasible QP is flagged with its largest violation, f_f and q̈ stay exact; a τ clipped
//!   to `max_torque` (the QP could not keep the bounds) has its `‖f_f − f_f*‖` predicted by the
//!   certificate.

use std::collections::BTreeMap;

use nalgebra::{DVector, Matrix3, Vector3};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::QpOutcome;
use pfc_service::{ControlOutput, Controller};
use pfc_tests::fixtures::{com_and_posture, surface, wall_hand};
use pfc_tests::rng::SplitMix64 as Rng;

use crate::rigid::{
    constraint_rows, kinematics, point_of, random_state, rel, rigid, rigid_with, targets, Rigid,
    Worst,
};
use crate::stacks::{offset_tilted_foot, offset_tilted_hand, settings, surface_f};

fn limits(mu: f64, min_normal: f64, sole: Option<Sole>) -> ContactLimits {
    ContactLimits {
        friction: mu,
        friction_faces: 4,
        min_normal_force: min_normal,
        sole,
    }
}

fn rectangle(x: [f64; 2], y: [f64; 2]) -> Option<Sole> {
    Some(Sole::Rectangle(SoleRectangle { x, y }))
}

/// A contact with limits.
fn limited(c: ContactConfig, limits: ContactLimits) -> ContactConfig {
    ContactConfig { limits, ..c }
}

/// The settings of `stacks.rs` with the internal forces chosen by the QP within the limits and
/// the torque bounds (the defaults, whatever the other checks use).
fn qp_settings() -> ControllerSettings {
    ControllerSettings {
        internal_forces: InternalForces::default(),
        ..settings()
    }
}

/// The stacks of the QP check, by name: tasks as in `stacks.rs`, no clipping to the effort
/// limits.
fn stacks() -> Vec<(&'static str, StackConfig)> {
    let s = |contacts: Vec<ContactConfig>, settings: ControllerSettings| StackConfig {
        contacts,
        tasks: com_and_posture(Some([0.05, -0.02, 0.0])),
        settings,
    };
    let bounded = ControllerSettings {
        max_torque: Some(TorqueLimit::All(25.0)),
        ..qp_settings()
    };
    let sole = limits(0.8, 10.0, rectangle([-0.07, 0.13], [-0.05, 0.05]));
    let tight = limits(0.3, 60.0, rectangle([-0.02, 0.05], [-0.02, 0.02]));
    // A hexagon (clockwise) about the contact point, 6 friction faces.
    let hexagon = ContactLimits {
        friction_faces: 6,
        ..limits(
            0.6,
            15.0,
            Some(Sole::Polygon(SolePolygon {
                polygon: vec![
                    [0.10, 0.0],
                    [0.05, -0.04],
                    [-0.04, -0.04],
                    [-0.06, 0.0],
                    [-0.04, 0.04],
                    [0.05, 0.04],
                ],
            })),
        )
    };
    let l = |lim: &ContactLimits| limited(surface("l_foot", "l_sole"), lim.clone());
    let r = |lim: &ContactLimits| limited(surface("r_foot", "r_sole"), lim.clone());
    let hand =
        |mu: f64, min: f64, rows: &[(usize, f64)]| limited(wall_hand(rows), limits(mu, min, None));
    let generous = limits(2.0, 0.0, rectangle([-0.3, 0.3], [-0.3, 0.3]));
    vec![
        (
            "two feet with generous soles and friction",
            s(vec![l(&generous), r(&generous)], qp_settings()),
        ),
        (
            "two feet with soles + hand, 1 force row",
            s(
                vec![l(&sole), r(&sole), hand(0.8, 0.0, &[(0, 20.0)])],
                qp_settings(),
            ),
        ),
        (
            "tight limits + hand, 1 force row",
            s(
                vec![l(&tight), r(&tight), hand(0.3, 0.0, &[(0, 20.0)])],
                qp_settings(),
            ),
        ),
        (
            "two feet with soles + hand supporting, 5 N minimum",
            s(vec![l(&sole), r(&sole), hand(0.8, 5.0, &[])], qp_settings()),
        ),
        (
            "right foot 3 force rows, its moments supporting in the sole",
            s(
                vec![
                    l(&sole),
                    limited(
                        surface_f("r_foot", "r_sole", &[(0, 3.0), (1, -2.0), (2, 80.0)]),
                        sole.clone(),
                    ),
                ],
                qp_settings(),
            ),
        ),
        (
            "two feet with soles + hand, 1 force row, torques within 25 N·m",
            s(
                vec![l(&sole), r(&sole), hand(0.8, 0.0, &[(0, 20.0)])],
                bounded,
            ),
        ),
        (
            "offset rotated foot and right foot with hexagonal soles + offset tilted hand",
            s(
                vec![
                    limited(offset_tilted_foot(&[]), hexagon.clone()),
                    r(&hexagon),
                    limited(offset_tilted_hand(&[]), limits(0.5, 5.0, None)),
                ],
                qp_settings(),
            ),
        ),
    ]
}

/// One supporting contact's margins recomputed from the rigid-contact forces of its rows.
#[derive(Debug)]
struct Recomputed {
    /// Index in `Controller::contacts`.
    contact: usize,
    /// The contact's configuration.
    cfg: ContactConfig,
    /// `n·f`, N.
    normal: f64,
    /// `μ n·f − ‖f − n (n·f)‖`, N.
    friction: f64,
    /// Distance of the CoP inside the sole (negative outside), m.
    cop: Option<f64>,
    /// Whether the supporting rows can change `n·f` (a supporting force row not orthogonal to
    /// `n`), and `f` (a supporting force row): else the limit is the fixed rows' alone, which
    /// the QP leaves out (`support.rs`) and this test does not expect to hold.
    normal_free: bool,
    force_free: bool,
}

/// The signed distance of `p` from the edges of a sole (positive inside), for a rectangle by
/// its bounds, for a polygon by its edges (either orientation).
fn inside(sole: &Sole, p: [f64; 2]) -> f64 {
    match sole {
        Sole::Rectangle(r) => (p[0] - r.x[0])
            .min(r.x[1] - p[0])
            .min(p[1] - r.y[0])
            .min(r.y[1] - p[1]),
        Sole::Polygon(poly) => {
            let v = &poly.polygon;
            let k = v.len();
            let area2: f64 = (0..k)
                .map(|i| v[i][0] * v[(i + 1) % k][1] - v[(i + 1) % k][0] * v[i][1])
                .sum();
            (0..k)
                .map(|i| {
                    let (a, b) = (v[i], v[(i + 1) % k]);
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let cross = ex * (p[1] - a[1]) - ey * (p[0] - a[0]);
                    area2.signum() * cross / ex.hypot(ey)
                })
                .fold(f64::INFINITY, f64::min)
        }
    }
}

/// Every contact with a supporting row: its margins from the row forces `f` (world wrench
/// `Σ f_r d_r` from the reported directions, moment about the contact point), the contact frame
/// from the dynamics library and the normal from its configuration.
fn recomputed_margins(
    model: &Model,
    ctrl: &Controller,
    configs: &[ContactConfig],
    q: &DVector<f64>,
    f: &DVector<f64>,
) -> Vec<Recomputed> {
    let mut data = kinematics(model, q, &DVector::zeros(model.nv));
    let rows = &ctrl.output().rows;
    let mut out = Vec::new();
    for (ci, contact) in ctrl.contacts().iter().enumerate() {
        let cfg = configs
            .iter()
            .rev()
            .find(|c| c.name == contact.name)
            .unwrap_or_else(|| panic!("no configuration of contact '{}'", contact.name))
            .clone();
        let (frame, _) = point_of(model, &cfg.frame);
        let rot: Matrix3<f64> = update_frame_placement(model, &mut data, frame).rotation;
        let n = cfg.normal.map_or_else(
            || rot.column(2).into_owned(),
            |n| Vector3::from(n).normalize(),
        );
        let (mut fw, mut mw) = (Vector3::zeros(), Vector3::zeros());
        let (mut supporting, mut normal_free, mut force_free) = (false, false, false);
        for (r, info) in rows.iter().enumerate().filter(|(_, i)| i.contact == ci) {
            supporting |= info.supporting;
            let d = Vector3::from(info.direction);
            if info.row < 3 {
                fw += d * f[r];
                force_free |= info.supporting;
                normal_free |= info.supporting && n.dot(&d).abs() > 1e-9;
            } else {
                mw += d * f[r];
            }
        }
        if !supporting {
            continue;
        }
        let f_n = n.dot(&fw);
        let f_t = (fw - n * f_n).norm();
        let cop = cfg.limits.sole.as_ref().and_then(|sole| {
            let fz = rot.column(2).dot(&fw);
            (fz > 0.0).then(|| {
                let p = [-rot.column(1).dot(&mw) / fz, rot.column(0).dot(&mw) / fz];
                inside(sole, p)
            })
        });
        out.push(Recomputed {
            contact: ci,
            normal: f_n,
            friction: cfg.limits.friction * f_n - f_t,
            cop,
            cfg,
            normal_free,
            force_free,
        });
    }
    out
}

/// The worst errors and slacks of the checks beyond [`Worst`]'s, for the test to print.
#[derive(Debug, Default)]
struct Achieved {
    /// Certificate margins against the recomputed ones: normal and friction (relative to the
    /// scale), CoP (m).
    margins: f64,
    cop: f64,
    /// The certificate's residuals (relative).
    residuals: f64,
    /// The worst violation of a limit by the rigid-contact forces at an optimal step (N, m).
    limits: f64,
    /// τ against the least-norm τ with no active limit (relative).
    least_norm: f64,
    /// The QP's reported violation at an optimal step (relative to the scale).
    violation: f64,
    /// The certificate's predicted ‖f_f − f_f*‖ of a clipped τ against the rigid-contact one.
    predicted: f64,
}

/// The step of a fresh controller on `stack` at `(q, v)`.
fn first_step(
    model: &Model,
    stack: &StackConfig,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Controller {
    let mut ctrl = Controller::new(model.clone(), stack, q, v, 0.0).unwrap();
    ctrl.step(0.0, q, v, &[]).unwrap();
    ctrl
}

/// The norm of `f_f − f_f*` over the force-controlled rows.
fn force_error(rigid: &Rigid, out: &ControlOutput) -> f64 {
    let f: Vec<f64> = (out.rows.iter().enumerate())
        .filter(|(_, i)| !i.supporting)
        .map(|(r, _)| rigid.f[r])
        .collect();
    (DVector::from_vec(f) - DVector::from_column_slice(&out.f_f_star)).norm()
}

#[test]
fn the_qp_keeps_the_limits_and_eq_2_stays_exact() {
    let model = models::coman23();
    let mut rng = Rng(21);
    let mut counts = BTreeMap::<String, [usize; 3]>::new();
    let mut worst = Worst::default();
    let mut got = Achieved::default();
    let mut unconstrained_steps = 0;
    for (name, stack) in stacks() {
        for damping in [0.0, 50.0] {
            let mut stack = stack.clone();
            stack.settings.constraint_damping = damping;
            let mut off = stack.clone();
            off.settings.internal_forces.constrained = false;
            for trial in 0..12 {
                let what = format!("{name}, K_d {damping}, trial {trial}");
                let (q, v) = random_state(&model, &mut rng);
                let mut ctrl = first_step(&model, &stack, &q, &v);
                let out = ctrl.output().clone();
                let cert = &out.certificate;
                let (j_c, drift) = constraint_rows(&model, &ctrl, &stack.contacts, &q, &v);
                let rig = rigid_with(&model, j_c, &drift, &q, &v, &out.tau, damping);
                if out.clipped > 0 {
                    // Only where the QP could not keep the torque bounds: the clipping breaks
                    // eq. (2), and the certificate predicts by how much.
                    assert_eq!(cert.qp.outcome, QpOutcome::Infeasible, "{what}");
                    let err = force_error(&rig, &out);
                    let predicted = cert.force_error.expect("evaluated when clipped");
                    let e = (predicted - err).abs() / (1.0 + err);
                    assert!(
                        e <= 1e-9,
                        "{what}: predicted ‖f_f − f_f*‖ {predicted} vs {err}"
                    );
                    got.predicted = got.predicted.max(e);
                    assert!(cert.dynamics_residual > 1e-6, "{what}");
                    counts.entry(format!("{name} (clipped)")).or_default()[2] += 1;
                    continue;
                }
                // Eq. (2) exact, whatever y the QP chose; with no active limit, τ is the
                // literal one.
                let optimal = cert.qp.outcome == QpOutcome::Optimal;
                let unconstrained = optimal && cert.qp.active == 0;
                unconstrained_steps += usize::from(unconstrained);
                worst.check(
                    &what,
                    &rig,
                    &out,
                    Some(&targets(&stack.contacts)),
                    unconstrained,
                );
                // The certificate: residuals at round-off, no force error, every margin the
                // recomputed one.
                let scale = 1.0 + out.tau.amax() + rig.f.amax();
                let r_d = cert.dynamics_residual / scale;
                let r_c = cert.constraint_residual / (1.0 + drift.amax());
                assert!(r_d < 1e-9, "{what}: {cert:?}");
                assert!(r_c < 1e-9, "{what}: {cert:?}");
                got.residuals = got.residuals.max(r_d).max(r_c);
                assert_eq!(cert.force_error, Some(0.0), "{what}");
                assert_eq!(cert.base_rank, 6, "{what}");
                let mine = recomputed_margins(&model, &ctrl, &stack.contacts, &q, &rig.f);
                assert_eq!(mine.len(), cert.contacts.len(), "{what}");
                for (m, c) in mine.iter().zip(&cert.contacts) {
                    assert_eq!(m.contact, c.contact, "{what}");
                    let e_n = (m.normal - c.margins.normal).abs() / scale;
                    let e_f = (m.friction - c.margins.friction).abs() / scale;
                    assert!(e_n < 1e-9, "{what}: normal {} vs {:?}", m.normal, c.margins);
                    assert!(
                        e_f < 1e-9,
                        "{what}: friction {} vs {:?}",
                        m.friction,
                        c.margins
                    );
                    got.margins = got.margins.max(e_n).max(e_f);
                    match (m.cop, c.margins.cop) {
                        (Some(a), Some(b)) => {
                            let e = (a - b).abs() / (1.0 + a.abs());
                            assert!(e < 1e-9, "{what}: CoP margin {a} vs {b}");
                            got.cop = got.cop.max(e);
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
                        assert!(cert.qp.violation < 1e-9 * scale, "{what}: {cert:?}");
                        got.violation = got.violation.max(cert.qp.violation / scale);
                        // Every limit the supporting rows can change holds on the
                        // rigid-contact forces (a CoP row always has a supporting term).
                        let tol = 1e-9 * scale;
                        for m in &mine {
                            let only_if = |free: bool, x: f64| if free { x } else { 0.0 };
                            let lim = &m.cfg.limits;
                            let below = only_if(m.normal_free, lim.min_normal_force - m.normal);
                            assert!(below <= tol, "{what}: f_n {} under the minimum", m.normal);
                            let outside = only_if(m.force_free, -m.friction);
                            assert!(
                                outside <= tol,
                                "{what}: outside the friction cone by {outside}"
                            );
                            let out_of_sole = m.cop.map_or(0.0, |c| -c);
                            assert!(
                                out_of_sole <= 1e-9,
                                "{what}: CoP outside the sole by {out_of_sole} m"
                            );
                            got.limits = got.limits.max(below).max(outside).max(out_of_sole);
                        }
                        if let Some(TorqueLimit::All(m)) = stack.settings.max_torque {
                            assert!(out.tau.amax() <= m * (1.0 + 1e-9), "{what}");
                        }
                        // Against the least-norm τ.
                        let tau_ln = first_step(&model, &off, &q, &v).output().tau.clone();
                        if unconstrained {
                            let e = rel(&out.tau, &tau_ln);
                            assert!(
                                e < 1e-9,
                                "{what}: no active limit, τ off least-norm by {e:e}"
                            );
                            got.least_norm = got.least_norm.max(e);
                        } else {
                            assert!(out.tau.norm() >= tau_ln.norm() * (1.0 - 1e-12), "{what}");
                        }
                        // The same state again: warm-started at the optimum, no search, and the
                        // same τ bit for bit (the answer is the problem's, not the path's:
                        // `law/internal_forces.rs`).
                        let again = ctrl.step(0.0, &q, &v, &[]).unwrap();
                        assert_eq!(again.tau, out.tau, "{what}: the warm start moved τ");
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
    worst.print("the QP's stacks");
    eprintln!(
        "per stack [optimal, optimal with active limits, infeasible]: {counts:?}; \
         {unconstrained_steps} optimal with no active limit"
    );
    eprintln!("worst: {got:?}");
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
    // And at least one optimum with no active limit (checked against eq. (2) and least norm).
    assert!(unconstrained_steps >= 1, "{counts:?}");
}

/// A hand supporting with a 400 N minimum normal force the feet cannot oppose with μ = 0.05:
/// no internal force meets every limit. The QP says so, with a violation above 1 N, eq. (2)
/// stays exact, and the least-violating choice pushes the hand harder than the least-norm one.
#[test]
fn an_infeasible_qp_takes_the_least_violating_forces_and_says_so() {
    let model = models::coman23();
    let mut q = model.neutral();
    q[2] = 0.6;
    let v = DVector::zeros(model.nv);
    let feet = limits(0.05, 10.0, rectangle([-0.07, 0.13], [-0.05, 0.05]));
    let stack = StackConfig {
        contacts: vec![
            limited(surface("l_foot", "l_sole"), feet.clone()),
            limited(surface("r_foot", "r_sole"), feet),
            limited(wall_hand(&[]), limits(0.8, 400.0, None)),
        ],
        tasks: vec![TaskConfig::posture("posture", 10.0)],
        settings: qp_settings(),
    };
    let ctrl = first_step(&model, &stack, &q, &v);
    let out = ctrl.output().clone();
    let cert = &out.certificate;
    assert_eq!(cert.qp.outcome, QpOutcome::Infeasible);
    assert!(cert.qp.violation > 1.0, "{cert:?}");
    let mut worst = Worst::default();
    worst.check(
        "infeasible",
        &rigid(&model, &ctrl, &stack.contacts, &q, &v),
        &out,
        Some(&[]),
        false,
    );
    worst.print("an infeasible QP");
    let hand_normal = |o: &ControlOutput| {
        o.rows
            .iter()
            .find(|r| r.contact == 2 && r.row == 0)
            .unwrap()
            .force
    };
    let mut off = stack.clone();
    off.settings.internal_forces.constrained = false;
    let ln = first_step(&model, &off, &q, &v).output().clone();
    assert_eq!(ln.certificate.qp.outcome, QpOutcome::Off);
    assert!(hand_normal(&out) > hand_normal(&ln) + 1.0);
}
