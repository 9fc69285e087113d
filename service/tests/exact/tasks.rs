//! Each task level under the rigid-contact accelerations: with `q̈` from the KKT solve under
//! the controller's τ, every feasible level `i` (its rank, `task_ranks[i]`, equal to its rows,
//! and every level above it feasible) has `J_i q̈ = ẍ*_i − J̇_i q̇`, with `J_i`, `J̇_i q̇` from
//! `pfc_dynamics` and `ẍ*_i = ẍ_ref + Kd (ẋ_ref − ẋ) + Kp (x_ref − x)` from the documented law
//! and ramps. The last, infeasible level (the posture) is met in the least-squares sense in
//! what the levels above leave free: `N Jᵢᵀ (Jᵢ q̈ − ẍ*ᵢ + J̇ᵢq̇) = 0`, `N` the projector onto
//! `null([J_c; J_1; …; J_{i−1}])`.

use nalgebra::{DMatrix, DVector, UnitQuaternion};
use pfc_dynamics::spatial::rpy_to_matrix;
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::Controller;
use pfc_tests::fixtures::surface;
use pfc_tests::rng::SplitMix64 as Rng;

use crate::rigid::{kinematics, min_jerk, pinv, point_of, point_rows, random_state, rigid, TOL};
use crate::stacks::{offset_tilted_foot, settings};

const HAND: [f64; 3] = [0.03, -0.02, 0.05];
const RPY: [f64; 3] = [0.1, -0.2, 0.3];

