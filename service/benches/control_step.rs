//! Criterion benchmarks of one control step (`Controller::step`) on `coman23` (nv = 29) in the
//! paper's two configurations and the Righetti baseline:
//!
//! - `wall_hand_1_force_row`: two 6-row feet supporting, the right hand a point contact whose
//!   normal row (wall normal `[0, 1, 0]`) is force-controlled at 20 N (its tangential rows
//!   support); COM xy; posture (all nv). Test 1 of the paper.
//! - `right_foot_3_force_rows`: two feet, the right foot's 3 force rows force-controlled
//!   (its moment rows support); COM xy; posture (all nv). Test 2 of the paper.
//! - `righetti_wall_hand`: the contacts of the first, every row supporting (mode `righetti`).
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
        limits: Default::default(),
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
    ];
    let mut g = c.benchmark_group("control_step");
    for (name, stack) in configs {
        let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
        ctrl.step(0.0, &q, &v, &[]).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| black_box(ctrl.step(0.0, &q, &v, &[]).unwrap().tau[0]))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
