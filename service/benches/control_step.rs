//! Criterion benchmarks of one control step (`Controller::step`) on `coman23` (nv = 29) in the
//! paper's two configurations and the Righetti baseline:
//!
//! - `wall_hand_1_force_row`: two 6-row feet supporting, the right hand a point contact whose
//!   normal row (wall normal `[0, 1, 0]`) is force-controlled at 20 N (its tangential rows
//!   support); COM xy; posture (all nv). Test 1 of the paper.
//! - `right_foot_3_force_rows`: two feet, the right foot's 3 force rows force-controlled
//!   (its moment rows support); COM xy; posture (all nv). Test 2 of the paper.
//! - `righetti_wall_hand`: the contacts of the first, every row supporting (mode `righetti`).
//! - `wall_hand_1_force_row_least_norm`: the first with the paper's least-norm internal forces
//!   (the QP off: `settings.internal_forces.constrained = false`).
//! - `wall_hand_1_force_row_tight`: the first with limits that bind (μ 0.3, 60 N minimum normal
//!   force, a 7 × 4 cm sole): the QP has active constraints at every step.
//!
//! Every surface contact has `wall_1row`'s limits (μ 0.8, 5 N minimum normal force, the CoP in
//! the rhombus of the sole's edge midpoints scaled by 0.8), and the QP over the internal forces
//! is on (the default) unless said otherwise. The same state is stepped again and again, so the
//! QP starts warm from the optimal active set, as in a slowly varying loop.
//!
//! The state: standing (soles on z = 0), joints slightly bent, small velocities.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use pfc_dynamics::{models, Model};
use pfc_proto::config::*;
use pfc_service::Controller;
use std::hint::black_box;

fn state(model: &Model) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.51;
    for (k, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.05 * ((k as f64) * 1.7).sin();
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.05 * ((i as f64) * 0.9).cos());
    (q, v)
}

fn contact(name: &str, frame: &str, kind: ContactKind, force: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind,
        directions: None,
        normal: (kind == ContactKind::Point).then_some([0.0, 1.0, 0.0]),
        force_control: force
            .iter()
            .map(|&(row, target)| ForceRow { row, target })
            .collect(),
        force_gains: None,
        limits: if kind == ContactKind::Surface {
            ContactLimits {
                min_normal_force: 5.0,
                sole: Some(Sole::Polygon(SolePolygon {
                    polygon: vec![[0.11, 0.0], [0.03, 0.04], [-0.05, 0.0], [0.03, -0.04]],
                })),
                ..ContactLimits::default()
            }
        } else {
            ContactLimits::default()
        },
    }
}

fn stack(contacts: Vec<ContactConfig>, mode: ControlMode) -> StackConfig {
    StackConfig {
        contacts,
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: ControllerSettings {
            mode,
            constraint_damping: 50.0,
            clip_to_effort_limits: false,
            ..ControllerSettings::default()
        },
    }
}

fn wall_contacts() -> Vec<ContactConfig> {
    vec![
        contact("l_foot", "l_sole", ContactKind::Surface, &[]),
        contact("r_foot", "r_sole", ContactKind::Surface, &[]),
        contact("r_hand", "r_hand", ContactKind::Point, &[(0, 20.0)]),
    ]
}

fn bench(c: &mut Criterion) {
    let model = models::coman23();
    let (q, v) = state(&model);
    let configs = [
        (
            "wall_hand_1_force_row",
            stack(wall_contacts(), ControlMode::PartialForce),
        ),
        (
            "right_foot_3_force_rows",
            stack(
                vec![
                    contact("l_foot", "l_sole", ContactKind::Surface, &[]),
                    contact(
                        "r_foot",
                        "r_sole",
                        ContactKind::Surface,
                        &[(0, 0.0), (1, 0.0), (2, 100.0)],
                    ),
                ],
                ControlMode::PartialForce,
            ),
        ),
        (
            "righetti_wall_hand",
            stack(wall_contacts(), ControlMode::Righetti),
        ),
        ("wall_hand_1_force_row_least_norm", {
            let mut s = stack(wall_contacts(), ControlMode::PartialForce);
            s.settings.internal_forces.constrained = false;
            s
        }),
        ("wall_hand_1_force_row_tight", {
            let mut s = stack(wall_contacts(), ControlMode::PartialForce);
            for c in s
                .contacts
                .iter_mut()
                .filter(|c| c.kind == ContactKind::Surface)
            {
                c.limits = ContactLimits {
                    friction: 0.3,
                    min_normal_force: 60.0,
                    sole: Some(Sole::Rectangle(SoleRectangle {
                        x: [-0.02, 0.05],
                        y: [-0.02, 0.02],
                    })),
                    ..ContactLimits::default()
                };
            }
            s
        }),
    ];
    let mut g = c.benchmark_group("control_step");
    for (name, stack) in configs {
        let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
        let qp = ctrl.step(0.0, &q, &v, &[]).unwrap().certificate.qp;
        eprintln!(
            "{name}: QP {:?}, {} of {} limits active",
            qp.outcome, qp.active, qp.constraints
        );
        g.bench_function(name, |b| {
            b.iter(|| black_box(ctrl.step(0.0, &q, &v, &[]).unwrap().tau[0]))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