fn stack(damping: f64) -> StackConfig {
    StackConfig {
        contacts: vec![
            offset_tilted_foot(&[(2, 90.0)]),
            surface("r_foot", "r_sole"),
        ],
        tasks: vec![
            TaskConfig {
                name: "com".into(),
                kind: TaskKind::Com {
                    axes: Axes::XY,
                    target: Some([0.03, 0.01, 0.0]),
                },
                kp: 100.0,
                kd: None,
            },
            TaskConfig {
                name: "hand".into(),
                kind: TaskKind::Frame {
                    frame: FrameRef::Offset {
                        link: "r_hand".into(),
                        offset: HAND,
                    },
                    rows: "xyz rx ry rz".into(),
                    position: Some([0.3, -0.3, 0.9]),
                    rpy: Some(RPY),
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
        settings: ControllerSettings {
            constraint_damping: damping,
            ..settings()
        },
    }
}

/// One level's `(J_i, ẍ*_i − J̇_i q̇)`.
type Level = (DMatrix<f64>, DVector<f64>);

/// The references at `t`: COM (x, ẋ, ẍ per axis), hand position likewise, hand `Kp`, `Kd`;
/// the posture's target (the joints at construction).
struct Refs {
    posture: DVector<f64>,
    com: [[f64; 3]; 2],
    hand: [[f64; 3]; 3],
    kp_hand: f64,
    kd_hand: f64,
}

/// The levels' `(J_i, ẍ*_i − J̇_i q̇)` at `(q, v)`, rebuilt in the test; with the COM's and the
/// hand's position errors.
fn levels(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    refs: &Refs,
) -> (Vec<Level>, [f64; 2]) {
    let nv = model.nv;
    let mut data = Data::new(model);
    // COM: J_com from the joint Jacobians, J̇_com q̇ as the COM acceleration at q̈ = 0.
    let j_com = jacobian_center_of_mass(model, &mut data, q)
        .rows(0, 2)
        .clone_owned();
    center_of_mass(model, &mut data, q, v, &DVector::zeros(nv));
    let (kp, kd) = (100.0, 20.0);
    let mut e_com = 0.0;
    let rhs_com = DVector::from_fn(2, |k, _| {
        let [x, dx, ddx] = refs.com[k];
        e_com += (x - data.com[k]).powi(2);
        ddx + kd * (dx - data.vcom[k]) + kp * (x - data.com[k]) - data.acom[k]
    });
    // Hand: the offset point of r_hand, position and orientation rows (world axes).
    let (frame, offset) = point_of(
        model,
        &FrameRef::Offset {
            link: "r_hand".into(),
            offset: HAND,
        },
    );
    let mut data = kinematics(model, q, v);
    let o = update_frame_placement(model, &mut data, frame);
    let (p, rot) = (o.act_point(&offset), o.rotation);
    let (j_hand, drift) = point_rows(model, &mut data, frame, &offset);
    let vel = &j_hand * v;
    let e_rot = UnitQuaternion::from_matrix(&(rpy_to_matrix(RPY) * rot.transpose())).scaled_axis();
    let (kp, kd) = (refs.kp_hand, refs.kd_hand);
    let mut e_hand = 0.0;
    let rhs_hand = DVector::from_fn(6, |k, _| {
        if k < 3 {
            let [x, dx, ddx] = refs.hand[k];
            e_hand += (x - p[k]).powi(2);
            ddx + kd * (dx - vel[k]) + kp * (x - p[k]) - drift[k]
        } else {
            kd * (0.0 - vel[k]) + kp * e_rot[k - 3] - drift[k]
        }
    });
    // Posture of the joints: J = [0 I], J̇ = 0, the target held since construction.
    let n = nv - 6;
    let mut j_post = DMatrix::zeros(n, nv);
    j_post.view_mut((0, 6), (n, n)).fill_with_identity();
    let (kp, kd) = (10.0, 2.0 * 10f64.sqrt());
    let rhs_post = DVector::from_fn(n, |k, _| kp * (refs.posture[k] - q[7 + k]) - kd * v[6 + k]);
    (
        vec![(j_com, rhs_com), (j_hand, rhs_hand), (j_post, rhs_post)],
        [e_com.sqrt(), e_hand.sqrt()],
    )
}

/// The checks at the controller's last step; returns the worst feasible-level residual and
/// the worst least-squares gradient of the infeasible one.
fn check_levels(
    model: &Model,
    ctrl: &Controller,
    configs: &[ContactConfig],
    q: &DVector<f64>,
    v: &DVector<f64>,
    refs: &Refs,
    what: &str,
) -> (f64, f64) {
    let out = ctrl.output();
    let rigid = rigid(model, ctrl, configs, q, v);
    let (levels, errors) = levels(model, q, v, refs);
    assert_eq!(out.task_ranks, [2, 6, 29 - 12 - 2 - 6], "{what}: ranks");
    for (k, e) in errors.iter().enumerate() {
        let d = (out.task_errors[k] - e).abs();
        assert!(
            d < 1e-12,
            "{what}: task {k} error {} ≠ {e}",
            out.task_errors[k]
        );
    }
    let (mut worst_met, mut worst_ls) = (0.0f64, 0.0f64);
    let mut above = rigid.j_c.clone();
    for (i, (j, rhs)) in levels.iter().enumerate() {
        let residual = j * &rigid.qdd - rhs;
        let scale = rhs.amax().max(1.0);
        if out.task_ranks[i] == j.nrows() {
            let e = residual.amax() / scale;
            assert!(e < TOL, "{what}: level {i}: J q̈ ≠ ẍ* − J̇q̇ ({e:e})");
            worst_met = worst_met.max(e);
        } else {
            let n_p = DMatrix::identity(model.nv, model.nv) - pinv(&above) * &above;
            let e = (n_p * j.transpose() * &residual).amax() / scale;
            assert!(
                e < TOL,
                "{what}: level {i} not least-squares in the free space ({e:e})"
            );
            // And it is not met: the test above is the real one for this level.
            assert!(
                residual.amax() / scale > 1e-3,
                "{what}: level {i} unexpectedly met"
            );
            worst_ls = worst_ls.max(e);
        }
        above = DMatrix::from_rows(
            &above
                .row_iter()
                .chain(j.row_iter())
                .map(|r| r.clone_owned())
                .collect::<Vec<_>>(),
        );
    }
    (worst_met, worst_ls)
}

#[test]
fn every_feasible_task_level_is_met_under_the_rigid_contact_accelerations() {
    let model = models::coman23();
    let mut rng = Rng(12);
    let (mut met, mut ls) = (0.0f64, 0.0f64);
    for damping in [0.0, 50.0] {
        let stack = stack(damping);
        for sample in 0..5 {
            let (q0, v0) = random_state(&model, &mut rng);
            let mut ctrl = Controller::new(model.clone(), &stack, &q0, &v0, 0.0).unwrap();
            let q_posture = q0.rows(7, model.nv - 6).clone_owned();
            let com0 = [0.03, 0.01];
            let hand0 = [0.3, -0.3, 0.9];
            let (kd50, kd80) = (2.0 * 50f64.sqrt(), 2.0 * 80f64.sqrt());
            let hold = |x: f64| [x, 0.0, 0.0];
            let refs = Refs {
                posture: q_posture.clone(),
                com: com0.map(hold),
                hand: hand0.map(hold),
                kp_hand: 50.0,
                kd_hand: kd50,
            };
            let (q, v) = random_state(&model, &mut rng);
            ctrl.step(0.0, &q, &v, &[]).unwrap();
            let what = format!("K_d {damping}, sample {sample}, held targets");
            let (a, b) = check_levels(&model, &ctrl, &stack.contacts, &q, &v, &refs, &what);
            (met, ls) = (met.max(a), ls.max(b));
            // Ramps of the COM target, the hand's position and its gains, checked midway.
            let (com1, hand1) = ([0.06, -0.01], [0.35, -0.25, 0.95]);
            let changes = [
                ConfigChange::SetCom {
                    task: None,
                    target: [com1[0], com1[1], 0.0],
                    duration: 1.0,
                },
                ConfigChange::SetFrame {
                    task: "hand".into(),
                    position: hand1,
                    rpy: None,
                    duration: 1.0,
                },
                ConfigChange::SetGains {
                    task: "hand".into(),
                    kp: 80.0,
                    kd: None,
                    duration: 1.0,
                },
            ];
            for c in &changes {
                ctrl.apply(c, 0.0).unwrap();
            }
            for t in [0.37, 0.81] {
                let (q, v) = random_state(&model, &mut rng);
                ctrl.step(t, &q, &v, &[]).unwrap();
                let refs = Refs {
                    posture: q_posture.clone(),
                    com: [0, 1].map(|k| min_jerk(com0[k], com1[k], 0.0, 1.0, t)),
                    hand: [0, 1, 2].map(|k| min_jerk(hand0[k], hand1[k], 0.0, 1.0, t)),
                    kp_hand: min_jerk(50.0, 80.0, 0.0, 1.0, t)[0],
                    kd_hand: min_jerk(kd50, kd80, 0.0, 1.0, t)[0],
                };
                let what = format!("K_d {damping}, sample {sample}, ramps at t = {t}");
                let (a, b) = check_levels(&model, &ctrl, &stack.contacts, &q, &v, &refs, &what);
                (met, ls) = (met.max(a), ls.max(b));
            }
        }
    }

    eprintln!(
        "task levels: worst |J q̈ − ẍ* + J̇q̇| of the feasible levels = {met:e} (relative), \
         least-squares gradient of the posture = {ls:e}"
    );
}
