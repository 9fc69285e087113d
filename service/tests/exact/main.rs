//! The controller against the exact rigid-contact dynamics: for random states and stacks of
//! `coman23`, solving `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]` with the
//! controller's τ gives back `f_f = f_f*` and `q̈ = q̈₁`; τ equals the literal
//! `(N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)` of eq. (2).
//!
//! `J_c` and `J̇_c q̇` are rebuilt from the contacts' configurations ([`rigid`]): the point
//! (a frame, or a frame plus an offset) and the row directions (world axes, tilted or not).
//! Covered: 14 stacks (offset points and tilted rows among them), the Righetti baseline,
//! states in the middle of make, break and `set_force` ramps and of handovers ([`ramps`]),
//! each feasible task level met under the rigid-contact accelerations ([`tasks`]), the force
//! feedback's corrections ([`feedback`]), and the internal forces chosen by the QP within the
//! contacts' limits and the torque bounds, with the certificate's margins recomputed and the
//! infeasible QPs flagged ([`qp`]).

mod feedback;
mod qp;
mod ramps;
mod refusals;
mod rigid;
mod stacks;
mod tasks;

use nalgebra::{DVector, UnitQuaternion};
use pfc_dynamics::*;
use pfc_proto::config::*;
use pfc_service::Controller;
use pfc_tests::rng::SplitMix64 as Rng;

use rigid::{kinematics, point_of, point_rows, random_state, rigid, targets, Worst};

#[test]
fn torques_give_the_force_targets_and_the_accelerations_under_rigid_contacts() {
    let model = models::coman23();
    let mut rng = Rng(11);
    let mut worst = Worst::default();
    for (name, stack) in stacks::stacks() {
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
                let rigid = rigid(&model, &ctrl, &stack.contacts, &q, &v);
                worst.check(name, &rigid, &out, Some(&targets(&stack.contacts)), true);
            }
        }
    }
    worst.print("14 stacks");
}

/// The Righetti baseline (`settings.mode = "righetti"`) promises every row supporting and no
/// force control (docs/controller.md): τ is eq. (2) with `J_s = J_c`, `J_f` empty. Asserted:
/// every row reported supporting, no `f_f*`, `q̈ = q̈₁` and the predicted supporting forces
/// under rigid contacts, τ the literal eq. (2) with every row in `J_s` — for stacks whose
/// configurations do ask force rows (they are ignored). Nothing is asserted about the forces'
/// values: the baseline promises none.
#[test]
fn the_righetti_baseline_supports_every_row_exactly() {
    let model = models::coman23();
    let mut rng = Rng(13);
    let mut worst = Worst::default();
    for (name, stack) in stacks::stacks() {
        if stack.contacts.iter().all(|c| c.force_control.is_empty()) {
            continue;
        }
        for damping in [0.0, 50.0] {
            let mut stack = stack.clone();
            stack.settings.mode = ControlMode::Righetti;
            stack.settings.constraint_damping = damping;
            for _ in 0..5 {
                let (q, v) = random_state(&model, &mut rng);
                let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                let out = ctrl.step(0.0, &q, &v, &[]).unwrap().clone();
                assert!(out.rows.iter().all(|r| r.supporting), "{name}: a force row");
                assert!(out.f_f_star.is_empty(), "{name}: f_f* in the baseline");
                assert!(out.rows.iter().all(|r| !r.held));
                let rigid = rigid(&model, &ctrl, &stack.contacts, &q, &v);
                worst.check(name, &rigid, &out, Some(&[]), true);
            }
        }
    }
    worst.print("Righetti");
}

/// [`point_rows`] against finite differences: `J q̇` is the point's velocity and the frame's
/// angular velocity, `J̇ q̇` the derivative of `J q̇` along `q(t) = q ⊕ t q̇` (central
/// differences, step 1e-6; asserted to 1e-6 relative).
#[test]
fn the_point_rows_of_the_test_are_the_derivatives_of_the_point() {
    let model = models::coman23();
    let mut rng = Rng(14);
    let eps = 1e-6;
    let mut worst = (0.0f64, 0.0f64);
    let points = [
        FrameRef::Named("l_sole".into()),
        FrameRef::Named("r_sole_front_left".into()),
        FrameRef::Offset {
            link: "r_hand".into(),
            offset: [0.03, -0.02, 0.05],
        },
        FrameRef::Offset {
            link: "l_sole".into(),
            offset: [0.04, 0.015, 0.0],
        },
    ];
    for _ in 0..5 {
        let (q, v) = random_state(&model, &mut rng);
        let shifted = |s: f64| {
            let mut out = q.clone();
            integrate(&model, &q, &(&v * s), &mut out);
            out
        };
        let (q_p, q_m) = (shifted(eps), shifted(-eps));
        for point in &points {
            let (frame, offset) = point_of(&model, point);
            let pose = |q: &DVector<f64>| {
                let mut data = kinematics(&model, q, &v);
                let o = update_frame_placement(&model, &mut data, frame);
                (o.act_point(&offset), o.rotation)
            };
            let jv = |q: &DVector<f64>| {
                let mut data = kinematics(&model, q, &v);
                point_rows(&model, &mut data, frame, &offset).0 * &v
            };
            let mut data = kinematics(&model, &q, &v);
            let (jac, drift) = point_rows(&model, &mut data, frame, &offset);
            let vel = &jac * &v;
            let ((p_p, r_p), (p_m, r_m)) = (pose(&q_p), pose(&q_m));
            let lin = (p_p - p_m) / (2.0 * eps);
            let ang =
                UnitQuaternion::from_matrix(&(r_p * r_m.transpose())).scaled_axis() / (2.0 * eps);
            let fd = DVector::from_iterator(6, lin.iter().chain(ang.iter()).copied());
            let e_v = rigid::rel(&vel, &fd);
            let dd = (jv(&q_p) - jv(&q_m)) / (2.0 * eps);
            let e_a = rigid::rel(&DVector::from_column_slice(&drift), &dd);
            assert!(e_v < 1e-6, "{point:?}: J q̇ off by {e_v:e}");
            assert!(e_a < 1e-6, "{point:?}: J̇ q̇ off by {e_a:e}");
            worst = (worst.0.max(e_v), worst.1.max(e_a));
        }
    }
    eprintln!(
        "point rows vs finite differences: J q̇ {:e}, J̇ q̇ {:e}",
        worst.0, worst.1
    );
}
